"""A mend to ``snakemake.utils.validate``: each schema file parsed once per validation.

Snakemake (9.6 on) gives the schema its file's ``file://`` URI as ``$id`` but registers it under
the plain path, so every ``$ref`` the validator follows, ``#/$defs/...`` ones included, misses
the registry, and Snakemake's ``retrieve_uri`` reads and parses the file again, in pure-Python
YAML (yte): config/schema.yaml's 73 references cost about 1.2 s of every Snakemake start, two
fifths of a dry run's 3 s. Inside :func:`schema_parsed_once` the loader Snakemake calls answers a
file it has already parsed from memory; the validation is Snakemake's own, unchanged. Schemas are
only read (referencing's resources are immutable, and the defaults go into the config), so the
one parsed copy is shared.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any


@contextlib.contextmanager
def schema_parsed_once() -> Iterator[None]:
    """Within the block, ``snakemake.utils.validate`` parses each schema file only once.

    A Snakemake without the loader this mends (``snakemake.utils._load_configfile``) is left as
    it is.
    """
    try:
        import snakemake.utils as smk_utils

        load = smk_utils._load_configfile
    except (ImportError, AttributeError):
        yield
        return
    parsed: dict[tuple[str, str], Any] = {}

    def load_once(path: Any, filetype: str = "Config") -> Any:
        if not isinstance(path, str):  # a file object (the top schema): read as Snakemake does
            return load(path, filetype=filetype)
        key = (path, filetype)
        if key not in parsed:
            parsed[key] = load(path, filetype=filetype)
        return parsed[key]

    smk_utils._load_configfile = load_once
    try:
        yield
    finally:
        smk_utils._load_configfile = load

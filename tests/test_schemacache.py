"""aptrack.schemacache: Snakemake's own config validation, each schema file parsed once."""

from __future__ import annotations

import copy

import pytest
import snakemake.utils as smk_utils
from conftest import REPO

from aptrack import schemacache

SCHEMA = str(REPO / "config" / "schema.yaml")


@pytest.fixture
def parses(monkeypatch):
    """The schema files Snakemake's loader reads and parses, in order."""
    seen: list[str] = []
    load = smk_utils._load_configfile

    def counting(path, filetype="Config"):
        seen.append(str(getattr(path, "name", path)))
        return load(path, filetype=filetype)

    monkeypatch.setattr(smk_utils, "_load_configfile", counting)
    return seen


def test_each_schema_file_is_parsed_once(default_config, parses):
    with schemacache.schema_parsed_once():
        smk_utils.validate(copy.deepcopy(default_config), SCHEMA)
    # The top schema and the trackers' part it refers to, each once (without the mend,
    # config/schema.yaml is parsed again for each of its references).
    assert sorted(parses) == sorted(set(parses))
    assert {p.rsplit("/", 1)[-1] for p in parses} == {"schema.yaml", "trackers.schema.yaml"}


def test_without_the_mend_snakemake_parses_it_again_and_again(default_config, parses):
    # What the mend is for: if this fails, Snakemake has mended itself and the module can go.
    smk_utils.validate(copy.deepcopy(default_config), SCHEMA)
    assert len(parses) > 10


def test_the_validation_is_unchanged(default_config):
    load = smk_utils._load_configfile
    bad = copy.deepcopy(default_config)
    bad["trackers"]["n_particles"] = "many"
    with schemacache.schema_parsed_once(), pytest.raises(Exception, match="many"):
        assert smk_utils._load_configfile is not load
        smk_utils.validate(bad, SCHEMA)
    assert smk_utils._load_configfile is load  # restored, after an error too

"""All file I/O of the pipeline: atomic writes, byte-stable ``.npz`` archives and CSV.

``numpy.savez`` stamps each member of the zip archive with the current time, so two runs of the
same computation would differ in their bytes. :func:`save_npz` writes the same ``.npy`` members
with a fixed timestamp, uncompressed, in sorted order; ``numpy.load`` reads them as usual.
Every output is written to a temporary name beside it and renamed into place
(:func:`atomic_path`), so an interrupted stage leaves no partial file behind.
"""

from __future__ import annotations

import csv
import glob
import io
import json
import os
import tempfile
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

_EPOCH = (1980, 1, 1, 0, 0, 0)


def save_npz(path: str | Path, **arrays: np.ndarray) -> None:
    """Write ``arrays`` to ``path`` as an ``.npz`` archive with fixed metadata.

    Parameters
    ----------
    path
        The file to write.
    **arrays
        Named arrays; written in name order.
    """
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED) as zf:
        for name in sorted(arrays):
            buf = io.BytesIO()
            # np.asarray(order="C"), not np.ascontiguousarray, which turns a 0-d array into 1-d.
            array = np.asarray(arrays[name], order="C")
            np.lib.format.write_array(buf, array, allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH)
            info.external_attr = 0o644 << 16
            zf.writestr(info, buf.getvalue())


def load_npz(path: str | Path) -> dict[str, np.ndarray]:
    """Read an archive written by :func:`save_npz` into a dict of arrays."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def save_csv(path: str | Path, rows: list[dict], columns: list[str] | None = None) -> None:
    """Write dict rows as CSV; floats with 10 significant digits, so reruns give the same bytes."""
    columns = columns or list(rows[0])
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow(
                [
                    format(v, ".10g") if isinstance(v, float) else v
                    for v in (row[c] for c in columns)
                ]
            )


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Read a CSV file written by :func:`save_csv` into dict rows (values as strings)."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def save_json(path: str | Path, data: Any) -> None:
    """Write ``data`` as sorted, indented JSON, so that reruns give the same bytes."""
    Path(path).write_text(json.dumps(data, sort_keys=True, indent=1) + "\n")


def load_json(path: str | Path) -> Any:
    """Read a JSON file written by :func:`save_json`."""
    return json.loads(Path(path).read_text())


@contextmanager
def atomic_path(path: str | Path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` only on success.

    A writer killed outright (SIGKILL) leaves its temporary file, which nothing else would ever
    remove: the next writer of the same output removes such leftovers first (one job writes an
    output at a time; Snakemake's lock sees to that).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in path.parent.glob(f".{glob.escape(path.name)}.*"):
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.", suffix=suffix or path.suffix
    )
    os.close(fd)
    try:
        yield Path(tmp)
        # mkstemp creates the file private (0600); outputs are ordinary files.
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)

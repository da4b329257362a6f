"""Data files of the pipeline: ``.npz`` archives that are byte-identical from run to run.

``numpy.savez`` stamps each member of the zip archive with the current time, so two runs of the
same computation would differ in their bytes. :func:`save_npz` writes the same ``.npy`` members
with a fixed timestamp, uncompressed, in sorted order; ``numpy.load`` reads them as usual.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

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
    import csv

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

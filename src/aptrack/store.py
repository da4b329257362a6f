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
            np.lib.format.write_array(buf, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH)
            info.external_attr = 0o644 << 16
            zf.writestr(info, buf.getvalue())


def load_npz(path: str | Path) -> dict[str, np.ndarray]:
    """Read an archive written by :func:`save_npz` into a dict of arrays."""
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}

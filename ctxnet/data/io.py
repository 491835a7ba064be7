"""Low-level readers shared by the file-based sources; errors name the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ctxnet.data.errors import DataError


def read_csv_matrix(path: Path, sep: str = ",", decimal: str = ".") -> np.ndarray:
    """Read a header-less numeric CSV (rows = samples, columns = channels) as float64."""
    try:
        frame = pd.read_csv(path, sep=sep, decimal=decimal, header=None, dtype=np.float64)
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError, OSError) as exc:
        raise DataError(f"{path}: malformed or unreadable CSV ({exc})") from exc
    if frame.shape[0] == 0 or frame.shape[1] == 0:
        raise DataError(f"{path}: empty CSV")
    return frame.to_numpy()


def read_npy_matrix(path: Path) -> np.ndarray:
    """Read a 2-D ``.npy`` array (samples x channels)."""
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise DataError(f"{path}: malformed or unreadable .npy file ({exc})") from exc
    if arr.ndim != 2:
        raise DataError(f"{path}: expected a 2-D array samples x channels, got shape {arr.shape}")
    return arr


def natural_key(text: str):
    """Sort key that orders ``"2" < "10"`` and ``"t2" < "t10"``."""
    import re

    return [int(tok) if tok.isdigit() else tok.lower() for tok in re.split(r"(\d+)", text)]

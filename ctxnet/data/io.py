"""Low-level file access: the readers shared by the file-based sources (errors name the
file) and the atomic writers every job uses (readers see either nothing or the whole file,
with the user's umask, never a half-written one)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from ctxnet.data.errors import DataError

#: The spellings of a not-a-number sample a CSV may hold (an empty field is none of them).
NAN_SPELLINGS = ("nan", "NaN", "NAN", "-nan", "-NaN")


def read_csv_matrix(path: Path, sep: str = ",", decimal: str = ".") -> np.ndarray:
    """Read a header-less numeric CSV (rows = samples, columns = channels) as float64.

    An empty field is refused, not read as NaN: it is a trailing delimiter, a short row or
    the empty corner of an index column, and as NaN it would become a channel of its own
    or shift the others (``nan`` and ``inf`` written out are samples, for
    ``data.nonfinite``). So are a first row of column numbers (``0, 1, 2, ...`` or ``1, 2,
    3, ...`` over three columns or more: the header ``DataFrame.to_csv`` writes) and a
    first column of row numbers (its index), which would otherwise load as a sample and as
    a channel.
    """
    try:
        frame = pd.read_csv(path, sep=sep, decimal=decimal, header=None, dtype=np.float64,
                            keep_default_na=False, na_values=list(NAN_SPELLINGS))
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError, OSError) as exc:
        hint = (": an empty field (a trailing delimiter, a short row or an index column's "
                "corner)" if "''" in str(exc) else "")
        raise DataError(f"{path}: malformed or unreadable CSV ({exc}){hint}") from exc
    if frame.shape[0] == 0 or frame.shape[1] == 0:
        raise DataError(f"{path}: empty CSV")
    X = frame.to_numpy()
    rows, columns = X.shape
    # Three columns at least: integer samples of one or two channels may start 0 (, 1).
    if rows > 1 and columns >= 3 and any(np.array_equal(X[0], np.arange(columns) + k)
                                         for k in (0, 1)):
        raise DataError(f"{path}: the first row is the column numbers {X[0].tolist()[:4]}..., "
                        "a header (DataFrame.to_csv writes one): write the file without it "
                        "(header=False)")
    if rows > 3 and columns > 1 and any(np.array_equal(X[:, 0], np.arange(rows) + k)
                                        for k in (0, 1)):
        raise DataError(f"{path}: the first column is the row numbers 0, 1, 2, ..., an index "
                        "(DataFrame.to_csv writes one): write the file without it (index=False)")
    return X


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


def current_umask() -> int:
    """The process's umask: from /proc on Linux (no race), else by setting it back."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed to ``path`` when the block ends
    without an error (removed otherwise), with the user's umask."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp makes 0600: give the user's umask
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def save_png(fig, path, **savefig_kwargs) -> Path:
    """Save a matplotlib figure as PNG atomically: an interrupted run leaves the previous
    plot or none, never a truncated file (``savefig`` writes as it renders)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", **savefig_kwargs)
    return path

"""What an output folder holds and may be resumed with: the run record and the cells.

``run.json`` (the *run record*) holds the ctxnet version and the settings that determine the
numbers. A later run into the same folder must agree with it, or it is refused with a
message naming what differs (key, old value, new value), so results of other settings or
of another ctxnet release are never mixed (a change of the code within one version, as in
a development checkout, is not detected: start a new out_dir after one that moves
results). A record in a folder that holds no result yet (a run that failed before its
first one) yields to the new settings. Settings that cannot change a number (thread counts, progress
bars, logging intervals, ``protocol.reuse``) are left out of the record, so changing them
never blocks a resume. Some parts of the record are *merged* rather than compared whole:
``networks`` (one entry per network that was run; a resume may drop a network or add one,
but a network it shares must have the same settings).

The cells are one small JSON file each, ``cells/<subject>/<classifier>__<method>__<fold>``,
beside ``cells/<subject>/inputs.json``: a SHA-256 digest of the subject's windows (signals,
labels, repetitions), so a resume after the recordings changed is refused for that subject.
Every file is written atomically (temporary file + rename) with the user's umask.

Runs into one folder at once (a sweep's jobs over subjects) must share its settings:
:class:`OutDirLock` holds a shared lock on ``.active.lock`` for a run's length, and the
record is checked under an exclusive ``.guard.lock``, where a record may yield to other
settings only when no other run holds the folder (POSIX ``flock``; elsewhere no lock).
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from ctxnet import __version__
from ctxnet.checks import is_real
from ctxnet.data import atomic_write

try:
    import fcntl
except ImportError:  # pragma: no cover (Windows: no flock; concurrent runs are not guarded)
    fcntl = None

COLUMNS = ["dataset", "subject", "classifier", "method", "fold", "sqcov", "zo", "seed",
           "binding", "fit_seconds", "n_evaluations", "inputs", "inner_sqcov", "input_scores",
           "input_criterion"]
# Columns added since the first release, with the value of cells written before them
# ("inputs": the candidate feature set a CtxNet with candidates chose; "" for all others;
# "inner_sqcov": OCtx's inner-validation SqCov of its binding, empty where none was scored;
# "input_scores": every candidate's, "name=score;...", a pruned one's the score it could not
# beat, "" without candidates; "input_criterion": what ranked them, "sqcov" or "nll", "" without).
LATER_COLUMNS = {"inputs": "", "inner_sqcov": None, "input_scores": "", "input_criterion": ""}
#: results.csv: the cells' columns with the validation (``protocol.cv``) after the dataset.
RESULT_COLUMNS = [COLUMNS[0], "cv", *COLUMNS[1:]]
VERSION_KEY = "ctxnet_version"
# Settings that change speed or output noise, never a number: kept out of the record.
NEUTRAL_LEAVES = ("n_jobs", "enable_progress_bar", "log_every_n_steps", "verbose")
NEUTRAL_KEYS = ("protocol.reuse",)


def flatten(tree, prefix: str = "") -> dict:
    """Nested mappings as ``{"a.b": value}``."""
    if not isinstance(tree, dict):
        return {prefix: tree}
    out = {}
    for key, value in tree.items():
        out.update(flatten(value, f"{prefix}.{key}" if prefix else str(key)))
    return out


def is_score(value) -> bool:
    """Whether a cell's ``sqcov`` or ``zo`` is a number in [0, 1] (not null, NaN or text)."""
    return is_real(value) and 0 <= value <= 1


def is_neutral(key: str) -> bool:
    """Whether the flattened settings key cannot change a number (see module doc)."""
    return key in NEUTRAL_KEYS or key.rsplit(".", 1)[-1] in NEUTRAL_LEAVES


def differences(old: dict, new: dict, limit: int = 3) -> str:
    """What differs between two settings trees: ``key: old -> new``; '' if nothing."""
    old, new = flatten(old), flatten(new)
    unset = "<unset>"
    keys = sorted(k for k in old.keys() | new.keys() if old.get(k, unset) != new.get(k, unset))
    shown = [f"{k}: {old.get(k, unset)!r} -> {new.get(k, unset)!r}" for k in keys[:limit]]
    return "; ".join(shown) + (f"; and {len(keys) - limit} more" if len(keys) > limit else "")


def without_neutral(tree, prefix: str = ""):
    """``tree`` without the keys :func:`is_neutral` names."""
    if not isinstance(tree, dict):
        return tree
    out = {}
    for key, value in tree.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if not is_neutral(path):
            out[key] = without_neutral(value, path)
    return out


def guard_run_record(run_file: Path, settings: dict, merged: tuple[str, ...] = (),
                     write: bool = True, empty: bool = False) -> dict:
    """Check ``settings`` against the record in ``run_file`` (if any); write the union.

    Parameters
    ----------
    run_file : Path
        The record (``run.json``).
    settings : dict
        What determines the numbers; neutral keys are dropped first.
    merged : tuple of str
        Top-level keys holding one entry per name (e.g. ``networks``): only the names
        present in both the record and ``settings`` must agree; the record keeps the union.
    write : bool
        Write the (merged) record.
    empty : bool
        The folder holds no result yet: a record of other settings or code (a run that
        failed before its first result, a typo corrected) is replaced, not refused.

    Returns
    -------
    dict
        The record as written (or as it would be).

    Raises
    ------
    ValueError
        The record was written by another ctxnet version, holds other settings, or is
        unreadable: the message names the file and what differs.
    """
    run_file = Path(run_file)
    record = {VERSION_KEY: __version__, **without_neutral(json.loads(json.dumps(
        settings, default=str)))}
    advice = "choose another out_dir or delete it to start again"
    if run_file.exists() and not empty:
        try:
            old = json.loads(run_file.read_text())
            if not isinstance(old, dict):
                raise ValueError("not a JSON object")
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise ValueError(f"{run_file}: unreadable run record ({exc}); {advice}") from None
        if old.get(VERSION_KEY) != __version__:
            who = (f"ctxnet {old[VERSION_KEY]}" if old.get(VERSION_KEY)
                   else "an earlier ctxnet (no version recorded)")
            raise ValueError(f"{run_file}: this out_dir holds results of {who}, this is ctxnet "
                             f"{__version__} (other code may give other numbers); {advice}")
        fixed = {k: v for k, v in record.items() if k not in merged}
        was = {k: v for k, v in without_neutral(old).items() if k not in merged}
        diff = differences(was, fixed)
        for key in merged:
            mine, theirs = record.get(key) or {}, old.get(key) or {}
            shared = {name: mine[name] for name in mine if name in theirs}
            diff = "; ".join(filter(None, [diff, differences(
                {key: {n: theirs[n] for n in shared}}, {key: shared})]))
            record[key] = {**theirs, **mine}
        if diff:
            raise ValueError(f"{run_file}: this out_dir holds results of other settings "
                             f"({diff}); {advice}")
    if write:  # concurrent jobs of one sweep write the same text: atomic, either wins
        atomic_write(run_file, json.dumps(record, indent=2, sort_keys=True))
    return record


class OutDirLock:
    """A run's hold on its output folder, for the run's length (a context manager).

    :meth:`guard` checks the run record under the folder's exclusive guard lock and tells
    the check whether the run is alone: only then may a record of other settings in a
    folder without results yield (:func:`guard_run_record`'s ``empty``). Before, two runs
    of other settings started together into one folder both saw it empty, both ran, and
    their cells mixed under one record (exit 0).
    """

    def __init__(self, out_dir):
        self.out = Path(out_dir)
        self._files = []

    def guard(self, check: Callable[[bool], object]):
        """``check(alone)`` under the guard lock; then hold the run's shared lock.

        Where the filesystem has no working ``flock`` (some NFS or Lustre mounts raise
        ``EBADF`` or ``ENOLCK``), a warning says so once and the run goes on unguarded, as
        on a system without ``fcntl``.
        """
        self.out.mkdir(parents=True, exist_ok=True)
        if fcntl is None:
            return check(True)
        try:
            guard, active = (self._open(self.out / name)
                             for name in (".guard.lock", ".active.lock"))
            fcntl.flock(guard, fcntl.LOCK_EX)
            try:
                fcntl.flock(active, fcntl.LOCK_EX | fcntl.LOCK_NB)
                alone = True
            except BlockingIOError:  # another run holds the folder
                alone = False
            fcntl.flock(active, fcntl.LOCK_SH)  # others may join: under the guard, no race
        except OSError as exc:
            self.close()  # drops whatever was taken
            warnings.warn(f"{self.out}: no file locks here ({exc.strerror or exc}); runs "
                          "started together into this out_dir are not guarded against other "
                          "settings", stacklevel=2)
            return check(True)
        try:
            return check(alone)
        finally:
            fcntl.flock(guard, fcntl.LOCK_UN)

    def _open(self, path: Path) -> int:
        """A descriptor of a lock file, created readable and writable by everyone the
        umask allows; read-only where another user created it (``flock`` needs no write
        access), so a shared group folder does not refuse its second user."""
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except PermissionError:
            fd = os.open(path, os.O_RDONLY)
        self._files.append(fd)
        return fd

    def close(self) -> None:
        for fd in self._files:
            os.close(fd)  # closing drops its lock
        self._files = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def windows_digest(*arrays) -> str:
    """SHA-256 of the arrays' dtypes, shapes and bytes (a subject's windows, labels...)."""
    digest = hashlib.sha256()
    for array in arrays:
        array = np.ascontiguousarray(array)
        if array.dtype == object:
            array = array.astype(str)
        digest.update(f"{array.dtype.str}{array.shape}".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


class CellStore:
    """Finished cells of one output folder (see module doc)."""

    def __init__(self, out_dir: Path, settings: dict, write: bool = True, alone: bool = True):
        """``alone``: no other run holds the folder (:class:`OutDirLock`), so a record
        of other settings beside no cell may yield."""
        self.root = Path(out_dir) / "cells"
        empty = write and alone and not any(self.root.glob("*/*__*.json"))
        self.record = guard_run_record(Path(out_dir) / "run.json", settings, empty=empty,
                                       merged=("networks",), write=write)

    def path(self, subject: str, classifier: str, method: str, fold: int) -> Path:
        return self.root / str(subject) / f"{classifier}__{method}__{fold:02d}.json"

    def check_inputs(self, subject, digest: str, write: bool = True) -> None:
        """Refuse a subject whose cells were computed from other windows; record new ones.

        A record beside no cell (a run stopped before the subject's first cell) yields to
        the new windows, as ``run.json`` does in a folder without results."""
        path = self.root / str(subject) / "inputs.json"
        if path.exists() and any(path.parent.glob("*__*.json")):
            try:
                old = json.loads(path.read_text()).get("sha256")
            except (OSError, UnicodeDecodeError, ValueError, AttributeError):
                old = None
            if old != digest:
                raise ValueError(
                    f"{path}: the cells of subject {subject} were computed from other "
                    f"input windows (SHA-256 {str(old)[:12]}... now {digest[:12]}...): the "
                    f"recordings or their windowing changed; delete {path.parent} to "
                    "recompute this subject, or choose another out_dir")
        elif write:
            atomic_write(path, json.dumps({"sha256": digest}))

    def done(self, subject, classifier, method, fold) -> bool:
        """Whether the cell is finished: a damaged cell file is said, removed, not done."""
        path = self.path(subject, classifier, method, fold)
        if not path.exists():
            return False
        if self.read(path) is None:
            path.unlink(missing_ok=True)
            return False
        return True

    @staticmethod
    def read(path: Path) -> dict | None:
        """The row of a cell file, or None (with a warning naming it) if it is damaged."""
        try:
            row = json.loads(path.read_text())
            row = {**LATER_COLUMNS, **row} if isinstance(row, dict) else row
            problem = (None if isinstance(row, dict) and not set(COLUMNS) - set(row) else
                       f"keys {sorted(set(COLUMNS) - set(row))} missing" if isinstance(row, dict)
                       else "not a JSON object")
            problem = problem or next((f"{key}={row[key]!r} is not a score in [0, 1]"
                                       for key in ("sqcov", "zo") if not is_score(row[key])),
                                      None)
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            problem = f"unreadable ({exc})"
        if problem is None:
            return row
        warnings.warn(f"{path}: damaged cell, {problem}; it is not used (a run computes it "
                      "again)", stacklevel=3)
        return None

    def write(self, row: dict) -> None:
        atomic_write(self.path(row["subject"], row["classifier"], row["method"], row["fold"]),
                     json.dumps(row, sort_keys=True))

    def collect(self) -> pd.DataFrame:
        paths = [p for p in sorted(self.root.glob("*/*.json")) if p.name != "inputs.json"]
        rows = [self.read(p) for p in paths]
        return pd.DataFrame([r for r in rows if r is not None], columns=COLUMNS)

"""Common base of all data sources: selection, validation and windowing.

A source lists its recordings cheaply (:meth:`Source.index`), the base class filters that
index by subject, class and force level, reads only what was selected, cuts the first
``n_channels`` channels, checks the samples and windows them. Every source is configured
with the same flat keys, so ``data.classes=[...]`` or ``data.subjects=[...]`` work the same
for every Hydra config in ``conf/data/``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ctxnet.checks import is_real, is_whole_number
from ctxnet.data.errors import DataError
from ctxnet.data.recording import Recording, Windows, ms_to_samples, window_recordings

NONFINITE_POLICIES = ("error", "drop", "zero")

MAX_CHANNELS = 512  # more rows than this is a recording; fewer, with more columns: transposed


@dataclass(frozen=True)
class Entry:
    """One recording as listed by a source, before it is read."""

    subject: str
    code: int | str
    class_name: str
    force: str | None
    trial: str
    origin: str
    read: Callable[[], np.ndarray]


def require_root(root: str | Path | None, dataset: str, hint: str) -> Path:
    """Return ``root`` as a Path or fail with where the dataset comes from."""
    if root is None or str(root) in ("", "???"):
        raise DataError(
            f"dataset {dataset!r} needs data.root (the folder of your copy). {hint} "
            "The default data=synthetic needs no files."
        )
    path = Path(root).expanduser()
    if not path.is_dir():
        raise DataError(
            f"dataset {dataset!r}: data.root {str(path)!r} does not exist or is not a "
            f"folder. {hint} The default data=synthetic needs no files."
        )
    return path


class Source:
    """Base class of data sources.

    Parameters
    ----------
    subjects : list of str or None
        Subjects to keep (``None``: all), as the source names them; ints are accepted
        and matched against the digits of the subject name (``3`` matches ``"S3"``).
    classes : list of (str or int) or None
        Classes to keep, by name or by the source's own code; the i-th selected class
        becomes class ``i``. ``None`` keeps all, in the source's order.
    forces : list of str or None
        Force levels to keep (``None``: the source's default).
    n_channels : int or None
        Keep the first ``n_channels`` channels (default 8); ``None`` keeps all.
    window_ms : float or None
        Window length in ms (default 500, non-overlapping). ``None``: every recording is
        one window (pre-windowed sources).
    step_ms : float or None
        Step between windows; defaults to ``window_ms``.
    nonfinite : {"error", "drop", "zero"}
        What to do with NaN/inf samples: raise (default), drop the windows that contain
        them, or replace them by 0.
    """

    name = "source"
    default_forces: Sequence[str] | None = None
    #: Whether a recording's ``trial`` names a repetition shared by the classes (what
    #: repetition-wise validation groups by); a source of one window per file has none.
    has_repetitions: bool = True

    def check_validation(self, cv: str) -> None:
        """Refuse ``protocol.cv=repetitions`` for a source without repetitions, before any
        file is read (its groups would be meaningless, e.g. the k-th window file of every
        class)."""
        if cv == "repetitions" and not self.has_repetitions:
            raise DataError(f"dataset {self.name!r} has no repetitions (one window per file, "
                            "numbered within its class), so protocol.cv=repetitions cannot "
                            "group its windows; use protocol.cv=windows")

    def __init__(
        self,
        subjects=None,
        classes=None,
        forces=None,
        n_channels: int | None = 8,
        window_ms: float | None = 500.0,
        step_ms: float | None = None,
        nonfinite: str = "error",
    ):
        if nonfinite not in NONFINITE_POLICIES:
            raise DataError(f"data.nonfinite must be one of {NONFINITE_POLICIES}, "
                            f"not {nonfinite!r}")
        if n_channels is not None and (not is_whole_number(n_channels)  # 2.7 is no channel count
                                       or n_channels < 1):
            raise DataError(f"data.n_channels must be a positive int or null, not {n_channels!r}")
        for key, value in (("window_ms", window_ms), ("step_ms", step_ms)):
            # 0 or a negative length would silently mean "the default" further down.
            if value is not None and (not is_real(value) or not value > 0):
                raise DataError(f"data.{key}={value!r}: must be > 0 milliseconds"
                                + (" (null: non-overlapping windows)" if key == "step_ms" else ""))
        if subjects is not None and (isinstance(subjects, str) or not len(subjects)):
            raise DataError(f"subjects={subjects!r}: name the subjects as a non-empty list, "
                            "e.g. subjects=[S1,S2], or null for all of them")
        self.subjects = None if subjects is None else [str(s) for s in subjects]
        self.classes = None if classes is None else list(classes)
        self.forces = None if forces is None else [str(f) for f in forces]
        self.n_channels = None if n_channels is None else int(n_channels)
        self.window_ms = window_ms
        self.step_ms = step_ms
        self.nonfinite = nonfinite

    # -- to be provided by each source -------------------------------------------------
    def index(self) -> list[Entry]:
        """List every recording of the source (cheap: no samples read)."""
        raise NotImplementedError

    @property
    def fs(self) -> float:
        raise NotImplementedError

    def class_catalogue(self) -> list[tuple[int | str, str]]:
        """All (code, name) pairs of the source, in its own order."""
        raise NotImplementedError

    channel_names: list[str] | None = None

    # -- selection ---------------------------------------------------------------------
    def selected_classes(self) -> list[tuple[int | str, str]]:
        """The (code, name) pairs selected, in selection order (class i = i-th)."""
        catalogue = self.class_catalogue()
        if self.classes is None:
            return list(catalogue)
        chosen = []
        for wanted in self.classes:
            match = [
                (code, name)
                for code, name in catalogue
                if str(wanted) == str(code) or str(wanted).lower() == name.lower()
            ]
            if not match:
                known = ", ".join(f"{c} ({n})" for c, n in catalogue)
                raise DataError(
                    f"dataset {self.name!r}: unknown class {wanted!r} in data.classes; "
                    f"known classes: {known}"
                )
            if match[0] in chosen:
                raise DataError(f"dataset {self.name!r}: class {wanted!r} selected twice")
            chosen.append(match[0])
        return chosen

    def _subject_filter(self, entries: list[Entry]) -> list[Entry]:
        if self.subjects is None:
            return entries
        available = list(dict.fromkeys(e.subject for e in entries))
        keep = []
        for wanted in self.subjects:
            hits = [s for s in available if s == wanted or _digits(s) == wanted]
            if not hits:
                raise DataError(
                    f"dataset {self.name!r}: unknown subject {wanted!r} in subjects; "
                    f"available: {available}"
                )
            if set(hits) & set(keep):  # as data.classes: a subject named twice is refused
                raise DataError(f"dataset {self.name!r}: subject {wanted!r} selected twice in "
                                "subjects; name each once")
            keep += hits
        order = {s: i for i, s in enumerate(dict.fromkeys(keep))}
        return sorted((e for e in entries if e.subject in order), key=lambda e: order[e.subject])

    def _force_filter(self, entries: list[Entry]) -> list[Entry]:
        forces = self.forces if self.forces is not None else self.default_forces
        if forces is None:
            return entries
        available = sorted({str(e.force) for e in entries})
        for f in forces:
            if f not in available:
                raise DataError(
                    f"dataset {self.name!r}: unknown force level {f!r} in data.forces; "
                    f"available: {available}"
                )
        return [e for e in entries if str(e.force) in forces]

    def selected_entries(self) -> tuple[list[Entry], list[int], list[str]]:
        """Entries left after selection, their class indices and the class names."""
        entries = self.index()
        if not entries:
            raise DataError(f"dataset {self.name!r}: no recordings found")
        chosen = self.selected_classes()
        label_of = {str(code): i for i, (code, _) in enumerate(chosen)}
        entries = self._force_filter(self._subject_filter(entries))
        entries = [e for e in entries if str(e.code) in label_of]
        if not entries:
            raise DataError(f"dataset {self.name!r}: no recordings match the selection")
        seen: dict[tuple, str] = {}
        for e in entries:  # one recording twice would put its windows in train and test
            key = (e.subject, str(e.code), e.force, str(e.trial))
            if key in seen:
                raise DataError(f"dataset {self.name!r}: {seen[key]} and {e.origin} are both "
                                f"subject {e.subject}, class {e.class_name!r}, force {e.force}, "
                                f"trial {e.trial}; keep one of them")
            seen[key] = e.origin
        return entries, [label_of[str(e.code)] for e in entries], [n for _, n in chosen]

    # -- reading -----------------------------------------------------------------------
    def _checked(self, entry: Entry, signal: np.ndarray) -> np.ndarray:
        signal = np.asarray(signal, dtype=np.float64)
        if signal.ndim != 2 or signal.shape[0] == 0:
            raise DataError(
                f"{entry.origin}: expected a 2-D array samples x channels, got shape "
                f"{signal.shape}"
            )
        names = self.channel_names
        if names and len(names) != signal.shape[1]:
            raise DataError(
                f"{entry.origin}: {signal.shape[1]} columns, but the dataset names "
                f"{len(names)} channels {list(names)}: give one name per column "
                "(dataset.yaml `channels`)"
            )
        if signal.shape[1] > signal.shape[0] and signal.shape[0] <= MAX_CHANNELS:
            raise DataError(
                f"{entry.origin}: {signal.shape[0]} rows x {signal.shape[1]} columns; "
                "recordings are samples x channels, is this one transposed?"
            )
        if self.n_channels is not None:
            if signal.shape[1] < self.n_channels:
                raise DataError(
                    f"{entry.origin}: {signal.shape[1]} channels, fewer than the "
                    f"data.n_channels={self.n_channels} requested"
                )
            signal = signal[:, : self.n_channels]
        if not np.isfinite(signal).all():
            if self.nonfinite == "error":
                bad = int((~np.isfinite(signal)).sum())
                raise DataError(
                    f"{entry.origin}: {bad} NaN or inf samples (set data.nonfinite=drop "
                    "to drop the affected windows or =zero to zero them)"
                )
            if self.nonfinite == "zero":
                signal = np.where(np.isfinite(signal), signal, 0.0)
        return signal

    def recordings(self) -> tuple[list[Recording], list[int], list[str]]:
        """Read the selected recordings: (recordings, class indices, class names)."""
        entries, labels, names = self.selected_entries()
        recs = []
        for entry in entries:
            try:
                raw = entry.read()
            except DataError:
                raise
            except Exception as exc:  # the reader's own message says little about the file
                raise DataError(f"{entry.origin}: unreadable "
                                f"({type(exc).__name__}: {exc})") from exc
            recs.append(
                Recording(
                    signal=self._checked(entry, raw),
                    fs=self.fs,
                    code=entry.code,
                    class_name=entry.class_name,
                    subject=entry.subject,
                    force=entry.force,
                    trial=entry.trial,
                    origin=entry.origin,
                )
            )
        counts = {r.n_channels for r in recs}
        if len(counts) > 1:
            first = {c: next(r.origin for r in recs if r.n_channels == c) for c in counts}
            detail = "; ".join(f"{c} channels in {o}" for c, o in sorted(first.items()))
            raise DataError(f"dataset {self.name!r}: channel counts differ between "
                            f"recordings: {detail}")
        return recs, labels, names

    def windows(self) -> Windows:
        """Read, select and window: the array form every recognizer consumes."""
        recs, labels, names = self.recordings()
        win = None if self.window_ms is None else ms_to_samples(self.window_ms, self.fs)
        step = None if self.step_ms is None else ms_to_samples(self.step_ms, self.fs)
        for key, ms, samples in (("window_ms", self.window_ms, win),
                                 ("step_ms", self.step_ms, step)):
            if samples is not None and samples < 1:  # a positive length that rounds to 0
                raise DataError(f"dataset {self.name!r}: data.{key}={ms!r} is {samples} "
                                f"samples at {self.fs:g} Hz; give at least one sample "
                                f"({1000 / self.fs:g} ms)")
        out = window_recordings(
            recs, labels, names, win, step, dataset=self.name,
            channel_names=(self.channel_names or [])[: recs[0].n_channels],
        )
        if self.nonfinite == "drop":
            finite = np.isfinite(out.X).all(axis=(1, 2))
            emptied = [s for s in out.subjects if not finite[out.subject == s].any()]
            if emptied == out.subjects:
                raise DataError(f"dataset {self.name!r}: data.nonfinite=drop leaves no window: "
                                "every window holds a NaN or inf sample; check the files, or "
                                "use data.nonfinite=zero")
            if emptied:  # missing_classes below no longer sees them
                warnings.warn(f"dataset {self.name!r}: data.nonfinite=drop leaves subject(s) "
                              f"{emptied} no window (each holds a NaN or inf sample)",
                              stacklevel=2)
            out = out.subset(finite)
        for subject, lacking in out.missing_classes().items():
            warnings.warn(f"dataset {self.name!r}: subject {subject} has no window of class "
                          f"{', '.join(repr(n) for n in lacking)}", stacklevel=2)
        return out


class PublishedSource(Source):
    """A published dataset read from a root folder: fixed sampling rate and class catalogue.

    Subclasses set ``sampling_rate``, ``catalogue`` (the (code, name) pairs),
    ``rest_class`` (the code of the rest / "no movement" class, or None) and :meth:`index`.
    """

    sampling_rate: float = 1000.0
    catalogue: Sequence[tuple[int | str, str]] = ()
    rest_class: int | str | None = None

    def __init__(self, root=None, **selection):
        super().__init__(**selection)
        self.root = root

    @property
    def fs(self) -> float:
        return float(self.sampling_rate)

    def class_catalogue(self):
        return list(self.catalogue)


def _digits(name: str) -> str:
    return "".join(ch for ch in name if ch.isdigit())

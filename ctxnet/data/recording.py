"""In-memory representation shared by every data source: recordings and windows."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ctxnet.data.errors import DataError


@dataclass(frozen=True)
class Recording:
    """One continuous multichannel sEMG recording of a single class.

    Parameters
    ----------
    signal : ndarray of shape (n_samples, n_channels)
        The samples, float.
    fs : float
        Sampling rate in Hz.
    code : int or str
        The class as the source names it (e.g. ``2`` for ``C2``, ``"Th"`` for thumb flexion).
    class_name : str
        Human-readable class name.
    subject : str
        Subject identifier as the source names it (``"S1"``, ``"A3"``, ...).
    force : str or None
        Force level (``"low"``, ``"Light"``, ...) where the source has one.
    trial : str
        Trial / repetition identifier within (subject, class, force).
    origin : str
        Where the recording came from (file path or generator), used in error messages.
    """

    signal: np.ndarray
    fs: float
    code: int | str
    class_name: str
    subject: str
    force: str | None = None
    trial: str = "1"
    origin: str = "<memory>"

    @property
    def n_samples(self) -> int:
        return int(self.signal.shape[0])

    @property
    def n_channels(self) -> int:
        return int(self.signal.shape[1])


@dataclass
class Windows:
    """Windowed signals with labels and group metadata, ready for features or networks.

    Attributes
    ----------
    X : ndarray of shape (n_windows, n_samples, n_channels)
    y : ndarray of shape (n_windows,), int
        Class index ``0..n_classes-1`` (the i-th selected class is class i).
    subject, force, trial : ndarray of shape (n_windows,), object
        Group metadata per window; ``trial`` is unique per (subject, class, force, trial)
        recording, so it can serve as a grouping variable for leave-trial-out splits.
    repetition : ndarray of shape (n_windows,), object
        The source's repetition (trial) label alone, shared by every class and force level
        recorded in that repetition: the groups of repetition-wise validation.
    start : ndarray of shape (n_windows,), int, or None
        First sample of each window in its recording (``trial``); ``None`` where unknown.
        With ``trial`` it locates every window in time (:meth:`positions`), which dense
        training windows need (:func:`ctxnet.data.dense_windows`).
    class_names : list of str
    fs : float
    """

    X: np.ndarray
    y: np.ndarray
    subject: np.ndarray
    force: np.ndarray
    trial: np.ndarray
    class_names: list[str]
    fs: float
    dataset: str = ""
    channel_names: list[str] = field(default_factory=list)
    repetition: np.ndarray | None = None
    start: np.ndarray | None = None

    def __post_init__(self):
        if self.repetition is None:  # one repetition per recording when none is known
            self.repetition = self.trial

    def __len__(self) -> int:
        return int(self.y.shape[0])

    @property
    def subjects(self) -> list[str]:
        """Subjects in order of first appearance."""
        return list(dict.fromkeys(self.subject.tolist()))

    def subset(self, mask: np.ndarray) -> Windows:
        """Windows where ``mask`` (boolean or index array) holds."""
        return replace(
            self,
            X=self.X[mask],
            y=self.y[mask],
            subject=self.subject[mask],
            force=self.force[mask],
            trial=self.trial[mask],
            repetition=self.repetition[mask],
            start=None if self.start is None else self.start[mask],
        )

    def missing_classes(self) -> dict[str, list[str]]:
        """``{subject: [class names]}`` of the subjects lacking a window of some class."""
        missing = {}
        for subject in self.subjects:
            present = set(self.y[self.subject == subject].tolist())
            lacking = [n for c, n in enumerate(self.class_names) if c not in present]
            if lacking:
                missing[subject] = lacking
        return missing

    def positions(self) -> np.ndarray | None:
        """``(n_windows, 2)`` int64: recording number (by ``trial``) and first sample.

        ``None`` when the start samples are unknown.
        """
        if self.start is None:
            return None
        _, recording = np.unique(self.trial.astype(str), return_inverse=True)
        return np.stack([recording, self.start]).T.astype(np.int64)

    def for_subject(self, subject: str) -> Windows:
        """The windows of one subject; error if the subject has none."""
        mask = self.subject == str(subject)
        if not mask.any():
            raise DataError(
                f"dataset {self.dataset!r}: unknown subject {subject!r}; "
                f"available: {self.subjects}"
            )
        return self.subset(mask)

    def counts(self) -> dict[str, int]:
        """Number of windows per class name."""
        counts = np.bincount(self.y, minlength=len(self.class_names))
        return {name: int(n) for name, n in zip(self.class_names, counts, strict=True)}


def ms_to_samples(ms: float, fs: float) -> int:
    """``ms`` milliseconds at ``fs`` Hz in whole samples, rounded: the windowing's own rule.

    Examples
    --------
    >>> ms_to_samples(500, 2000)
    1000
    >>> ms_to_samples(2.4, 1000)
    2
    """
    return int(round(float(ms) * fs / 1000.0))


def cut_windows(signal: np.ndarray, window_samples: int, step_samples: int) -> np.ndarray:
    """Windows ``(n, window_samples, C)`` of a ``(n_samples, C)`` signal, as offline.

    A window starts every ``step_samples`` from the first sample; the tail shorter than a
    window is dropped; fewer samples than one window give no window. The result is a
    read-only strided view (no copy).

    Examples
    --------
    >>> import numpy as np
    >>> cut_windows(np.arange(10.0)[:, None], 4, 3)[:, :, 0]
    array([[0., 1., 2., 3.],
           [3., 4., 5., 6.],
           [6., 7., 8., 9.]])
    """
    n = max(0, 1 + (len(signal) - window_samples) // step_samples)
    if n == 0:  # sliding_window_view refuses a signal shorter than its window
        return np.empty((0, window_samples, *signal.shape[1:]), dtype=signal.dtype)
    view = np.lib.stride_tricks.sliding_window_view(signal, window_samples, axis=0)
    return view[::step_samples][:n].transpose(0, 2, 1)


def window_recordings(
    recordings: list[Recording],
    labels: list[int],
    class_names: list[str],
    window_samples: int | None,
    step_samples: int | None = None,
    dataset: str = "",
    channel_names: list[str] | None = None,
) -> Windows:
    """Cut recordings into windows of ``window_samples`` (tail shorter than a window dropped).

    ``window_samples=None`` treats every recording as exactly one window (pre-windowed sources);
    they must then all have the same length. ``step_samples`` defaults to the window length
    (non-overlapping windows, as in the paper).
    """
    if not recordings:
        raise DataError(f"dataset {dataset!r}: no recordings to window")
    fs = recordings[0].fs
    if window_samples is None:
        lengths = {r.n_samples for r in recordings}
        if len(lengths) != 1:
            raise DataError(
                f"dataset {dataset!r}: pre-windowed recordings differ in length "
                f"({sorted(lengths)[:5]}); set window_ms to cut them"
            )
        window_samples = lengths.pop()
    step = window_samples if step_samples is None else step_samples  # 0 is no default
    if window_samples < 1 or step < 1:
        raise DataError(f"dataset {dataset!r}: window ({window_samples}) and step ({step}) "
                        "must be at least one sample each")
    parts, ys, subjects, forces, trials, repetitions, starts = [], [], [], [], [], [], []
    for rec, label in zip(recordings, labels, strict=True):
        if rec.n_samples < window_samples:
            raise DataError(
                f"{rec.origin}: recording of {rec.n_samples} samples is shorter than one "
                f"window ({window_samples} samples)"
            )
        # A strided view avoids one copy per window; the final stack copies once.
        parts.append(cut_windows(rec.signal, window_samples, step))
        n = len(parts[-1])
        ys.append(np.full(n, label, dtype=np.int64))
        starts.append(np.arange(n, dtype=np.int64) * step)
        subjects += [rec.subject] * n
        forces += [rec.force] * n
        trials += [f"{rec.subject}/{rec.code}/{rec.force}/{rec.trial}"] * n
        repetitions += [str(rec.trial)] * n
    return Windows(
        X=np.ascontiguousarray(np.concatenate(parts), dtype=np.float64),
        y=np.concatenate(ys),
        subject=np.asarray(subjects, dtype=object),
        force=np.asarray(forces, dtype=object),
        trial=np.asarray(trials, dtype=object),
        repetition=np.asarray(repetitions, dtype=object),
        start=np.concatenate(starts),
        class_names=list(class_names),
        fs=float(fs),
        dataset=dataset,
        channel_names=list(channel_names or []),
    )

"""Dense training windows: more, overlapping windows cut from the samples of training windows.

The protocol's windows do not overlap (the paper's), and a window-level CV puts the
test windows of a recording *between* its training windows. Overlapping training windows
(a start every 50-125 ms, as Cote-Allard et al. 2019 use) therefore may only be cut from a
run of training windows that touch in the same recording: never across a gap, so that no
sample of a test window (or of anything the caller left out) ever enters one. Windows that
overlap one another are refused (:func:`check_disjoint`): two training windows on either
side of a test window would then overlap, and a run joined across them would hold it.
"""

from __future__ import annotations

import numpy as np


def check_disjoint(positions: np.ndarray, length: int) -> None:
    """Refuse windows of ``length`` samples at ``positions`` (recording, first sample) that
    overlap one another in a recording: dense windows need the protocol's disjoint ones."""
    positions = np.asarray(positions, dtype=np.int64).reshape(-1, 2)
    order = np.lexsort((positions[:, 1], positions[:, 0]))
    recording, start = positions[order, 0], positions[order, 1]
    overlap = np.flatnonzero((recording[1:] == recording[:-1])
                             & (start[1:] < start[:-1] + length))
    if overlap.size:
        k = overlap[0]
        raise ValueError(f"dense_step: windows overlap (recording {recording[k]}, starts "
                         f"{start[k]} and {start[k + 1]}, {length} samples each), so dense ones "
                         "could cross a test window between them; use non-overlapping windows "
                         "(data.step_ms: null) or dense_step: null")


def dense_windows(X: np.ndarray, positions: np.ndarray, step: int) -> tuple[np.ndarray, np.ndarray]:
    """Windows starting every ``step`` samples inside runs of touching windows of ``X``.

    Parameters
    ----------
    X : ndarray (n, T, C)
        The windows the dense ones may be cut from (e.g. a training part), all of length T.
    positions : ndarray (n, 2), int
        Per window its recording number and first sample in that recording
        (:meth:`ctxnet.data.Windows.positions`).
    step : int
        Samples between the starts of consecutive dense windows (>= 1).

    Returns
    -------
    windows : ndarray (m, T, C)
        Every window of length T starting at ``run_start + k * step`` that lies inside one
        run (a maximal set of windows of one recording each starting right at the end of the
        previous one). A run's own windows are included where the step meets them.
    source : ndarray (m,), int
        For each dense window, the index in ``X`` of the run's first window: its labels
        (class, repetition) are the run's, since one recording holds one class.

    Raises
    ------
    ValueError
        If windows of ``X`` overlap one another (:func:`check_disjoint`).

    Examples
    --------
    >>> signal = np.arange(12.0)[:, None]
    >>> X = np.stack([signal[0:4], signal[4:8], signal[8:12]])
    >>> pos = np.array([[0, 0], [0, 4], [0, 8]])
    >>> W, src = dense_windows(X[[0, 1]], pos[[0, 1]], 2)   # window 2 is a test window
    >>> W[:, :, 0]
    array([[0., 1., 2., 3.],
           [2., 3., 4., 5.],
           [4., 5., 6., 7.]])
    >>> src
    array([0, 0, 0])
    """
    X = np.asarray(X)
    positions = np.asarray(positions, dtype=np.int64)
    step = int(step)
    if step < 1:
        raise ValueError(f"dense windows: step must be at least one sample, got {step}")
    if X.ndim != 3 or positions.shape != (len(X), 2):
        raise ValueError(f"dense windows: X must be (n, T, C) with positions (n, 2); got "
                         f"{X.shape} and {positions.shape}")
    length = X.shape[1]
    check_disjoint(positions, length)
    order = np.lexsort((positions[:, 1], positions[:, 0]))
    out, source = [], []
    first = 0
    while first < len(order):
        last = first  # extend the run while the next window starts right after it
        while (last + 1 < len(order)
               and positions[order[last + 1], 0] == positions[order[first], 0]
               and positions[order[last + 1], 1] <= positions[order[last], 1] + length):
            last += 1
        run = order[first:last + 1]
        begin = positions[run[0], 1]
        signal = np.empty((positions[run[-1], 1] + length - begin, X.shape[2]), dtype=X.dtype)
        for i in run:  # overlapping windows hold the same samples where they overlap
            offset = positions[i, 1] - begin
            signal[offset:offset + length] = X[i]
        n = 1 + (len(signal) - length) // step
        view = np.lib.stride_tricks.sliding_window_view(signal, length, axis=0)
        out.append(view[::step][:n].transpose(0, 2, 1))
        source.append(np.full(n, run[0]))
        first = last + 1
    if not out:
        return X[:0].copy(), np.zeros(0, dtype=np.int64)
    return np.ascontiguousarray(np.concatenate(out)), np.concatenate(source).astype(np.int64)

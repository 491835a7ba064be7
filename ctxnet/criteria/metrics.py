"""The paper's sequence quality criteria: ZO (zero-one) and SqCov (sequence coverage).

For the k-th test sequence of length ``L_k`` whose first misclassified object sits at the
1-based position ``l_k``::

    ZO_k    = 1 if no object is misclassified, else 0
    SqCov_k = 1 if no object is misclassified, else (l_k - 1) / L_k

and ZO, SqCov are the means over the ``K = G R`` sequences.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def first_error_positions(correct: Sequence[Sequence[bool]]) -> tuple[np.ndarray, np.ndarray]:
    """Number of leading correct steps and length of each sequence.

    Parameters
    ----------
    correct : sequence of boolean sequences
        ``correct[k][t]`` says whether step ``t`` of sequence ``k`` was recognised.

    Returns
    -------
    leading : ndarray of int, the count of correct steps before the first error
        (``l_k - 1``; equal to ``L_k`` when there is no error).
    lengths : ndarray of int, ``L_k``.
    """
    lengths = np.array([len(c) for c in correct], dtype=np.int64)
    if (lengths == 0).any():
        raise ValueError("a test sequence must contain at least one object")
    width = int(lengths.max()) if len(lengths) else 0
    padded = np.ones((len(lengths), width), dtype=bool)
    for k, c in enumerate(correct):
        padded[k, : lengths[k]] = c
    return leading_correct(padded), lengths


def leading_correct(padded: np.ndarray) -> np.ndarray:
    """Leading run of ``True`` per row of a boolean matrix (rows padded with ``True``)."""
    wrong = ~padded
    return np.where(wrong.any(axis=1), wrong.argmax(axis=1), padded.shape[1])


def sequence_scores(leading: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-sequence ZO and SqCov from leading-correct counts and lengths."""
    leading = np.minimum(np.asarray(leading), np.asarray(lengths))
    zo = (leading == lengths).astype(np.float64)
    return zo, leading / np.asarray(lengths, dtype=np.float64)


def zo_sqcov(correct: Sequence[Sequence[bool]]) -> tuple[float, float]:
    """ZO and SqCov of a set of recognised sequences (the paper's formulas)."""
    zo, sq = sequence_scores(*first_error_positions(correct))
    return float(zo.mean()), float(sq.mean())

"""Splits of one subject's windows that the jobs and models share."""

from __future__ import annotations

import numpy as np
from sklearn.model_selection import train_test_split


def stratified_split(y: np.ndarray, fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices (train, held out) with ``fraction`` of every class held out.

    At least one object per class is held out (so tiny training parts still validate);
    ``fraction <= 0``, a class with a single object, or too few objects to leave one per
    class on both sides hold nothing out.
    """
    index = np.arange(len(y))
    _, counts = np.unique(y, return_counts=True)
    n_held = max(int(round(fraction * len(y))), len(counts))
    if fraction <= 0 or counts.min() < 2 or len(y) - n_held < len(counts):
        return index, index[:0]
    train, held = train_test_split(index, test_size=n_held, stratify=y, random_state=seed)
    return np.sort(train), np.sort(held)

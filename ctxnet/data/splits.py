"""Splits of one subject's windows, shared by the protocol, the recognizers and CtxNet.

Two validations (see the README): the paper's *window-level* splits (stratified by class;
neighbouring windows of one recording can fall on both sides) and *repetition-wise*
splits, where ``groups`` holds each window's repetition and a repetition is never on both
sides. Every function takes ``groups=None`` for the first and the repetitions for the
second, so the outer folds and every inner split (OCtx's inner folds, CtxNet's
validation split) are grouped the same way.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.model_selection import StratifiedGroupKFold, StratifiedKFold, train_test_split

from ctxnet.data.io import natural_key

#: The validations: ``windows`` (the paper's) and ``repetitions``.
CV_MODES = ("windows", "repetitions")


def check_folds(y: np.ndarray, n_folds: int, what: str, groups=None) -> None:
    """Clear error when a class has fewer windows (or repetitions) than folds.

    Examples
    --------
    >>> import numpy as np
    >>> check_folds(np.array([0, 0, 1, 1]), 2, "outer cross-validation")
    >>> check_folds(np.array([0, 0, 1]), 2, "outer cross-validation")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: outer cross-validation: class(es) {1: 1} have fewer windows than the 2 folds ...
    """
    if int(n_folds) < 2:
        raise ValueError(f"{what}: {n_folds} fold(s); cross-validation needs at least 2")
    classes, counts = np.unique(y, return_counts=True)
    few = {int(c): int(n) for c, n in zip(classes, counts, strict=True) if n < n_folds}
    if few:
        raise ValueError(
            f"{what}: class(es) {few} have fewer windows than the {n_folds} folds "
            "(window counts per class shown); lower the number of folds or add data"
        )
    if groups is not None:
        groups = np.asarray(groups)
        reps = {int(c): len(np.unique(groups[y == c])) for c in classes}
        few = {c: n for c, n in reps.items() if n < n_folds}
        if few:
            raise ValueError(
                f"{what}: class(es) {few} have fewer repetitions than the {n_folds} folds "
                "(repetition counts per class shown); lower the number of folds"
            )


def kfold_splits(y: np.ndarray, n_folds: int, seed: int, what: str,
                 groups=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded stratified k-fold ``(train, test)`` index pairs; grouped when ``groups`` given.

    With ``groups`` (repetitions) a repetition is never on both sides
    (``StratifiedGroupKFold``); without, the folds are the paper's window-level ones.
    Grouped folds can leave a class out of a test fold (repetitions that lack it, e.g. a
    recording left out as too short, landing together): that fold could not be scored,
    so it is refused here, naming its repetitions.
    """
    check_folds(y, n_folds, what, groups)
    index = np.zeros(len(y))
    if groups is None:
        splitter = StratifiedKFold(int(n_folds), shuffle=True, random_state=seed)
        return list(splitter.split(index, y))
    groups = np.asarray(groups)
    splitter = StratifiedGroupKFold(int(n_folds), shuffle=True, random_state=seed)
    folds = list(splitter.split(index, y, groups))
    classes = np.unique(y)
    for k, (_, test) in enumerate(folds):
        lacking = np.setdiff1d(classes, y[test])
        if lacking.size:
            reps = sorted(set(groups[test].tolist()), key=_natural)
            raise ValueError(f"{what}: fold {k + 1} of {n_folds} (repetition(s) {reps}) has "
                             f"no window of class(es) {lacking.tolist()}, so it cannot be "
                             "scored; lower the number of folds or leave out the repetitions "
                             "that lack a class")
    return folds


def repetition_folds(groups, y) -> list[tuple[np.ndarray, np.ndarray]]:
    """One outer fold per repetition: all its windows (every class and force) in the test.

    A repetition that lacks a class (a recording left out, e.g. truncated) cannot be
    scored by the sequence protocol, which draws every class: it is no test fold (a
    warning names it), and its windows still train the other folds.
    """
    groups, y = np.asarray(groups), np.asarray(y)
    values = sorted(set(groups.tolist()), key=_natural)
    classes = set(np.unique(y).tolist())
    complete = [v for v in values if set(np.unique(y[groups == v]).tolist()) == classes]
    for v in sorted(set(values) - set(complete), key=_natural):
        lacking = sorted(classes - set(np.unique(y[groups == v]).tolist()))
        warnings.warn(f"repetition {v} lacks class(es) {lacking}: it is no test fold (its "
                      "windows still train the other folds)", stacklevel=2)
    if len(complete) < 2:
        raise ValueError(f"repetition-wise validation needs at least 2 repetitions holding "
                         f"every class, found {complete}; use protocol.cv=windows")
    index = np.arange(len(groups))
    return [(index[groups != v], index[groups == v]) for v in complete]


def stratified_split(y: np.ndarray, fraction: float, seed: int,
                     groups=None) -> tuple[np.ndarray, np.ndarray]:
    """Indices (train, held out) with ``fraction`` of every class held out.

    At least one object per class is held out (so tiny training parts still validate):
    where the stratified draw leaves a small class out (imbalanced classes), one object of
    it, drawn with ``seed``, moves to the held-out part (every other draw is kept as it
    is); ``fraction <= 0``, a class with a single object, or too few objects to leave one
    per class on both sides hold nothing out. With ``groups`` whole repetitions are held
    out: ``round(fraction x repetitions)`` of them, at least one and never all, drawn with
    ``seed``; a single repetition holds nothing out, and a held-out repetition may lack a
    class (a recording left out as too short).
    """
    index = np.arange(len(y))
    if groups is not None:
        values = sorted(set(np.asarray(groups).tolist()), key=_natural)
        n_held = min(max(int(round(fraction * len(values))), 1), len(values) - 1)
        if fraction <= 0 or len(values) < 2:
            return index, index[:0]
        held = np.random.default_rng(seed).permutation(len(values))[:n_held]
        mask = np.isin(np.asarray(groups), [values[i] for i in held])
        return index[~mask], index[mask]
    _, counts = np.unique(y, return_counts=True)
    n_held = max(int(round(fraction * len(y))), len(counts))
    if fraction <= 0 or counts.min() < 2 or len(y) - n_held < len(counts):
        return index, index[:0]
    train, held = train_test_split(index, test_size=n_held, stratify=y, random_state=seed)
    y = np.asarray(y)
    lacking = np.setdiff1d(np.unique(y), y[held])
    if lacking.size:  # proportional allocation gave a small class no held-out object
        rng = np.random.default_rng(seed)
        moved = [rng.choice(train[y[train] == c]) for c in lacking]
        train, held = np.setdiff1d(train, moved), np.concatenate([held, moved])
    return np.sort(train), np.sort(held)


def _natural(value):
    """Repetitions in their natural order (``2 < 10``, ``rep2 < rep10``), whatever their type."""
    return natural_key(str(value))

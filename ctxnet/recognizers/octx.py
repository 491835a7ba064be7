"""Choosing the binding of OCtx: maximise SqCov of the sequence protocol by inner CV.

The objective of a binding is the mean SqCov over ``inner_folds`` stratified folds of the
*training part only* (the outer test fold is never seen). In each inner fold a
:class:`ClassifierBank` fits one classifier per distinct class set and predicts the inner
test objects once; every candidate binding is then scored by lookup
(:func:`ctxnet.protocol.scoring.score_binding`). The search is exhaustive when the
feasible set has at most ``max_exhaustive`` bindings, else the evolutionary algorithm.
Ties keep the first binding found (the optimiser's deterministic order).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.model_selection import StratifiedKFold

from ctxnet.boxes import optimise
from ctxnet.protocol.scoring import SequenceDraws, score_binding
from ctxnet.protocol.sequences import movement_sequences
from ctxnet.recognizers.bank import ClassifierBank, PrefixCache, array_key


@dataclass
class BindingChoice:
    """The chosen binding, its inner-CV SqCov and the search's bookkeeping."""

    binding: tuple[int, ...]
    score: float
    n_evaluations: int
    method: str
    n_fits: int


def check_folds(y: np.ndarray, n_folds: int, what: str) -> None:
    """Clear error when a class has fewer windows than folds."""
    classes, counts = np.unique(y, return_counts=True)
    few = {int(c): int(n) for c, n in zip(classes, counts) if n < n_folds}
    if few:
        raise ValueError(
            f"{what}: class(es) {few} have fewer windows than the {n_folds} folds "
            "(window counts per class shown); lower the number of folds or add data"
        )


def choose_binding(structure, base_estimator, X, y, *, inner_folds=3, n_repeats=20,
                   random_state=0, max_exhaustive=5000, search_params=None,
                   pipeline_params=None, prefix_cache=None, reuse=True) -> BindingChoice:
    """The binding maximising inner-CV SqCov (see the module docstring).

    ``reuse=False`` refits every box classifier for every binding: the slow reference the
    protocol benchmark compares with; both give the same binding and score.
    """
    check_folds(y, inner_folds, "OCtx inner cross-validation")
    pipeline_params = dict(pipeline_params or {})
    sequences = movement_sequences(structure)
    cache = prefix_cache if prefix_cache is not None else PrefixCache()
    splitter = StratifiedKFold(inner_folds, shuffle=True, random_state=random_state)
    parts = []
    for k, (train, test) in enumerate(splitter.split(X, y)):
        bank = ClassifierBank(base_estimator, X[train], y[train], prefix_cache=cache if reuse else None,
                              memoise=reuse, **pipeline_params)
        draws = SequenceDraws(sequences, n_repeats, seed=[random_state, k])
        parts.append((bank, X[test], y[test], array_key(X[test]), draws))

    def objective(binding) -> float:
        box_classes = structure.box_classes(binding)
        scores = []
        for bank, X_test, y_test, key, draws in parts:
            def predict_box(b, bank=bank, X_test=X_test, key=key):
                return bank.predict(box_classes[b], X_test, key)
            scores.append(score_binding(structure, binding, draws, y_test, predict_box)[1])
        return float(np.mean(scores))

    method = "exhaustive" if structure.n_feasible() <= max_exhaustive else "evolutionary"
    params = dict(search_params or {}) if method == "evolutionary" else {}
    result = optimise(structure, objective, method=method, seed=random_state, **params)
    return BindingChoice(tuple(int(c) for c in result.binding), float(result.score),
                         int(result.n_evaluations), method, sum(p[0].n_fits for p in parts))

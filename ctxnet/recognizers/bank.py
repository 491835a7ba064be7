"""A bank of box classifiers for one training part, fitted once per class set.

A box classifier depends only on the box's class set and the training windows (the first
of the two facts behind a fast protocol): across the bindings OCtx compares the same class
sets recur (``signalset3``: 160 bindings, 21 distinct class sets), so each is fitted once
per training part and its predictions on a test part computed once.

The scaler and the mutual-information selection do not depend on the base classifier
either, so a :class:`PrefixCache` shared between banks of different classifiers fits them
once per (training part, class set).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

import numpy as np
from sklearn.base import clone
from sklearn.pipeline import Pipeline

from ctxnet.recognizers.classifiers import box_pipeline


def array_key(*arrays: np.ndarray) -> str:
    """Content hash of arrays: identifies a training or test part without trusting ids."""
    digest = hashlib.blake2b(digest_size=16)
    for a in arrays:
        a = np.ascontiguousarray(a)
        digest.update(str((a.shape, a.dtype.str)).encode())
        digest.update(a.tobytes())
    return digest.hexdigest()


def class_key(class_set: Sequence) -> tuple:
    """A class set as a sorted tuple of plain Python values (ints, or labels of any kind)."""
    return tuple(sorted(c.item() if isinstance(c, np.generic) else c for c in class_set))


class PrefixCache:
    """Fitted ``scaler -> selector`` prefixes keyed by (training part, class set, params)."""

    def __init__(self):
        self._store: dict[tuple, list] = {}
        self.hits = 0
        self.misses = 0

    def fitted_prefix(self, template: Pipeline, key: tuple, X: np.ndarray, y: np.ndarray) -> list:
        if key in self._store:
            self.hits += 1
            return self._store[key]
        self.misses += 1
        # Fit each prefix step on the output of the previous one, as Pipeline.fit would.
        steps, Z = [], X
        for name, step in template.steps[:-1]:
            fitted = clone(step).fit(Z, y)
            Z = fitted.transform(Z)
            steps.append((name, fitted))
        self._store[key] = steps
        return steps


class ClassifierBank:
    """Box classifiers of one training part, memoised by class set.

    Parameters
    ----------
    base_estimator : str or classifier
        Paper name (``"svl"``...) or a scikit-learn classifier.
    X, y : training features and classes.
    selection_ratio, standardize, random_state : see :func:`box_pipeline`.
    prefix_cache : PrefixCache or None
        Share scaler/selector fits with banks of other classifiers.
    memoise : bool
        ``False`` refits on every request: the slow reference the benchmark compares with.
    """

    def __init__(self, base_estimator, X, y, *, selection_ratio=0.5, standardize=True,
                 random_state=0, prefix_cache: PrefixCache | None = None, memoise=True):
        self.template = box_pipeline(base_estimator, selection_ratio, standardize, random_state)
        self.X = np.asarray(X)
        self.y = np.asarray(y)
        self.prefix_cache = prefix_cache if memoise else None
        self.memoise = memoise
        self._train_key = array_key(self.X, self.y) if prefix_cache is not None else None
        self._params_key = (selection_ratio, standardize, random_state)
        self._fitted: dict[tuple[int, ...], Pipeline] = {}
        self._predicted: dict[tuple[tuple[int, ...], str], np.ndarray] = {}
        self.n_fits = 0

    def pipeline(self, class_set: Sequence[int]) -> Pipeline:
        """The fitted classifier of a class set (trained on those classes' windows only)."""
        class_set = class_key(class_set)
        if self.memoise and class_set in self._fitted:
            return self._fitted[class_set]
        mask = np.isin(self.y, class_set)
        missing = sorted(set(class_set) - set(np.unique(self.y[mask]).tolist()))
        if missing:
            raise ValueError(f"no training windows of class(es) {missing} for box classes "
                             f"{class_set}")
        X, y = self.X[mask], self.y[mask]
        if self.prefix_cache is not None:
            key = (self._train_key, class_set, self._params_key)
            prefix = self.prefix_cache.fitted_prefix(self.template, key, X, y)
            Z = X
            for _, step in prefix:
                Z = step.transform(Z)
            model = clone(self.template.steps[-1][1]).fit(Z, y)
            fitted = Pipeline([*prefix, (self.template.steps[-1][0], model)])
        else:
            fitted = clone(self.template).fit(X, y)
        self.n_fits += 1
        if self.memoise:
            self._fitted[class_set] = fitted
        return fitted

    def predict(self, class_set: Sequence[int], X_test: np.ndarray, test_key: str) -> np.ndarray:
        """Predictions of a class set's classifier for every object of a test part."""
        class_set = class_key(class_set)
        key = (class_set, test_key)
        if self.memoise and key in self._predicted:
            return self._predicted[key]
        out = self.pipeline(class_set).predict(X_test)
        if self.memoise:
            self._predicted[key] = out
        return out

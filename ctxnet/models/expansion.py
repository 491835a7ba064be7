"""The objects of one CtxNet fit, and how its training objects are made from them.

A fit holds windows (or features) with classes, repetitions and positions. Each training
of the fit (a selection training on an inner fold, the final network) draws its own
validation split first; only then are its training objects made, from its training
windows alone: dense windows (:func:`ctxnet.data.dense_windows`), augmented copies
(:class:`ctxnet.data.SignalAugment`), then the features. Validation and test objects are
never expanded.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import (
    check_array,
    check_consistent_length,
    column_or_1d,
    validate_data,
)

from ctxnet.checks import is_whole_number
from ctxnet.data import SignalAugment, check_disjoint, dense_windows
from ctxnet.features import column_channels


def check_expansion(dense_step, augment, n_copies, input_kind: str) -> SignalAugment | None:
    """The augmentation to apply (``None``: off), after checking the expansion settings.

    ``augment`` may be a :class:`SignalAugment`, a dict of its settings or ``None``.
    """
    if isinstance(augment, dict):
        unknown = sorted(set(augment) - {f.name for f in fields(SignalAugment)})
        if unknown:
            raise ValueError(f"model.augment.{unknown[0]} is not a SignalAugment setting; "
                             f"choose from {', '.join(f.name for f in fields(SignalAugment))}")
        augment = SignalAugment(**augment)
    if augment is not None and not isinstance(augment, SignalAugment):
        raise ValueError(f"augment must be a SignalAugment, a dict of its settings or None, "
                         f"got {type(augment).__name__}")
    if not is_whole_number(n_copies) or n_copies < 0:
        raise ValueError(f"n_copies must be an integer >= 0, got {n_copies!r}")
    if dense_step is not None and (not is_whole_number(dense_step) or dense_step < 1):
        raise ValueError(f"dense_step must be a positive number of samples or None, got "
                         f"{dense_step!r}")
    active = augment is not None and augment.active
    if active != bool(n_copies):  # one without the other changed nothing, without a word
        raise ValueError(
            "model.augment is set but model.n_copies=0, so no augmented copy is made: set "
            "model.n_copies (e.g. 2) or model.augment: null" if active else
            f"model.n_copies={n_copies} without an active model.augment would add identical "
            "copies: set model.augment (e.g. {scale: 0.3}) or model.n_copies: 0")
    augment = augment if active else None
    if (dense_step is not None or augment is not None) and input_kind != "windows":
        raise ValueError("dense_step and augment work on raw windows: give CtxNet its "
                         "features (features=DWTFeatures(), ...) or use a window encoder")
    return augment


def check_objects(estimator, X, reset: bool = False) -> np.ndarray:
    """``X`` as objects of ``estimator.input_kind``, validated as scikit-learn does.

    Features: float32 via ``validate_data``; windows: ``(n, T, C)``, in double precision
    when the estimator computes features itself (as outside). Sparse, complex, NaN/inf and
    wrongly shaped input are refused with a clear message; after fitting (``reset=False``)
    objects must have the shape seen in ``fit``.
    """
    minimum = 1 if reset else 0
    if estimator.input_kind == "features":
        return validate_data(estimator, X, reset=reset, dtype=np.float32,
                             ensure_min_samples=minimum)
    dtype = np.float32 if estimator.features is None else np.float64
    X = check_array(X, dtype=dtype, allow_nd=True, ensure_min_samples=minimum)
    if X.ndim != 3:
        raise ValueError(f"encoder {estimator.encoder_name!r} takes (n, T, C) windows, got X "
                         f"of shape {X.shape}")
    if not reset and tuple(X.shape[1:]) != estimator.window_shape_:
        raise ValueError(f"X has windows of shape {X.shape[1:]}, but "
                         f"{type(estimator).__name__} was fitted on windows of shape "
                         f"{estimator.window_shape_}")
    return X


def check_labels(X, y) -> np.ndarray:
    """``y`` as int64 class labels 0..C-1, one per object of ``X`` (scikit-learn's checks)."""
    y = column_or_1d(y, warn=True)
    check_classification_targets(y)
    check_consistent_length(X, y)
    if not np.issubdtype(y.dtype, np.number) or not np.array_equal(y, np.round(y)):
        raise ValueError("CtxNetClassifier takes integer class labels 0..C-1 (the "
                         f"structure's classes), got {np.unique(y)[:5].tolist()}")
    return y.astype(np.int64)


def network_objects(features, X) -> np.ndarray:
    """What the network takes for ``X``: its ``features``, or ``X`` itself, as C-ordered
    float32 (``torch.from_numpy`` refuses negative strides, and a Fortran-ordered array
    rounded differently in the last bit)."""
    if features is None:
        return np.ascontiguousarray(X, dtype=np.float32)
    return np.ascontiguousarray(features.transform(X), dtype=np.float32)


@dataclass
class TrainingSet:
    """One fit's inputs and the recipe of its training objects.

    Attributes
    ----------
    X : ndarray
        What ``fit`` received: windows ``(n, T, C)`` or features ``(n, F)``.
    y : ndarray (n,)
    groups : ndarray (n,) or None
        Repetitions (repetition-wise splits).
    positions : ndarray (n, 2) or None
        Recording and first sample of each window (needed for ``dense_step``).
    features : fitted extractor or None
        Turns windows into the network's objects; ``None``: ``X`` rows are the objects.
    dense_step : int or None
    augment : SignalAugment or None
    n_copies : int
    """

    X: np.ndarray
    y: np.ndarray
    groups: np.ndarray | None = None
    positions: np.ndarray | None = None
    features: object = None
    dense_step: int | None = None
    augment: SignalAugment | None = None
    n_copies: int = 0

    def __post_init__(self):
        if self.dense_step is not None:
            if self.positions is None:
                raise ValueError("dense_step needs the windows' positions: fit(X, y, "
                                 "positions=windows.positions()) (the protocol passes them)")
            self.positions = np.asarray(self.positions, dtype=np.int64)
            if self.positions.shape != (len(self.X), 2):
                raise ValueError(f"positions must have shape ({len(self.X)}, 2), got "
                                 f"{self.positions.shape}")
            check_disjoint(self.positions, self.X.shape[1])  # before any training
        self.objects = self.to_objects(self.X)

    def to_objects(self, X) -> np.ndarray:
        """The network's objects of ``X`` (see :func:`network_objects`)."""
        return network_objects(self.features, X)

    @cached_property
    def channels(self) -> np.ndarray | None:
        """``(C, F)`` booleans: the electrodes each feature column depends on
        (:func:`ctxnet.features.column_channels`); ``None`` where the objects are ``X`` as
        given: windows, whose last axis holds the channels (feature vectors given as ``X``
        have no such map: ``CtxNetClassifier.check_settings`` refuses them)."""
        return None if self.features is None else column_channels(self.features, self.X)

    def expander(self, index: np.ndarray, seed: int):
        """``expand(train)`` of one training on the objects ``index`` (``None``: nothing to do).

        ``train`` indexes ``index`` (the training's own split); the result is the training
        objects and classes made from the windows ``index[train]`` only.
        """
        if self.dense_step is None and self.augment is None:
            return None

        def expand(train):
            rows = index[train]
            windows, labels = self.X[rows], self.y[rows]
            if self.dense_step is not None:
                windows, source = dense_windows(windows, self.positions[rows],
                                                int(self.dense_step))
                labels = labels[source]
            if self.augment is not None:
                windows = self.augment.copies(windows, int(self.n_copies), [seed, len(rows)])
                labels = np.tile(labels, 1 + int(self.n_copies))
            return self.to_objects(windows), labels
        return expand

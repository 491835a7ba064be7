"""The protocol's settings and the names of its methods, validated before any work."""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from dataclasses import dataclass, field, fields
from typing import Any

from ctxnet.boxes import EAParams
from ctxnet.checks import is_integer
from ctxnet.data import CV_MODES, repetition_folds

METHODS = ("plain", "rctx", "octx")


@dataclass
class ProtocolConfig:
    """Settings of the protocol (defaults: the paper's).

    Attributes
    ----------
    n_folds : int
        Stratified outer folds.
    n_repeats : int
        R: object draws per movement sequence.
    inner_folds : int
        OCtx's inner cross-validation on the training part.
    seed : int
        Seeds folds, draws, RCtx's binding and every model.
    selection_ratio : float
        Share of features kept by mutual-information selection.
    standardize : bool
        Scale features before every base classifier.
    max_exhaustive : int
        OCtx: exhaustive search up to this many feasible bindings, else the EA.
    search_params : dict
        Parameters of the evolutionary algorithm (:class:`ctxnet.boxes.EAParams`).
    reuse : bool
        Fit each box class set once per training part (identical results, much faster).
    cv : {"windows", "repetitions"}
        ``windows``: the paper's window-level stratified folds; ``repetitions``: one outer
        fold per repetition, every inner split grouped by repetition too.
    """

    n_folds: int = 10
    n_repeats: int = 20
    inner_folds: int = 3
    seed: int = 0
    selection_ratio: float = 0.5
    standardize: bool = True
    max_exhaustive: int = 5000
    search_params: dict[str, Any] = field(default_factory=dict)
    reuse: bool = True
    cv: str = "windows"

    def __post_init__(self):
        if self.cv not in CV_MODES:
            raise ValueError(f"protocol.cv must be one of {CV_MODES}, not {self.cv!r}")
        limits = {"n_folds": (2, "at least 2"), "n_repeats": (1, "at least 1 draw"),
                  "inner_folds": (2, "at least 2"), "max_exhaustive": (0, ">= 0")}
        for key, (low, words) in limits.items():
            value = getattr(self, key)
            if not is_integer(value) or value < low:
                raise ValueError(f"protocol.{key}={value!r}: must be an integer, {words}")
        if not 0 < self.selection_ratio <= 1:
            raise ValueError(f"protocol.selection_ratio={self.selection_ratio!r}: must be in "
                             "(0, 1] (the share of features kept)")
        self._check_search_params()

    def _check_search_params(self) -> None:
        """The evolutionary search's settings, checked before any work (a misspelt key used
        to fail at the first OCtx cell, after its inner fits); unused where the search is
        exhaustive, but a key none would read is refused all the same."""
        known = [f.name for f in fields(EAParams)]
        unknown = sorted(set(self.search_params or {}) - set(known))
        if unknown:
            raise ValueError(f"protocol.search_params.{unknown[0]} is not a parameter of the "
                             f"evolutionary search; choose from {', '.join(known)}")
        try:
            EAParams(**(self.search_params or {}))
        except (TypeError, ValueError) as err:
            raise ValueError(f"protocol.search_params: {err}") from None

    @property
    def validation(self) -> str:
        """The validation in words, for captions: ``window CV, 10 stratified folds`` or
        ``repetition-wise CV, one outer fold per repetition``."""
        if self.cv == "repetitions":
            return "repetition-wise CV, one outer fold per repetition"
        return f"window CV, {self.n_folds} stratified folds"

    def n_outer_folds(self, groups=None, y=None) -> int:
        """Number of outer folds: ``n_folds``, or the repetitions in ``groups`` that hold
        every class of ``y`` (see :func:`ctxnet.data.repetition_folds`)."""
        if self.cv == "repetitions":
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # said once, when the folds are cut
                return len(repetition_folds(groups, y))
        return int(self.n_folds)


def check_method(method) -> str:
    """``method`` if it is one of :data:`METHODS` (exactly: lower case), else a ValueError.

    The one check every recognizer factory and job runs, so that no model is ever built
    under another method's name.

    >>> check_method("rctx")
    'rctx'
    >>> check_method("RCtx")
    Traceback (most recent call last):
    ...
    ValueError: unknown method 'RCtx'; choose from plain, rctx, octx (lower case)
    """
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose from {', '.join(METHODS)} "
                         "(lower case)")
    return method


def check_methods(methods: Iterable[str], classifiers: Iterable[str],
                  known_classifiers: Iterable[str]) -> None:
    """Clear errors for unknown method or classifier names.

    Examples
    --------
    >>> check_methods(["plain", "octx"], ["svl"], ["svl", "rf"])
    >>> check_methods(["octx"], ["svm"], ["svl", "rf"])
    Traceback (most recent call last):
    ...
    ValueError: unknown classifier 'svm'; choose from svl, rf
    """
    known_classifiers = tuple(known_classifiers)
    for m in methods:
        check_method(m)
    for c in classifiers:
        if c not in known_classifiers:
            raise ValueError(f"unknown classifier {c!r}; choose from "
                             f"{', '.join(known_classifiers)}")

"""The binding search of OCtx: one objective, one dispatch, for every recognizer.

OCtx chooses the binding that maximises the mean SqCov of the sequence protocol over
inner validation parts of the *training data only*. What differs between recognizers is
how they obtain a box's predictions for an inner validation part (the scikit-learn OCtx
fits one classifier per class set, CtxNet masks one shared head); what they share is all
of this module: each inner part is given as a *lookup* ``class_set -> predictions`` (one
prediction per validation object), the objective scores a binding by lookup with
:func:`ctxnet.criteria.scoring.score_binding`, and the search is exhaustive up to
``max_exhaustive`` feasible bindings, the evolutionary algorithm beyond
(:func:`ctxnet.boxes.optimise`). Ties keep the first binding found: in exhaustive search
the lexicographically smallest, in the evolutionary one the first the seeded run met. So
on tied inner SqCov (common with small validation parts) the two methods may choose
different bindings, and ``max_exhaustive`` decides which rule applies; each is
deterministic for a given seed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ctxnet.boxes import optimise
from ctxnet.criteria.scoring import SequenceDraws, score_binding
from ctxnet.criteria.sequences import movement_sequences

#: ``lookup(class_set) -> predictions`` of the box classifier of that (sorted) class set,
#: one per object of an inner validation part.
Lookup = Callable[[tuple[int, ...]], np.ndarray]

SEARCH_METHODS = ("auto", "exhaustive", "evolutionary")


def resolve_method(structure, method: str = "auto", max_exhaustive: int = 5000) -> str:
    """``exhaustive`` or ``evolutionary``: ``auto`` is exhaustive up to ``max_exhaustive``
    feasible bindings of ``structure``."""
    if method not in SEARCH_METHODS:
        raise ValueError(f"search method must be one of {SEARCH_METHODS}, not {method!r}")
    if method != "auto":
        return method
    return "exhaustive" if structure.n_feasible() <= max_exhaustive else "evolutionary"


@dataclass
class BindingChoice:
    """The chosen binding, its inner-validation SqCov and the search's bookkeeping.

    Attributes
    ----------
    binding : tuple of int
    score : float
        Mean SqCov over the inner validation parts.
    n_evaluations : int
        Distinct bindings scored.
    method : {"exhaustive", "evolutionary"}
    n_fits : int
        Trainings the lookups cost (classifiers fitted, or networks trained).
    """

    binding: tuple[int, ...]
    score: float
    n_evaluations: int
    method: str
    n_fits: int


def inner_draws(structure, n_repeats: int, seed: int, n_parts: int) -> list[SequenceDraws]:
    """The common random numbers of every inner part ``k``: seeded by ``(seed, k)``."""
    sequences = movement_sequences(structure)
    return [SequenceDraws(sequences, n_repeats, seed=[seed, k]) for k in range(n_parts)]


def search_binding(structure, lookups: Sequence[Lookup], y_val: Sequence[np.ndarray],
                   draws: Sequence[SequenceDraws], *, method: str = "auto",
                   max_exhaustive: int = 5000, search_params: dict | None = None,
                   seed: int = 0, n_fits: int = 0) -> BindingChoice:
    """The feasible binding of ``structure`` with the best mean SqCov over inner parts.

    Parameters
    ----------
    structure : BoxStructure
    lookups : sequence of callables
        Per inner part, ``lookup(class_set) -> predictions`` for its validation objects;
        memoise it, it is asked once per box and sequence step.
    y_val : sequence of ndarray
        The true classes of each inner part's validation objects.
    draws : sequence of SequenceDraws
        The common random numbers of each inner part (:func:`inner_draws`).
    method : {"auto", "exhaustive", "evolutionary"}
        ``auto``: exhaustive up to ``max_exhaustive`` feasible bindings, else evolutionary.
    search_params : dict or None
        Parameters of the evolutionary algorithm (:class:`ctxnet.boxes.EAParams`).
    seed : int
        Seeds the evolutionary algorithm.
    n_fits : int
        Recorded in the result (what the lookups cost).
    """
    method = resolve_method(structure, method, max_exhaustive)
    if not (len(lookups) == len(y_val) == len(draws)) or not lookups:
        raise ValueError("search_binding needs one lookup, y_val and draws per inner part "
                         f"(got {len(lookups)}, {len(y_val)}, {len(draws)})")
    parts = list(zip(lookups, y_val, draws, strict=True))

    def objective(binding) -> float:
        box_classes = structure.box_classes(binding)
        return float(np.mean([
            score_binding(structure, binding, part_draws, y,
                          lambda b, lookup=lookup: lookup(box_classes[b]))[1]
            for lookup, y, part_draws in parts]))

    params = dict(search_params or {}) if method == "evolutionary" else {}
    result = optimise(structure, objective, method=method, seed=seed, **params)
    return BindingChoice(tuple(int(c) for c in result.binding), float(result.score),
                         int(result.n_evaluations), method, int(n_fits))

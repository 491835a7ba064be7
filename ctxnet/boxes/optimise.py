"""``optimise``: solve optimisation problem 2 (the global movement-to-class binding).

``objective(binding) -> float`` is maximised over the feasible bindings of a structure.  It
is memoised: no binding is evaluated twice, and ``n_evaluations`` counts distinct bindings.
With ``n_jobs != 1`` the new bindings of a batch (the whole feasible set for ``exhaustive``,
one generation for ``evolutionary``) are evaluated in parallel with joblib; the objective
must then be picklable (a module-level function or a picklable callable object).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np
from joblib import Parallel, delayed

from .evolutionary import EAParams, evolve

if TYPE_CHECKING:  # pragma: no cover
    from .structure import BoxStructure

Binding = tuple[int, ...]
Objective = Callable[[Binding], float]
METHODS = ("exhaustive", "evolutionary")


@dataclass(frozen=True)
class OptimisationResult:
    """Outcome of :func:`optimise`.

    Attributes
    ----------
    binding : tuple of int
        Best binding found: the class of each secondary movement, in declared order.
    score : float
        Its objective value.
    n_evaluations : int
        Distinct bindings evaluated.
    history : list of float
        Best score so far: after each evaluation (``exhaustive``) or after the initial
        population and each generation (``evolutionary``).
    """

    binding: Binding
    score: float
    n_evaluations: int
    history: list[float]


class MemoisedObjective:
    """Objective wrapper that evaluates each distinct binding once (optionally in parallel).

    Parameters
    ----------
    objective : callable
        ``objective(binding) -> float``.
    n_jobs : int
        joblib ``n_jobs`` for batches of new bindings (1: sequential).
    """

    def __init__(self, objective: Objective, n_jobs: int = 1):
        self.objective = objective
        self.n_jobs = n_jobs
        self.cache: dict[Binding, float] = {}

    def __len__(self) -> int:
        return len(self.cache)

    def __call__(self, bindings: Sequence[Binding]) -> list[float]:
        new = list(dict.fromkeys(b for b in bindings if b not in self.cache))
        if self.n_jobs == 1 or len(new) < 2:
            values = [self.objective(b) for b in new]
        else:
            values = Parallel(n_jobs=self.n_jobs)(delayed(self.objective)(b) for b in new)
        for binding, value in zip(new, values, strict=True):
            value = float(value)
            if math.isnan(value):
                raise ValueError(f"objective returned NaN for binding {binding}")
            self.cache[binding] = value
        return [self.cache[b] for b in bindings]


def _exhaustive(structure: BoxStructure, memo: MemoisedObjective) -> OptimisationResult:
    bindings = structure.feasible_bindings()
    scores = np.asarray(memo(bindings))
    top = int(np.argmax(scores))  # first maximum: the lexicographically smallest binding
    history = np.maximum.accumulate(scores).tolist()
    return OptimisationResult(bindings[top], float(scores[top]), len(memo), history)


def optimise(structure: BoxStructure, objective: Objective, method: str = "exhaustive",
             seed: int | np.random.Generator | None = None, n_jobs: int = 1,
             **params: Any) -> OptimisationResult:
    """Find the feasible binding that maximises ``objective`` (optimisation problem 2).

    Parameters
    ----------
    structure : BoxStructure
        A problem-2 structure.
    objective : callable
        ``objective(binding) -> float`` with ``binding`` a tuple of ints (the class of
        each secondary movement, declared order).  Larger is better; NaN is an error.
    method : {"exhaustive", "evolutionary"}
        ``exhaustive`` evaluates every feasible binding (Algorithm 1) and is deterministic
        (ties go to the lexicographically smallest binding); ``evolutionary`` runs the
        paper's EA (see :class:`~ctxnet.boxes.evolutionary.EAParams`).
    seed : int, Generator or None
        Seed of the EA (ignored by ``exhaustive``); the same seed gives the same run.
    n_jobs : int
        joblib workers for evaluating batches of new bindings.
    **params
        EA parameters (defaults in brackets): ``population`` (8), ``generations`` (110),
        ``offspring`` per generation (``population``), ``stagnation`` (10), ``tournament`` (4),
        ``crossover_rate`` (0.1), ``mutation_rate`` (1.0), ``crossovers`` (``ox1``, ``ox2``
        uniformly), ``mutations`` (``{"swap": 0.7, "insert": 0.1, "scramble": 0.1,
        "inversion": 0.1}``), ``max_evaluations`` (None: no budget).  See
        :class:`~ctxnet.boxes.evolutionary.EAParams`.

    Returns
    -------
    OptimisationResult

    Raises
    ------
    ValueError
        Unknown method or invalid parameter value.
    TypeError
        Parameters the chosen method does not take.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {METHODS}")
    memo = MemoisedObjective(objective, n_jobs)
    if method == "exhaustive":
        if params:
            raise TypeError(f"method 'exhaustive' takes no parameters {sorted(params)}")
        return _exhaustive(structure, memo)
    known = {f.name for f in fields(EAParams)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise TypeError(f"unknown EA parameters {unknown}; expected some of {sorted(known)}")
    settings = EAParams(**params)
    rng = np.random.default_rng(seed)
    best, score, history = evolve(
        structure.permitted_classes(), lambda n: structure.sample_bindings(n, rng),
        memo, lambda: len(memo), rng, settings,
    )
    return OptimisationResult(best, score, len(memo), history)

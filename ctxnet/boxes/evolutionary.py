"""The paper's evolutionary algorithm for optimisation problem 2 (Section 4).

Representation: a chromosome is a binding, i.e. a permutation of the classes indexed by
secondary movement.  Initialisation: ``population`` feasible bindings drawn uniformly at
random.  Each generation: tournament selection of parent pairs; OX1 or OX2 order crossover
with probability ``crossover_rate`` (two children per pair, otherwise copies of the
parents); one of the swap, insert, scramble and inversion mutations per child with
probability ``mutation_rate``; repair of infeasible children to a nearest feasible
permutation under Kendall's tau distance (ties broken at random); fitness-based
(mu + lambda) replacement, which is elitist: the best binding always survives.  After
``stagnation`` generations without improvement the population is replaced by the best binding
plus ``population - 1`` uniformly drawn feasible ones.  The run stops after a fixed number of
``generations`` (or earlier once ``max_evaluations`` distinct bindings have been evaluated,
when that budget is set).

Choices the paper leaves open, and the defaults: a small population (8) bred mostly by
mutation, swap being drawn most often (0.7; insert, scramble and inversion 0.1 each) and
crossover rarely (0.1).  A binding's fitness depends on which class each movement gets, not
on the order of the sequence, so order crossovers and the shifting mutations are disruptive;
on ``signalset1`` (13,152 feasible bindings) these defaults found the optimum of a
separability objective more reliably within 5% of the exhaustive evaluations than
crossover-heavy settings (see ``benchmarks/optimisers.py``).  In the replacement, bindings
with equal fitness count once, so that equally good twins cannot fill the population.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ctxnet.checks import is_integer

from .operators import CROSSOVERS, MUTATIONS
from .repair import KendallRepair

Binding = tuple[int, ...]


@dataclass(frozen=True)
class EAParams:
    """Parameters of :func:`evolve` (all accepted as keywords by ``optimise``).

    Attributes
    ----------
    population : int
        Population size, constant over generations.
    generations : int
        Number of generations after the initial population.
    offspring : int or None
        Children per generation (default: ``population``).
    stagnation : int
        Generations without improvement before the population is restarted.
    tournament : int
        Tournament size of parent selection.
    crossover_rate, mutation_rate : float
        Probability of recombining a pair of parents / of mutating a child.
    crossovers, mutations : sequence of str or mapping of str to float
        Operators to draw from (``ox1, ox2``; ``swap, insert, scramble, inversion``):
        names are drawn uniformly, a mapping gives their relative weights.
    max_evaluations : int or None
        Optional budget of distinct evaluated bindings, checked between generations.
    """

    population: int = 8
    generations: int = 110
    offspring: int | None = None
    stagnation: int = 10
    tournament: int = 4
    crossover_rate: float = 0.1
    mutation_rate: float = 1.0
    crossovers: Sequence[str] | Mapping[str, float] = tuple(CROSSOVERS)
    mutations: Sequence[str] | Mapping[str, float] = field(
        default_factory=lambda: {"swap": 0.7, "insert": 0.1, "scramble": 0.1, "inversion": 0.1})
    max_evaluations: int | None = None

    def __post_init__(self):
        positive = {"population": self.population, "stagnation": self.stagnation,
                    "tournament": self.tournament}
        if self.offspring is not None:
            positive["offspring"] = self.offspring
        for name, value in positive.items():
            if not is_integer(value) or value < 1:
                raise ValueError(f"EA parameter {name!r} must be a positive integer, got {value!r}")
        if not is_integer(self.generations) or self.generations < 0:
            raise ValueError(f"EA parameter 'generations' must be >= 0, got {self.generations!r}")
        for name in ("crossover_rate", "mutation_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"EA parameter {name!r} must lie in [0, 1]")
        for name, table in (("crossovers", CROSSOVERS), ("mutations", MUTATIONS)):
            operator_weights(getattr(self, name), table, name)


def operator_weights(chosen, table: dict, name: str) -> tuple[list, np.ndarray]:
    """Operators and their probabilities from names (uniform) or a name -> weight mapping."""
    items = list(chosen.items()) if isinstance(chosen, Mapping) else [(op, 1.0) for op in chosen]
    if not items or any(op not in table or not w >= 0 for op, w in items) \
            or sum(w for _, w in items) <= 0:
        raise ValueError(f"EA parameter {name!r} must name some of {sorted(table)} (optionally "
                         f"as a mapping to non-negative weights), got {chosen!r}")
    weights = np.array([w for _, w in items], dtype=float)
    return [table[op] for op, _ in items], weights / weights.sum()


def _select(scores: np.ndarray, size: int, rng: np.random.Generator) -> int:
    """Tournament selection: the best of ``size`` individuals drawn with replacement."""
    contestants = rng.integers(len(scores), size=size)
    return int(contestants[np.argmax(scores[contestants])])


def _replace(pool: Sequence[Binding], scores: Sequence[float], size: int
             ) -> tuple[list[Binding], np.ndarray]:
    """Fitness-based elitist replacement: the ``size`` best of the pool, one per score."""
    # One survivor per distinct fitness value: equally good twins (e.g. two movements that
    # share the same boxes swapping their classes) would otherwise fill the population.
    first: dict[float, tuple[Binding, float]] = {}
    for binding, score in zip(pool, scores, strict=True):
        first.setdefault(score, (binding, score))
    ranked = sorted(first.values(), key=lambda item: -item[1])  # stable: ties keep pool order
    # Too few distinct scores (tiny feasible sets): repeat the ranking to keep the size.
    kept = [ranked[i % len(ranked)] for i in range(size)]
    return [b for b, _ in kept], np.array([s for _, s in kept])


def evolve(permitted: Sequence[Sequence[int]], sample: Callable[[int], list[Binding]],
           evaluate: Callable[[list[Binding]], list[float]], n_evaluated: Callable[[], int],
           rng: np.random.Generator, params: EAParams) -> tuple[Binding, float, list[float]]:
    """Run the EA.

    Parameters
    ----------
    permitted : sequence of sequences of int
        Permitted classes per secondary movement (defines feasibility and the repair).
    sample : callable
        ``sample(n)`` returns ``n`` uniformly drawn feasible bindings.
    evaluate : callable
        Memoised objective on a list of bindings.
    n_evaluated : callable
        Number of distinct bindings evaluated so far (for ``max_evaluations``).
    rng : numpy.random.Generator
    params : EAParams

    Returns
    -------
    binding, score, history
        Best binding, its score, and the best score after initialisation and each generation.
    """
    repair = KendallRepair(permitted, rng)  # random tie-breaks keep offspring diverse
    crossovers, cross_p = operator_weights(params.crossovers, CROSSOVERS, "crossovers")
    mutations, mutate_p = operator_weights(params.mutations, MUTATIONS, "mutations")
    n_children = params.offspring or params.population
    can_vary = len(permitted) >= 2  # one class: a single binding, nothing to vary

    pop = sample(params.population)
    scores = np.array(evaluate(pop))
    top = int(np.argmax(scores))
    best, best_score = pop[top], float(scores[top])
    history, stale = [best_score], 0
    for _ in range(params.generations):
        if params.max_evaluations is not None and n_evaluated() >= params.max_evaluations:
            break
        arrays = [np.asarray(b) for b in pop]
        children: list[Binding] = []
        while len(children) < n_children:
            a = arrays[_select(scores, params.tournament, rng)]
            b = arrays[_select(scores, params.tournament, rng)]
            if can_vary and rng.random() < params.crossover_rate:
                cross = crossovers[rng.choice(len(crossovers), p=cross_p)]
                pair = [cross(a, b, rng), cross(b, a, rng)]
            else:
                pair = [a.copy(), b.copy()]
            for child in pair:
                if can_vary and rng.random() < params.mutation_rate:
                    child = mutations[rng.choice(len(mutations), p=mutate_p)](child, rng)
                children.append(repair(child))
        children = children[:n_children]
        pop, scores = _replace(pop + children, [*scores.tolist(), *evaluate(children)],
                               params.population)
        if scores[0] > best_score:
            best, best_score, stale = pop[0], float(scores[0]), 0
        else:
            stale += 1
        if stale >= params.stagnation:
            # Restart: keep the best binding, refill with fresh uniform feasible ones.
            pop = [best, *sample(params.population - 1)]
            scores = np.array(evaluate(pop))
            stale = 0
            top = int(np.argmax(scores))  # a fresh binding may beat the best (last generation)
            if scores[top] > best_score:
                best, best_score = pop[top], float(scores[top])
        history.append(best_score)
    return best, best_score, history

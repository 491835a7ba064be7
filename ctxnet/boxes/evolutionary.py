"""The paper's evolutionary algorithm for optimisation problem 2 (Section 4).

Representation: a chromosome is a binding, i.e. a permutation of the classes indexed by
secondary movement.  Initialisation: ``population`` feasible bindings drawn uniformly at
random.  Each generation: tournament selection of parents, OX1 or OX2 order crossover (with
probability ``crossover_rate``, each producing two children), one of the swap, insert,
scramble and inversion mutations (with probability ``mutation_rate`` per child), repair of
infeasible children to the nearest feasible permutation under Kendall's tau distance, and
fitness-based (mu + lambda) replacement, which is elitist: the best binding always survives.
After ``stagnation`` generations without improvement the population is replaced by the best
binding plus ``population - 1`` uniformly drawn feasible ones.  The run stops after a fixed
number of ``generations`` (or earlier once ``max_evaluations`` distinct bindings have been
evaluated, when that budget is set).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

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
    crossovers, mutations : tuple of str
        Operators drawn uniformly (subsets of ``ox1, ox2`` and
        ``swap, insert, scramble, inversion``).
    max_evaluations : int or None
        Optional budget of distinct evaluated bindings, checked between generations.
    """

    population: int = 16
    generations: int = 40
    offspring: int | None = None
    stagnation: int = 8
    tournament: int = 3
    crossover_rate: float = 0.9
    mutation_rate: float = 0.4
    crossovers: tuple[str, ...] = tuple(CROSSOVERS)
    mutations: tuple[str, ...] = tuple(MUTATIONS)
    max_evaluations: int | None = None

    def __post_init__(self):
        positive = {"population": self.population, "stagnation": self.stagnation,
                    "tournament": self.tournament}
        if self.offspring is not None:
            positive["offspring"] = self.offspring
        for name, value in positive.items():
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"EA parameter {name!r} must be a positive integer, got {value!r}")
        if isinstance(self.generations, bool) or not isinstance(self.generations, int) \
                or self.generations < 0:
            raise ValueError(f"EA parameter 'generations' must be >= 0, got {self.generations!r}")
        for name in ("crossover_rate", "mutation_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"EA parameter {name!r} must lie in [0, 1]")
        for name, table in (("crossovers", CROSSOVERS), ("mutations", MUTATIONS)):
            chosen = getattr(self, name)
            if not chosen or any(op not in table for op in chosen):
                raise ValueError(f"EA parameter {name!r} must be a non-empty subset of "
                                 f"{sorted(table)}, got {chosen!r}")


def _select(scores: np.ndarray, size: int, rng: np.random.Generator) -> int:
    """Tournament selection: the best of ``size`` individuals drawn with replacement."""
    contestants = rng.integers(len(scores), size=size)
    return int(contestants[np.argmax(scores[contestants])])


def _replace(pool: Sequence[Binding], scores: Sequence[float], size: int
             ) -> tuple[list[Binding], np.ndarray]:
    """Fitness-based elitist replacement: the ``size`` best distinct bindings of the pool."""
    best: dict[Binding, float] = {}
    for binding, score in zip(pool, scores, strict=True):
        best.setdefault(binding, score)
    ranked = sorted(best.items(), key=lambda item: -item[1])  # stable: ties keep pool order
    # Too few distinct bindings (tiny feasible sets): repeat the ranking to keep the size.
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
    repair = KendallRepair(permitted)
    crossovers = [CROSSOVERS[name] for name in params.crossovers]
    mutations = [MUTATIONS[name] for name in params.mutations]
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
                cross = crossovers[int(rng.integers(len(crossovers)))]
                pair = [cross(a, b, rng), cross(b, a, rng)]
            else:
                pair = [a.copy(), b.copy()]
            for child in pair:
                if can_vary and rng.random() < params.mutation_rate:
                    child = mutations[int(rng.integers(len(mutations)))](child, rng)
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
        history.append(best_score)
    return best, best_score, history

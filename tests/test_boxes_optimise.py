"""optimise(): exhaustive and evolutionary search, memoisation, operators, parameters."""

import itertools
from pathlib import Path

import numpy as np
import pytest

from ctxnet.boxes import BoxStructure, OptimisationResult, optimise
from ctxnet.boxes.operators import CROSSOVERS, MUTATIONS

CONF = Path(__file__).resolve().parents[1] / "conf" / "structure"


def load(name):
    return BoxStructure.from_yaml(CONF / f"{name}.yaml")


class PairObjective:
    """Sum over boxes of fixed pairwise class weights (picklable for joblib)."""

    def __init__(self, structure, seed=0):
        self.structure = structure
        w = np.random.default_rng(seed).random((structure.n_classes,) * 2)
        self.weights = (w + w.T) / 2

    def __call__(self, binding):
        sets = self.structure.box_classes(binding)[1:]
        return float(sum(self.weights[i, j] for cs in sets
                         for i, j in itertools.combinations(cs, 2)))


class Counting:
    def __init__(self, objective):
        self.objective, self.calls = objective, []

    def __call__(self, binding):
        self.calls.append(binding)
        return self.objective(binding)


def test_exhaustive_is_the_maximum_and_memoised():
    s = load("signalset3")
    objective = Counting(PairObjective(s))
    result = optimise(s, objective)
    assert isinstance(result, OptimisationResult)
    scores = [objective.objective(b) for b in s.feasible_bindings()]
    assert result.score == max(scores)
    assert result.binding == s.feasible_bindings()[int(np.argmax(scores))]
    assert result.n_evaluations == len(objective.calls) == len(set(objective.calls)) == 160
    assert len(result.history) == 160 and result.history[-1] == result.score
    assert all(a <= b for a, b in itertools.pairwise(result.history))
    assert isinstance(result.binding, tuple) and all(type(c) is int for c in result.binding)


def test_exhaustive_parallel_is_identical():
    s = load("signalset2")
    objective = PairObjective(s, seed=3)
    assert optimise(s, objective, n_jobs=2) == optimise(s, objective)


def test_evolutionary_is_reproducible_and_feasible():
    s = load("signalset1")
    objective = PairObjective(s, seed=1)
    first = optimise(s, objective, method="evolutionary", seed=7, generations=10)
    again = optimise(s, objective, method="evolutionary", seed=7, generations=10)
    assert first == again
    assert s.is_feasible(first.binding)
    assert len(first.history) == 11
    assert all(a <= b for a, b in itertools.pairwise(first.history))
    other = optimise(s, objective, method="evolutionary", seed=8, generations=10)
    assert other.history != first.history or other.binding != first.binding


def test_evolutionary_finds_optimum_of_small_structure():
    s = load("signalset2")
    objective = PairObjective(s, seed=5)
    best = optimise(s, objective).score
    result = optimise(s, objective, method="evolutionary", seed=0)
    assert result.score == best
    assert result.n_evaluations <= s.n_feasible()


def test_evolutionary_respects_budget_and_parallel_evaluation():
    s = load("signalset1")
    objective = PairObjective(s)
    result = optimise(s, objective, method="evolutionary", seed=2, max_evaluations=50,
                      population=10, generations=100)
    assert result.n_evaluations < 50 + 2 * 10
    parallel = optimise(s, objective, method="evolutionary", seed=2, max_evaluations=50,
                        population=10, generations=100, n_jobs=2)
    assert parallel == result


def test_evolutionary_on_twelve_classes_runs_quickly():
    s = load("twelve_class")
    result = optimise(s, PairObjective(s), method="evolutionary", seed=0,
                      population=8, generations=5)
    assert s.is_feasible(result.binding)


def test_bad_arguments():
    s = load("signalset2")
    objective = PairObjective(s)
    with pytest.raises(ValueError, match="unknown method"):
        optimise(s, objective, method="annealing")
    with pytest.raises(TypeError, match="exhaustive"):
        optimise(s, objective, population=3)
    with pytest.raises(TypeError, match="unknown EA parameters"):
        optimise(s, objective, method="evolutionary", populaton=3)
    with pytest.raises(ValueError, match="population"):
        optimise(s, objective, method="evolutionary", population=0)
    with pytest.raises(ValueError, match="mutation_rate"):
        optimise(s, objective, method="evolutionary", mutation_rate=1.5)
    with pytest.raises(ValueError, match="crossovers"):
        optimise(s, objective, method="evolutionary", crossovers=("pmx",))
    with pytest.raises(ValueError, match="NaN"):
        optimise(s, lambda b: float("nan"))


@pytest.mark.parametrize("name", sorted(CROSSOVERS))
def test_crossovers_give_permutations(name):
    rng = np.random.default_rng(0)
    for _ in range(200):
        a, b = rng.permutation(9), rng.permutation(9)
        child = CROSSOVERS[name](a, b, rng)
        assert sorted(child.tolist()) == list(range(9))
    same = np.arange(6)
    assert CROSSOVERS[name](same, same.copy(), rng).tolist() == same.tolist()


def test_ox1_keeps_a_slice_of_the_first_parent():
    rng = np.random.default_rng(1)
    a, b = np.arange(8), np.arange(8)[::-1].copy()
    child = CROSSOVERS["ox1"](a, b, rng)
    kept = child == a
    runs = np.flatnonzero(np.diff(np.concatenate([[0], kept.astype(int), [0]])))
    assert len(runs) >= 2  # at least one contiguous run taken from the first parent


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_mutations_give_permutations(name):
    rng = np.random.default_rng(0)
    changed = 0
    for _ in range(100):
        a = rng.permutation(7)
        child = MUTATIONS[name](a, rng)
        assert sorted(child.tolist()) == list(range(7))
        changed += child.tolist() != a.tolist()
    assert changed > 50

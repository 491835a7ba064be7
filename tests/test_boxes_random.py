"""Property tests on random box structures (hypothesis, C <= 7): Algorithm 1 against brute
force, the Hall explanation of empty feasible sets, the Kendall repair and EA feasibility."""

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ctxnet.boxes import BoxStructure, InfeasibleStructureError, optimise
from ctxnet.boxes.feasible import algorithm1, brute_force_bindings, completion_counts
from ctxnet.boxes.repair import KendallRepair, kendall_tau

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@st.composite
def structure_dicts(draw, min_classes=1, max_classes=7, max_boxes=6):
    """A valid declaration: a random tree of boxes over C classes (feasible or not)."""
    n = draw(st.integers(min_classes, max_classes))
    primary = [f"p{i}" for i in range(n)]
    secondary = [f"s{k}" for k in range(n)]
    boxes: dict[str, dict] = {}
    interiors = {"initial": primary}
    openings: set[tuple[str, str]] = set()
    for i in range(draw(st.integers(0, max_boxes)) if n >= 2 else 0):
        parent = draw(st.sampled_from(sorted(interiors)))
        free = [m for m in interiors[parent] if (parent, m) not in openings]
        if not free:
            continue
        opener = draw(st.sampled_from(free))
        # Mostly secondary movements inside boxes, as in the paper; sometimes primaries too.
        pool = [m for m in secondary + draw(st.sampled_from([[], primary])) if m != opener]
        size = draw(st.integers(1, min(n - 1, len(pool))))
        interior = draw(st.lists(st.sampled_from(pool), min_size=size, max_size=size,
                                 unique=True))
        boxes[f"b{i}"] = {"opened_by": opener, "parent": parent, "interior": interior}
        interiors[f"b{i}"] = interior
        openings.add((parent, opener))
    return {"name": "random", "classes": [f"c{i}" for i in range(n)], "primary": primary,
            "secondary": secondary, "boxes": boxes}


def feasible_structures(max_classes):
    return structure_dicts(max_classes=max_classes).map(
        lambda d: BoxStructure.from_dict(d, check_feasible=False)
    ).filter(lambda s: s.n_feasible() > 0)


@SETTINGS
@given(structure_dicts())
def test_algorithm1_equals_brute_force(data):
    s = BoxStructure.from_dict(data, check_feasible=False)
    reference = brute_force_bindings(s)
    assert s.feasible_bindings() == reference
    assert s.n_feasible() == len(reference)
    if reference:
        BoxStructure.from_dict(data)  # the default check passes
    else:
        with pytest.raises(InfeasibleStructureError) as info:
            BoxStructure.from_dict(data)
        # The named movements really are a Hall violator, and boxes are named.
        moves = [s.secondary.index(m) for m in info.value.movements]
        allowed = set().union(*(s.permitted_classes()[k] for k in moves))
        assert len(allowed) < len(moves)
        assert info.value.boxes and set(info.value.boxes) <= {b.name for b in s.boxes}


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 6).flatmap(lambda n: st.lists(
    st.lists(st.integers(0, n - 1), max_size=n, unique=True), min_size=n, max_size=n)))
def test_counting_and_tree_agree_on_arbitrary_permitted_sets(permitted):
    n = len(permitted)
    expected = [perm for perm in itertools.permutations(range(n))
                if all(perm[k] in permitted[k] for k in range(n))]
    assert [tuple(row) for row in algorithm1(permitted).tolist()] == expected
    assert completion_counts(permitted)[0] == len(expected)


@SETTINGS
@given(feasible_structures(max_classes=6), st.randoms(use_true_random=False))
def test_repair_is_feasible_and_nearest(s, random):
    perm = list(range(s.n_classes))
    random.shuffle(perm)
    best = min(kendall_tau(perm, b) for b in s.feasible_bindings())
    # Deterministic tie-break (cached) and random tie-break (as in the EA).
    for rng in (None, np.random.default_rng(random.randrange(2**32))):
        repaired = KendallRepair(s.permitted_classes(), rng)(perm)
        assert s.is_feasible(repaired)
        assert kendall_tau(perm, repaired) == best
        if s.is_feasible(perm):
            assert repaired == tuple(perm)


def test_random_tie_break_reaches_every_nearest_permutation():
    # Position 1 may not hold class 1: (0, 2, 1) and (1, 0, 2) are both one swap away.
    permitted = [(0, 1, 2), (0, 2), (0, 1, 2)]
    repair = KendallRepair(permitted, np.random.default_rng(0))
    assert {repair((0, 1, 2)) for _ in range(50)} == {(0, 2, 1), (1, 0, 2)}
    assert KendallRepair(permitted)((0, 1, 2)) in {(0, 2, 1), (1, 0, 2)}


def test_kendall_tau_basics():
    assert kendall_tau([0, 1, 2, 3], [0, 1, 2, 3]) == 0
    assert kendall_tau([0, 1, 2, 3], [3, 2, 1, 0]) == 6
    assert kendall_tau([0, 1, 2, 3], [1, 0, 2, 3]) == 1


def test_repair_is_fast_for_twelve_classes():
    import time
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    s = BoxStructure.from_yaml(root / "conf" / "structure" / "twelve_class.yaml")
    repair = KendallRepair(s.permitted_classes())
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(20):
        assert s.is_feasible(repair(rng.permutation(12)))
    assert time.perf_counter() - start < 5.0


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(feasible_structures(max_classes=7), st.integers(0, 2**16))
def test_evolutionary_results_are_feasible(s, seed):
    weights = np.random.default_rng(seed).random((s.n_classes, s.n_classes))

    def objective(binding):
        return float(sum(weights[k, c] for k, c in enumerate(binding)))

    seen = []
    result = optimise(s, lambda b: seen.append(b) or objective(b), method="evolutionary",
                      seed=seed, population=6, generations=8, stagnation=3)
    assert s.is_feasible(result.binding)
    assert all(s.is_feasible(b) for b in seen)  # every evaluated child was repaired
    assert len(seen) == len(set(seen)) == result.n_evaluations
    assert result.score == objective(result.binding) == max(map(objective, seen))


def test_a_restart_binding_better_than_the_best_is_kept_on_the_last_generation():
    """The EA's restart draws fresh bindings; one better than the best so far must win even
    when no generation follows (hypothesis found a run returning a worse binding than one it
    had evaluated: classes=6, one box, seed 2)."""
    from ctxnet.boxes.evolutionary import EAParams, evolve

    target, draws = (2, 1, 0), iter([[(0, 1, 2), (1, 0, 2)], [(2, 1, 0)]])
    seen = []

    def evaluate(bindings):
        seen.extend(bindings)
        return [float(tuple(b) == target) for b in bindings]

    params = EAParams(population=2, generations=1, stagnation=1, crossover_rate=0.0,
                      mutation_rate=0.0)
    best, score, history = evolve([[0, 1, 2]] * 3, lambda n: next(draws), evaluate,
                                  lambda: len(seen), np.random.default_rng(0), params)
    assert (tuple(best), score) == (target, 1.0) and history == [0.0, 1.0]


def test_uniform_sampling_beyond_int64_counts():
    """Beyond 20 classes the completion counts are Python integers past int64: the draw
    stays exact and uniform (it raised "high is out of bounds for int64" before)."""
    from scipy.stats import chisquare

    from ctxnet.boxes.feasible import sample_feasible, uniform_below
    from tests.test_boxes_structure import load

    mine, numpy = np.random.default_rng(4), np.random.default_rng(4)
    # within int64: the very stream Generator.integers gives (seeded draws unchanged)
    assert [uniform_below(mine, 7) for _ in range(5)] == [numpy.integers(7) for _ in range(5)]
    n = 3 * 2 ** 70 + 5
    rng = np.random.default_rng(0)
    draws = [uniform_below(rng, n) for _ in range(3000)]
    assert all(0 <= d < n for d in draws)
    assert chisquare(np.bincount([d * 10 // n for d in draws], minlength=10)).pvalue > 1e-3
    s = load("signalset2")
    permitted = s.permitted_classes()
    # every count times 2**70: the same proportions, as Python integers past int64
    scaled = np.array([int(c) << 70 for c in completion_counts(permitted)], dtype=object)
    index = {b: i for i, b in enumerate(s.feasible_bindings())}
    samples = sample_feasible(scaled, permitted, np.random.default_rng(3), 4800)
    assert chisquare(np.bincount([index[b] for b in samples], minlength=48)).pvalue > 1e-3

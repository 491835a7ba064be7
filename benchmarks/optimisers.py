"""Benchmark of the binding optimisers of :mod:`ctxnet.boxes` (issue 3).

Objective with a known optimum: a sum over the boxes 1..L of fixed pairwise
class-separability weights, ``Q(s) = sum_l sum_{i<j in C_l(s)} w_ij``.  The weights are
distances between class centroids drawn from a standard normal distribution in a 3-d feature
space (a stand-in for the separability of class-conditional Gaussians), fixed by a seed.

Targets: on ``signalset1`` the EA (default parameters) finds the exhaustive optimum in at
least 9 of 10 seeds using at most 5% of the evaluations of exhaustive search; on the
synthetic 12-class structure an EA run completes within 10 minutes.  A robustness row
repeats the EA over further weight matrices, and a random-search row (uniform feasible
bindings, same number of evaluations as the EA) shows what the EA adds.

Run: ``.venv/bin/python -m benchmarks.optimisers`` (about a minute on two cores).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

# Run as a script, Python puts benchmarks/ first on sys.path, where benchmarks/ctxnet.py would
# shadow the ctxnet package; drop that entry (the package is installed in the venv).
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

from ctxnet.boxes import BoxStructure, optimise  # noqa: E402
from ctxnet.jobs.errors import report_user_errors  # noqa: E402

CONF = Path(__file__).resolve().parents[1] / "conf" / "structure"


class Separability:
    """``Q(binding)``: summed pairwise centroid distances of every box's class set."""

    def __init__(self, structure: BoxStructure, seed: int, dim: int = 3):
        centroids = np.random.default_rng(seed).normal(size=(structure.n_classes, dim))
        self.weights = np.linalg.norm(centroids[:, None] - centroids[None], axis=-1)
        self.structure = structure

    def __call__(self, binding: tuple[int, ...]) -> float:
        sets = self.structure.box_classes(binding)[1:]
        return float(sum(self.weights[i, j] for classes in sets
                         for i, j in itertools.combinations(classes, 2)))


def ea_runs(structure, objective, optimum, seeds, desc):
    """EA with default parameters over ``seeds``: successes, evaluations, seconds per run."""
    hits, evaluations, seconds = 0, [], []
    for seed in tqdm(seeds, desc=desc, leave=False):
        start = time.perf_counter()
        result = optimise(structure, objective, method="evolutionary", seed=seed)
        seconds.append(time.perf_counter() - start)
        hits += bool(np.isclose(result.score, optimum, rtol=0, atol=1e-9))
        evaluations.append(result.n_evaluations)
    return hits, evaluations, seconds


def random_search_hits(structure, objective, optimum, budgets, seed=0):
    """Uniform random feasible sampling with the EA's budgets (distinct bindings)."""
    rng = np.random.default_rng(seed)
    hits = 0
    for budget in budgets:
        seen: set[tuple[int, ...]] = set()
        while len(seen) < budget:
            seen.update(structure.sample_bindings(budget - len(seen), rng))
        hits += any(np.isclose(objective(b), optimum, rtol=0, atol=1e-9) for b in seen)
    return hits


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--weights-seed", type=int, default=0)
    parser.add_argument("--robustness", type=int, default=10,
                        help="further weight matrices for the robustness row (0: skip)")
    args = parser.parse_args(argv)
    if args.robustness < 0:  # before the EA runs, not after them
        parser.error(f"--robustness {args.robustness}: give a number of weight matrices >= 0 "
                     "(0: skip the row)")
    seeds = range(10)

    s1 = BoxStructure.from_yaml(CONF / "signalset1.yaml")
    objective = Separability(s1, args.weights_seed)
    start = time.perf_counter()
    exhaustive = optimise(s1, objective, method="exhaustive")
    exhaustive_s = time.perf_counter() - start
    n_optimal = sum(np.isclose(objective(b), exhaustive.score, rtol=0, atol=1e-9)
                    for b in s1.feasible_bindings())
    hits, evaluations, seconds = ea_runs(s1, objective, exhaustive.score, seeds, "signalset1 EA")
    random_hits = random_search_hits(s1, objective, exhaustive.score, evaluations)

    robust_hits, robust_evals = [], []
    for w in tqdm(range(1, args.robustness + 1), desc="robustness", leave=False):
        other = Separability(s1, args.weights_seed + w)
        best = optimise(s1, other).score
        h, e, _ = ea_runs(s1, other, best, seeds, f"weights {w}")
        robust_hits.append(h)
        robust_evals += e

    s12 = BoxStructure.from_yaml(CONF / "twelve_class.yaml")
    objective12 = Separability(s12, args.weights_seed)
    start = time.perf_counter()
    result12 = optimise(s12, objective12, method="evolutionary", seed=0)
    s12_seconds = time.perf_counter() - start

    n_ex = exhaustive.n_evaluations
    rows = [
        ("signalset1: feasible bindings (exhaustive evaluations)", f"{n_ex}"),
        ("signalset1: optimal bindings (ties)", f"{n_optimal}"),
        ("signalset1: exhaustive wall time", f"{exhaustive_s:.2f} s"),
        ("signalset1: EA finds the optimum (10 seeds)", f"{hits}/10"),
        ("signalset1: EA evaluations, max over seeds (mean)",
         f"{max(evaluations)} ({np.mean(evaluations):.0f})"),
        ("signalset1: EA / exhaustive evaluations, max over seeds",
         f"{max(evaluations) / n_ex:.1%}"),
        ("signalset1: EA wall time per run, mean (max)",
         f"{np.mean(seconds):.2f} s ({max(seconds):.2f} s)"),
        ("signalset1: random search, same budgets, finds the optimum", f"{random_hits}/10"),
    ]
    if args.robustness:
        rows += [
            (f"signalset1: EA over {args.robustness} further weight matrices x 10 seeds",
             f"{sum(robust_hits)}/{10 * args.robustness}"),
            ("signalset1: further weight matrices where the EA succeeds in >= 9/10 seeds",
             f"{sum(h >= 9 for h in robust_hits)}/{args.robustness} "
             f"(per matrix: {', '.join(map(str, robust_hits))})"),
            ("signalset1: their EA / exhaustive evaluations, max",
             f"{max(robust_evals) / n_ex:.1%}"),
        ]
    rows += [
        ("twelve_class: feasible bindings (12! = 479,001,600 permutations)",
         f"{s12.n_feasible():,}"),
        ("twelve_class: EA evaluations", f"{result12.n_evaluations}"),
        ("twelve_class: EA wall time (one run, default parameters)", f"{s12_seconds:.2f} s"),
    ]
    table = "\n".join(["| figure | value |", "|---|---|",
                       *(f"| {name} | {value} |" for name, value in rows)])
    print(table)
    return table


if __name__ == "__main__":
    report_user_errors(main)()  # a user's mistake: one line (HYDRA_FULL_ERROR=1: traceback)

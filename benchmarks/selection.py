"""Time ``mutual_info_classif_fast`` against scikit-learn's ``mutual_info_classif``.

Usage: ``python -m benchmarks.selection [--repeats 20] [--sklearn-repeats 3]``.
Both run in the same process on the same data; each time is the best of its repeats
(wall clock), and the last column checks that the two agree.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import sklearn
from sklearn.feature_selection import mutual_info_classif

from ctxnet.jobs.errors import report_user_errors
from ctxnet.recognizers.selection import mutual_info_classif_fast

CASES = [(400, 192, 6), (200, 192, 3)]  # (n_samples, n_features, n_classes)


def make_data(n_samples, n_features, n_classes, seed=0):
    """sEMG-like features: class-dependent means on a third of them, noise elsewhere."""
    rng = np.random.default_rng(seed)
    y = np.arange(n_samples) % n_classes
    X = rng.standard_normal((n_samples, n_features))
    informative = rng.random(n_features) < 1 / 3
    X[:, informative] += rng.standard_normal((n_classes, informative.sum()))[y]
    return X, y


def best_time(fn, repeats):
    """Best wall-clock seconds of ``repeats`` calls, and the last result."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20, help="repeats of the fast version")
    parser.add_argument("--sklearn-repeats", type=int, default=3, help="repeats of sklearn")
    args = parser.parse_args()

    versions = f"scikit-learn {sklearn.__version__}, numpy {np.__version__}"
    print(f"{versions}, {platform.machine()}, {os.cpu_count()} CPUs")
    print()
    print("| samples x features | classes | sklearn (ms) | fast (ms) | speed-up | max abs diff |")
    print("|---|---|---|---|---|---|")
    for n_samples, n_features, n_classes in CASES:
        X, y = make_data(n_samples, n_features, n_classes)
        mutual_info_classif_fast(X, y, random_state=0)  # warm-up (imports, caches)
        t_ref, ref = best_time(
            lambda X=X, y=y: mutual_info_classif(
                X, y, discrete_features=False, n_neighbors=3, random_state=0
            ),
            args.sklearn_repeats,
        )
        t_fast, got = best_time(
            lambda X=X, y=y: mutual_info_classif_fast(X, y, n_neighbors=3, random_state=0),
            args.repeats,
        )
        print(
            f"| {n_samples} x {n_features} | {n_classes} | {t_ref * 1e3:.1f} | "
            f"{t_fast * 1e3:.2f} | {t_ref / t_fast:.0f}x | {np.max(np.abs(got - ref)):.1e} |"
        )


if __name__ == "__main__":
    report_user_errors(main)()  # a user's mistake: one line (HYDRA_FULL_ERROR=1: traceback)

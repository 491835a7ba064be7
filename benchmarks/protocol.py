"""Protocol speed: one real subject, 5 base classifiers x 3 methods x 10 folds.

``contraction_intensity`` subject S1 (6 active classes, all force levels), structure
``signalset3`` (160 feasible bindings, 21 distinct box class sets). The whole subject runs
with reuse (each class set fitted once per training part, predictions looked up); the
reference without reuse refits every box classifier for every candidate binding. The
reference is too slow to run in full on 2 cores, so it runs on ``--ref-folds`` outer folds
and its time is scaled to 10 folds (folds cost the same: same sizes, same bindings). The
rows of those folds must be identical with and without reuse, and for n_jobs 1 and 2.

    .venv/bin/python -m benchmarks.protocol [--subject S1] [--ref-folds 1]

(run as a module: a script run by path would import benchmarks/ctxnet.py as ``ctxnet``)
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd
from tqdm.auto import tqdm

from ctxnet.boxes import BoxStructure
from ctxnet.conf import CONF_DIR
from ctxnet.data import ContractionIntensity
from ctxnet.features import DWTFeatures
from ctxnet.jobs import RecognizerFactory
from ctxnet.jobs.errors import report_user_errors
from ctxnet.protocol import ProtocolConfig, evaluate_subject

REPO = Path(__file__).resolve().parents[1]
CLASSIFIERS = ["svl", "svr", "nb", "nn", "rf"]
METHODS = ["plain", "rctx", "octx"]


def run(structure, X, y, folds, cfg, n_jobs=1, label=""):
    cells = [(c, m, f) for c in CLASSIFIERS for m in METHODS for f in folds]
    bar = tqdm(total=len(cells), desc=label, unit="cell", leave=False)
    start = time.perf_counter()
    rows = evaluate_subject(structure, X, y, cells, cfg, RecognizerFactory(), n_jobs=n_jobs,
                            on_rows=lambda done: bar.update(len(done)))
    seconds = time.perf_counter() - start
    bar.close()
    frame = pd.DataFrame(rows).sort_values(["classifier", "method", "fold"]).reset_index(drop=True)
    return frame.drop(columns=["fit_seconds"]), seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=str(REPO.parent / "shared/data/contraction_intensity"))
    parser.add_argument("--subject", default="S1")
    parser.add_argument("--ref-folds", type=int, default=1,
                        help="outer folds (1-10) the no-reuse reference runs on")
    args = parser.parse_args()
    if not 1 <= args.ref_folds <= 10:  # before the reuse runs, not after them
        parser.error(f"--ref-folds {args.ref_folds}: give 1-10 of the 10 outer folds")

    source = ContractionIntensity(root=args.root, subjects=[args.subject],
                                  classes=[2, 3, 4, 5, 6, 7])
    windows = source.windows()
    print("computing DWT features (the first call compiles the kernels)", flush=True)
    X, y = DWTFeatures().fit_transform(windows.X), windows.y
    structure = BoxStructure.from_yaml(CONF_DIR / "structure" / "signalset3.yaml")
    print(f"subject {args.subject}: {len(y)} windows, {X.shape[1]} features, "
          f"{structure.n_feasible()} bindings, {len(structure.class_sets())} class sets")

    fast, t_fast = run(structure, X, y, range(10), ProtocolConfig(), label="reuse, n_jobs=1")
    print(f"reuse, n_jobs=1: {t_fast:.1f} s", flush=True)
    fast2, t_fast2 = run(structure, X, y, range(10), ProtocolConfig(), n_jobs=2,
                         label="reuse, n_jobs=2")
    print(f"reuse, n_jobs=2: {t_fast2:.1f} s", flush=True)
    ref_folds = list(range(args.ref_folds))
    slow, t_slow = run(structure, X, y, ref_folds, ProtocolConfig(reuse=False),
                       label="no reuse")
    print(f"no reuse, {len(ref_folds)} fold(s): {t_slow:.1f} s", flush=True)
    t_slow_full = t_slow * 10 / len(ref_folds)

    same_jobs = fast.equals(fast2)
    same_reuse = fast[fast.fold.isin(ref_folds)].reset_index(drop=True).equals(slow)
    print()
    print("| run | cells | seconds | vs reuse, n_jobs=1 |")
    print("|---|---|---|---|")
    print(f"| reuse, n_jobs=1 | {len(fast)} | {t_fast:.1f} | 1.0x |")
    print(f"| reuse, n_jobs=2 | {len(fast2)} | {t_fast2:.1f} | {t_fast / t_fast2:.2f}x faster |")
    print(f"| no reuse ({len(ref_folds)} fold(s) measured: {t_slow:.1f} s), scaled to 10 folds "
          f"| {len(slow) * 10 // len(ref_folds)} | {t_slow_full:.0f} | "
          f"{t_slow_full / t_fast:.0f}x slower |")
    print()
    print(f"identical rows for n_jobs 1 and 2: {same_jobs}; with and without reuse: {same_reuse}")
    best = min(t_fast, t_fast2)
    print(f"target <= 60 s for the subject: {'met' if best <= 60 else 'MISSED'} ({best:.1f} s); "
          f">= 10x faster than refitting: {'met' if t_slow_full / t_fast >= 10 else 'MISSED'}")
    summary = fast.groupby(["classifier", "method"])[["sqcov", "zo"]].mean().unstack("method")
    print()
    print(summary.round(3).to_string())


if __name__ == "__main__":
    report_user_errors(main)()  # a user's mistake: one line (HYDRA_FULL_ERROR=1: traceback)

"""Per-decision latency of the online controller on CPU.

One decision is what the controller does at the offset (or timeout) of a contraction:
segment -> windows -> features -> the current box's classifier -> combined scores ->
movement (the state machine's transition). It is timed with
``Controller.decide_segment`` on ``--decisions`` random 500 ms segments (1000 Hz, 8
channels: one window) of held-out synthetic recordings, after ``--warmup`` untimed ones;
the state machine runs freely, so every box's classifier is exercised.

Models: the context recognizer with ``svl`` (its scikit-learn pipelines, and the same
folded into one matrix product per box, ``fold_linear=True``) and, where ``ctxnet.models`` and
torch are installed, CtxNet with the MLP encoder on DWT features, under torch and under
onnxruntime (if installed). Decisions run on one thread (the controller's default
``threads=1``; onnxruntime's session is single-threaded too).

Usage::

    python -m benchmarks.latency [--decisions 500] [--warmup 50] [--segment-ms 500]

Prints a Markdown table: median and 99th percentile per decision (wall clock, and the
thread's CPU time, which other processes on the machine do not inflate), the feature
share, and the target check on the wall-clock median (<= 1 ms for svl, <= 2 ms for
CtxNet), far inside the 100-125 ms controller delay users tolerate.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from benchmarks.features import cpu_name
from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures
from ctxnet.jobs.errors import report_user_errors
from ctxnet.online import Controller
from ctxnet.recognizers import ContextRecognizer

FS = 1000.0
STRUCTURE = os.path.join(os.path.dirname(__file__), "..", "conf", "structure", "signalset3.yaml")
TARGETS = {"svl": 1.0, "CtxNet (MLP)": 2.0}


def data():
    """Training windows and held-out recordings (synthetic, 1000 Hz, 8 channels)."""
    train = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=4, sampling_rate=FS,
                         hard_subject=None)
    test = SyntheticEMG(n_subjects=1, n_trials=1, trial_seconds=4, sampling_rate=FS,
                        hard_subject=None, seed=1)
    windows = train.windows()
    features = DWTFeatures().fit(windows.X)
    recs, _, _ = test.recordings()
    return windows, features, features.transform(windows.X), [r.signal for r in recs]


def segments(signals, n, length, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        x = signals[rng.integers(len(signals))]
        start = int(rng.integers(x.shape[0] - length + 1))
        out.append(np.ascontiguousarray(x[start:start + length]))
    return out


def time_decisions(controller, segs, warmup):
    """Milliseconds per decision (wall and CPU time) and per feature pass (wall).

    The CPU time of the thread is what the decision costs whatever else the machine
    runs; the wall time is what the user waits, preemptions by other processes included.
    """
    controller.reset()
    for seg in segs[:warmup]:
        controller.decide_segment(seg)
    wall, cpu, feats = [], [], []
    for seg in segs[warmup:]:
        tick, tock = time.perf_counter(), time.thread_time()
        controller.decide_segment(seg)
        wall.append(time.perf_counter() - tick)
        cpu.append(time.thread_time() - tock)
        windows = controller.segment_windows(seg)
        tick = time.perf_counter()
        controller.features.transform(windows)
        feats.append(time.perf_counter() - tick)
    return (np.asarray(v) * 1e3 for v in (wall, cpu, feats))


def controllers(windows, features, X):
    """(model, backend, controller) for every model available here."""
    structure = BoxStructure.from_yaml(STRUCTURE)
    svl = ContextRecognizer(structure, "svl", binding="random").fit(X, windows.y)
    yield "svl", "scikit-learn", Controller(svl, features, fs=FS)
    yield "svl", "folded linear", Controller(svl, features, fs=FS, fold_linear=True)
    try:
        from ctxnet.models import CtxNetClassifier
    except ImportError as exc:
        print(f"(CtxNet skipped: {exc})\n")
        return
    net = CtxNetClassifier(structure, "mlp", max_epochs=5, patience=None).fit(X, windows.y)
    yield "CtxNet (MLP)", "torch", Controller(net, features, fs=FS)
    try:
        from ctxnet.online.onnx_export import OnnxScorer

        scorer = OnnxScorer.from_recognizer(net)
    except ImportError as exc:
        print(f"(onnxruntime skipped: {exc})\n")
        return
    yield "CtxNet (MLP)", "onnxruntime", Controller(net, features, fs=FS, scorer=scorer)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--decisions", type=int, default=500, help="timed decisions per model")
    parser.add_argument("--warmup", type=int, default=50, help="untimed decisions first")
    parser.add_argument("--segment-ms", type=float, default=500.0, help="segment length")
    args = parser.parse_args(argv)

    windows, features, X, signals = data()
    segs = segments(signals, args.warmup + args.decisions, int(round(args.segment_ms * FS / 1000)))
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    rows = []
    for model, backend, controller in controllers(windows, features, X):
        print(f"timing {model} on {backend}: {args.decisions} decisions...", flush=True)
        rows.append((model, backend, *time_decisions(controller, segs, args.warmup)))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{cpu_name()}, {cores} cores, load average {load:.2f}; {args.decisions} decisions "
          f"of {args.segment_ms:.0f} ms x 8 channels at {FS:.0f} Hz, one thread\n")
    print("| model | backend | median (ms) | p99 (ms) | CPU time median / p99 (ms) "
          "| features, median (ms) | target median (ms) | met |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    for model, backend, wall, cpu, feats in rows:
        median, target = np.median(wall), TARGETS[model]
        print(f"| {model} | {backend} | {median:.3f} | {np.percentile(wall, 99):.3f} "
              f"| {np.median(cpu):.3f} / {np.percentile(cpu, 99):.3f} | {np.median(feats):.3f} "
              f"| {target:.0f} | {'yes' if median <= target else 'no'} |")
    print("\nBudget: 100-125 ms of controller delay is what users tolerate.")


if __name__ == "__main__":
    report_user_errors(main)()  # a user's mistake: one line (HYDRA_FULL_ERROR=1: traceback)

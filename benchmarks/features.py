"""Throughput of ``ctxnet.features``: the compiled batched extractors against a per-window loop.

Both are timed in the same run, on the same seeded Gaussian windows (8 channels
x 500 and x 1000 samples). The per-window loop is the straightforward code a
user would write without batching, one window and one channel at a time:

- DWT: for each window, for each channel, ``pywt.wavedec(x, "db6", level=3)``
  of the 1-D signal; then for each band ``c``: MAV ``np.mean(np.abs(c))``, SSC
  rate ``np.mean(d[:-1] * d[1:] < 0)`` with ``d = np.diff(c)``, and the AR(3)
  fit ``np.linalg.lstsq`` of ``c[3:]`` on the lagged design matrix
  ``[1, c[t-1], c[t-2], c[t-3]]``; the values are put in the extractor's
  column order.
- TD: for each window, for each channel: ``np.mean(np.abs(x))``,
  ``np.sum(np.abs(np.diff(x)))``, and the zero crossings and slope sign
  changes counted with numpy on the 1-D signal.

The loop computes the same features: its output on the timed subset is checked
against the batched output of the timed run (``rtol=1e-8``) before any figure
is printed.

Every figure is the best of ``--repeats`` runs, as windows per second of wall
time and, because the machine may be loaded by other processes, also per
CPU-second of this process (``time.process_time``, all threads). Batched
figures are for ``n_jobs=1`` and ``n_jobs=-1`` (threads over chunks of
windows; the kernels release the GIL). The first call of each extractor,
which loads the compiled kernel from numba's cache (or compiles it, on a
machine's first run), is done before timing and reported in the header.

Usage::

    python -m benchmarks.features [--windows 4000] [--loop-windows 200] [--repeats 3]

Prints a Markdown table. The target is >= 20,000 windows/s and >= 50x the loop
(the faster batched figure) for the DWT features at 8 x 500 and 8 x 1000; it
is checked on wall time and on CPU time.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pywt

from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.jobs.errors import report_user_errors

TARGET_RATE = 20_000
TARGET_SPEEDUP = 50
N_CHANNELS = 8


def loop_dwt(X, wavelet="db6", level=3, order=3):
    """Per-window, per-channel DWT features (see the module docstring)."""
    rows = []
    for window in X:
        per_channel = []  # [channel][band] -> [mav, ssc, ar0 .. ar<order>]
        for ch in range(window.shape[1]):
            per_band = []
            for c in pywt.wavedec(window[:, ch], wavelet, level=level):
                mav = np.mean(np.abs(c))
                d = np.diff(c)
                ssc = np.mean(d[:-1] * d[1:] < 0)
                lags = [c[order - k : len(c) - k] for k in range(1, order + 1)]
                design = np.column_stack([np.ones(len(c) - order), *lags])
                beta = np.linalg.lstsq(design, c[order:], rcond=None)[0]
                per_band.append([mav, ssc, *beta])
            per_channel.append(per_band)
        # Column order: band, then channel, then statistic.
        rows.append(np.array(per_channel).transpose(1, 0, 2).ravel())
    return np.array(rows)


def loop_td(X, threshold=0.0):
    """Per-window, per-channel Hudgins features (see the module docstring)."""
    rows = []
    for window in X:
        row = []
        for ch in range(window.shape[1]):
            x = window[:, ch]
            d = np.diff(x)
            big = np.abs(d) >= threshold
            zc = np.count_nonzero((x[:-1] * x[1:] < 0) & big)
            ssc = np.count_nonzero((d[:-1] * d[1:] < 0) & (big[:-1] | big[1:]))
            row += [np.mean(np.abs(x)), np.sum(np.abs(d)), zc, ssc]
        rows.append(row)
    return np.array(rows, dtype=np.float64)


def best_rates(run, n_windows, repeats):
    """Windows per wall second and per CPU-second, each the best of ``repeats``; last output."""
    wall = cpu = np.inf
    out = None
    for _ in range(repeats):
        start_wall, start_cpu = time.perf_counter(), time.process_time()
        out = run()
        wall = min(wall, time.perf_counter() - start_wall)
        cpu = min(cpu, time.process_time() - start_cpu)
    return n_windows / wall, n_windows / max(cpu, 1e-9), out


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def load_average():
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def verdict(rate, speedup):
    return "yes" if rate >= TARGET_RATE and speedup >= TARGET_SPEEDUP else "no"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--windows", type=int, default=4000, help="windows per batched run")
    parser.add_argument("--loop-windows", type=int, default=200, help="windows per loop run")
    parser.add_argument("--repeats", type=int, default=3, help="runs per figure (best is kept)")
    args = parser.parse_args(argv)

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    first_call = {}
    print("first call of each extractor (kernels from numba's cache, or compiled)...", flush=True)
    for cls in (DWTFeatures, TimeDomainFeatures):
        X = np.random.default_rng(1).standard_normal((2, 500, N_CHANNELS))
        start = time.perf_counter()
        cls().fit_transform(X)
        first_call[cls.__name__] = time.perf_counter() - start
    print(f"{cpu_name()}, {cores} cores, load average {load_average():.2f} at start; "
          f"best of {args.repeats}; batched: {args.windows} windows, "
          f"loop: {args.loop_windows} windows; first call (kernel from cache, or compiled): "
          + ", ".join(f"{k} {v:.2f} s" for k, v in first_call.items()) + "\n")  # fmt: skip
    print(
        "| features | window (ch x samples) | batched, 1 thread: win/s (win/CPU-s) "
        "| batched, all cores: win/s (win/CPU-s) | per-window loop: win/s (win/CPU-s) "
        "| speed-up: wall (CPU) | target met: wall (CPU) |"
    )
    print("|---|---|---:|---:|---:|---:|---|")

    rng = np.random.default_rng(0)
    cases = [("DWT (192 features)", DWTFeatures, loop_dwt, True),
             ("TD (32 features)", TimeDomainFeatures, loop_td, False)]  # fmt: skip
    for n_samples in (500, 1000):
        X = rng.standard_normal((args.windows, n_samples, N_CHANNELS))
        sample = X[: args.loop_windows]
        for label, cls, loop, targeted in cases:
            serial, parallel = cls(n_jobs=1).fit(X[:1]), cls(n_jobs=-1).fit(X[:1])
            w1, c1, batched = best_rates(lambda e=serial, X=X: e.transform(X), len(X), args.repeats)
            wa, ca, _ = best_rates(lambda e=parallel, X=X: e.transform(X), len(X), args.repeats)
            wl, cl, looped = best_rates(lambda f=loop, s=sample: f(s), len(sample), args.repeats)
            # The loop and the timed batched run computed the same features.
            np.testing.assert_allclose(looped, batched[: len(sample)], rtol=1e-8, atol=1e-12)
            wall, cpu = max(w1, wa), max(c1, ca)  # threads do not pay on every machine
            speed_wall, speed_cpu = wall / wl, cpu / cl
            met = f"{verdict(wall, speed_wall)} ({verdict(cpu, speed_cpu)})" if targeted else "-"
            print(f"| {label} | {N_CHANNELS} x {n_samples} | {w1:,.0f} ({c1:,.0f}) "
                  f"| {wa:,.0f} ({ca:,.0f}) | {wl:,.0f} ({cl:,.0f}) "
                  f"| {speed_wall:.0f}x ({speed_cpu:.0f}x) | {met} |", flush=True)  # fmt: skip
    print(
        f"\nTarget (DWT rows; TD has none): >= {TARGET_RATE:,} windows/s and >= {TARGET_SPEEDUP}x "
        "the loop, for the faster batched figure; checked on wall time and, in brackets, on CPU "
        "time. "
        f"Load average {load_average():.2f} at the end."
    )


if __name__ == "__main__":
    report_user_errors(main)()  # a user's mistake: one line (HYDRA_FULL_ERROR=1: traceback)

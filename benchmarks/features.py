"""Throughput of ``ctxnet.features``: batched extractors against a per-window loop.

Both are timed in the same run on the same seeded random windows (8 channels
x 500 and x 1000 samples); the loop is what a user would write by hand: one
``pywt.wavedec`` per window and one least-squares AR fit per band and channel
(DWT), or numpy over the channels of one window at a time (TD). The loop's
output is checked against the batched one before anything is timed.

Usage::

    python benchmarks/features.py [--windows 4000] [--loop-windows 200] [--repeats 3]

Prints a Markdown table with the batched rate on one thread (``n_jobs=1``)
and on all cores (``n_jobs=-1``); the target is >= 20,000 windows/s and >= 50x
the loop for the faster of the two.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pywt

from ctxnet.features import DWTFeatures, TimeDomainFeatures

TARGET_RATE = 20_000
TARGET_SPEEDUP = 50
N_CHANNELS = 8


def loop_dwt(X, wavelet="db6", level=3, order=3):
    """Per-window DWT features: wavedec per window, lstsq per band and channel."""
    rows = []
    for x in X:
        row = []
        for c in pywt.wavedec(x, wavelet, level=level, axis=0):
            mav = np.abs(c).mean(axis=0)
            d = np.diff(c, axis=0)
            ssc = (d[:-1] * d[1:] < 0).mean(axis=0)
            for ch in range(c.shape[1]):
                s = c[:, ch]
                lags = [s[order - k : len(s) - k] for k in range(1, order + 1)]
                design = np.column_stack([np.ones(len(s) - order), *lags])
                beta = np.linalg.lstsq(design, s[order:], rcond=None)[0]
                row += [mav[ch], ssc[ch], *beta]
        rows.append(row)
    return np.array(rows)


def loop_td(X, threshold=0.0):
    """Per-window Hudgins features, vectorised over the channels of one window."""
    rows = []
    for x in X:
        d = np.diff(x, axis=0)
        big = np.abs(d) >= threshold
        zc = ((x[:-1] * x[1:] < 0) & big).sum(axis=0)
        ssc = ((d[:-1] * d[1:] < 0) & (big[:-1] | big[1:])).sum(axis=0)
        feats = [np.abs(x).mean(axis=0), np.abs(d).sum(axis=0), zc, ssc]
        rows.append(np.stack(feats, axis=1).ravel())
    return np.array(rows, dtype=np.float64)


def best_rate(run, n_windows, repeats):
    """Windows per second of the fastest of ``repeats`` calls of ``run``."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return n_windows / best


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--windows", type=int, default=4000, help="windows per batched run")
    parser.add_argument("--loop-windows", type=int, default=200, help="windows per loop run")
    parser.add_argument("--repeats", type=int, default=3, help="runs per figure (best is kept)")
    args = parser.parse_args(argv)

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{cpu_name()}, {cores} cores, load average {load:.2f} at start; "
          f"best of {args.repeats}; batched: {args.windows} windows, "
          f"loop: {args.loop_windows} windows\n")  # fmt: skip
    print(
        "| features | window (ch x samples) | batched, 1 thread (win/s) "
        "| batched, all cores (win/s) | per-window loop (win/s) | speed-up (best / loop) "
        "| target met |"
    )
    print("|---|---|---:|---:|---:|---:|---|")

    rng = np.random.default_rng(0)
    cases = [("DWT (192 features)", DWTFeatures, loop_dwt),
             ("TD (32 features)", TimeDomainFeatures, loop_td)]  # fmt: skip
    for n_samples in (500, 1000):
        X = rng.standard_normal((args.windows, n_samples, N_CHANNELS))
        sample = X[: args.loop_windows]
        for label, cls, loop in cases:
            serial, parallel = cls(n_jobs=1).fit(X[:1]), cls(n_jobs=-1).fit(X[:1])
            expected = serial.transform(sample)
            np.testing.assert_allclose(loop(sample), expected, rtol=1e-8, atol=1e-12)
            rates = [
                best_rate(lambda e=serial, X=X: e.transform(X), len(X), args.repeats),
                best_rate(lambda e=parallel, X=X: e.transform(X), len(X), args.repeats),
                best_rate(lambda f=loop, s=sample: f(s), len(sample), args.repeats),
            ]
            rate_1, rate_all, rate_loop = rates
            best = max(rate_1, rate_all)  # threads do not pay on every machine
            speedup = best / rate_loop
            met = "yes" if best >= TARGET_RATE and speedup >= TARGET_SPEEDUP else "no"
            print(f"| {label} | {N_CHANNELS} x {n_samples} | {rate_1:,.0f} | {rate_all:,.0f} "
                  f"| {rate_loop:,.0f} | {speedup:.0f}x | {met} |", flush=True)  # fmt: skip
    print(
        f"\nTarget: >= {TARGET_RATE:,} windows/s and >= {TARGET_SPEEDUP}x the loop "
        "(best batched figure)."
    )


if __name__ == "__main__":
    main()

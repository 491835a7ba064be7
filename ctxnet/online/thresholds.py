"""Per-user detector thresholds, chosen on the user's training recordings only.

A fixed onset ratio (2x rest) misses a quarter of Light contractions on
contraction_intensity, whose envelope is for some users only 1.4-1.9x their rest level.
:func:`choose_on_ratio` picks, per user, the *least sensitive* onset ratio of a grid that
still detects at least ``sensitivity`` of the training contractions of every force level
(each recording streamed from a fresh detector state, after the calibration's settling
time): as specific as the user's weakest contractions allow, and the rest veto
(:mod:`~ctxnet.online.veto`) takes the rest onsets that such a sensitive detector lets
through. The offset ratio follows as ``min(off_ratio, off_fraction * on_ratio)``, so
hysteresis is kept. Nothing of the recordings being streamed is used.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ctxnet.online.detector import DetectorConfig
from ctxnet.online.envelope import Envelope, RestCalibration

DEFAULT_RATIOS = (1.3, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0)


def with_on_ratio(config: DetectorConfig, on_ratio: float,
                  off_fraction: float = 0.85) -> DetectorConfig:
    """``config`` with onset ratio ``on_ratio`` and offset ``min(off_ratio, off_fraction*on)``."""
    return replace(config, on_ratio=float(on_ratio),
                   off_ratio=min(config.off_ratio, off_fraction * float(on_ratio)))


def held_levels(config: DetectorConfig, calibration: RestCalibration, signals, fs: float):
    """Per recording, the highest envelope level (in rest levels) held for ``min_on_ms``."""
    skip = config.samples(config.settle_ms, fs)
    n_on = max(config.samples(config.min_on_ms, fs), 1)
    out = []
    for x in signals:
        env = Envelope(config, fs, calibration.scale).process(np.asarray(x, float))[skip:]
        if env.size < n_on:
            out.append(0.0)
            continue
        held = np.lib.stride_tricks.sliding_window_view(env, n_on).min(axis=1)
        out.append(float(held.max()) / calibration.mean)
    return np.asarray(out)


def choose_on_ratio(config: DetectorConfig, calibration: RestCalibration, signals, fs: float,
                    groups=None, *, ratios=DEFAULT_RATIOS, sensitivity: float = 0.98,
                    off_fraction: float = 0.85) -> tuple[DetectorConfig, dict]:
    """The detector settings for one user, from training contractions (see module doc).

    Parameters
    ----------
    config : DetectorConfig
        The settings to adjust (its ``on_ratio``/``off_ratio`` are replaced).
    calibration : RestCalibration
        The user's rest calibration (from training rest recordings).
    signals : list of ndarray (n, C)
        Training contraction recordings.
    groups : sequence or None
        Force level of each recording: the sensitivity must hold for every level.
    ratios : sequence of float
        Candidate onset ratios (> 1).
    sensitivity : float
        Fraction of contractions (per level) that must be detected, in (0, 1].
    off_fraction : float
        Offset ratio as a fraction of the onset ratio, at most the config's, in (0, 1).

    Returns
    -------
    DetectorConfig, dict
        The chosen settings, and a report: ``on_ratio``, ``off_ratio``, ``detected`` (the
        fraction per level at the chosen ratio) and ``met`` (whether ``sensitivity`` was
        reached; if not, the most sensitive ratio is used).
    """
    ratios = sorted(float(r) for r in ratios)
    if not ratios or ratios[0] <= 1:
        raise ValueError(f"onset ratios must be > 1 (multiples of the rest level); got {ratios}")
    if not 0 < sensitivity <= 1 or not 0 < off_fraction < 1:
        raise ValueError(f"sensitivity must be in (0, 1] and off_fraction in (0, 1); got "
                         f"{sensitivity}, {off_fraction}")
    if not len(signals):
        raise ValueError("choosing detector thresholds needs training contractions")
    levels = held_levels(config, calibration, signals, fs)
    groups = np.zeros(len(levels), int) if groups is None else np.asarray(groups, object)
    if len(groups) != len(levels):
        raise ValueError(f"{len(groups)} force labels for {len(levels)} recordings")

    def detected(ratio):
        return {str(g): float((levels[groups == g] > ratio).mean()) for g in dict.fromkeys(groups)}

    fitting = [r for r in ratios if min(detected(r).values()) >= sensitivity]
    on = max(fitting) if fitting else ratios[0]
    chosen = with_on_ratio(config, on, off_fraction)
    return chosen, {"on_ratio": on, "off_ratio": chosen.off_ratio, "detected": detected(on),
                    "met": bool(fitting)}

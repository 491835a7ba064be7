"""Onset/offset detection of contractions from the signal envelope.

The envelope and the rest calibration are :mod:`~ctxnet.online.envelope`'s.

:class:`OnsetDetector` compares it with two thresholds relative to the rest calibration's
envelope mean, ``on = on_ratio * rest_mean`` and ``off = off_ratio * rest_mean``
(hysteresis: ``off < on``):

- *onset* when the envelope stays above ``on`` for ``min_on_ms`` (debounce); the
  contraction starts at the first sample of that run;
- *offset* when it then stays below ``off`` for ``min_off_ms``; the contraction stops
  at the first sample of that run;
- *timeout* when no offset came within ``timeout_s`` of the start (the paper's T): the
  segment is the first T seconds, and no new onset is accepted until the envelope has
  fallen below ``off`` (for ``min_off_ms``), i.e. until the contraction really ended;
- after an offset or timeout, onsets are ignored for ``refractory_ms`` (the prosthesis
  performing the movement).

The rest level can be *adaptive* (``adapt_s > 0``; off by default, see below): rest
amplitude drifts between recordings of one user (1.4-3.2x on contraction_intensity). The
level then follows the *minimum* of the envelope over the last ``adapt_s`` seconds of
samples heard outside a recorded contraction (minimum statistics, as speech detectors
track their noise floor), scaled by the calibration's mean-to-minimum ratio and bounded to
``[1/adapt_limit, adapt_limit]`` times the calibration's level; both thresholds follow it.
It is frozen from an onset to the offset or timeout, so a contraction shorter than
``timeout_s + adapt_s`` never raises it, while a lasting change of the rest level is
followed within ``adapt_s`` (after a timeout the detector keeps tracking while it waits for
the envelope to fall). The first ``settle_ms`` of a stream (filter transients) do not
enter the minimum and start no contraction. The level depends only on past envelope
samples, so it does not depend on how the stream is cut into chunks either.

Samples the controller drops as invalid (NaN/inf) are simply absent: they neither update
the filters nor count towards a run, while the timeout runs on the clock of all samples.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np

from ctxnet.data import ms_to_samples
from ctxnet.online.envelope import RestCalibration, carry_history, running_min
from ctxnet.online.events import OFFSET, ONSET, TIMEOUT

LISTEN, ACTIVE, WAIT_REST = "listen", "active", "wait_rest"
CHANNEL_MODES = ("mean", "max")


@dataclass(frozen=True)
class DetectorConfig:
    """Settings of the envelope and the onset/offset detector (see the module docstring).

    Parameters
    ----------
    highpass_hz : float or None
        High-pass cut-off of each channel before rectification (None: no high-pass).
    envelope_hz : float
        Low-pass cut-off of the rectified signal (sets the envelope's smoothness and delay).
    channels : {"mean", "max"}
        How the rest-normalised channels make one envelope.
    on_ratio, off_ratio : float
        Onset and offset thresholds as multiples of the rest envelope's mean; ``0 <
        off_ratio < on_ratio``.
    min_on_ms, min_off_ms : float
        How long the envelope must stay above ``on`` / below ``off``.
    timeout_s : float
        The paper's timeout T: the longest segment recorded for one decision.
    refractory_ms : float
        Onsets ignored for this long after each offset or timeout.
    settle_ms : float
        Start of each rest recording left out of the calibration (filter transients).
    adapt_s : float
        Length of the minimum tracked for the adaptive rest level (0: the calibration's
        level is kept); longer than a typical contraction.
    adapt_limit : float
        The adaptive rest level stays within ``[1/adapt_limit, adapt_limit]`` times the
        calibration's; >= 1.
    """

    highpass_hz: float | None = 20.0
    envelope_hz: float = 5.0
    channels: str = "max"
    on_ratio: float = 2.0
    off_ratio: float = 1.5
    min_on_ms: float = 50.0
    min_off_ms: float = 100.0
    timeout_s: float = 1.5
    refractory_ms: float = 0.0
    settle_ms: float = 250.0
    adapt_s: float = 0.0
    adapt_limit: float = 3.0

    def __post_init__(self):
        if not 0 < self.off_ratio < self.on_ratio:
            raise ValueError(f"detector thresholds need 0 < off_ratio < on_ratio (hysteresis); "
                             f"got off_ratio={self.off_ratio}, on_ratio={self.on_ratio}")
        if self.channels not in CHANNEL_MODES:
            raise ValueError(f"detector channels must be one of {CHANNEL_MODES}, not "
                             f"{self.channels!r}")
        if self.timeout_s <= 0 or self.envelope_hz <= 0:
            raise ValueError("detector timeout_s and envelope_hz must be positive")
        for name in ("min_on_ms", "min_off_ms", "refractory_ms", "settle_ms"):
            if getattr(self, name) < 0:
                raise ValueError(f"detector {name} must be >= 0, got {getattr(self, name)}")
        if not self.adapt_s >= 0 or not self.adapt_limit >= 1:
            raise ValueError(f"detector adapt_s must be >= 0 and adapt_limit >= 1; got "
                             f"{self.adapt_s}, {self.adapt_limit}")

    def to_dict(self) -> dict:
        return asdict(self)

    def samples(self, ms: float, fs: float) -> int:
        """``ms`` milliseconds in samples (rounded, at least 1 for positive times)."""
        return max(ms_to_samples(ms, fs), 1 if ms > 0 else 0)


class Detection(NamedTuple):
    """An onset, offset or timeout: known at ``sample``; the segment ``[start, stop)``."""

    kind: str
    sample: int
    start: int
    stop: int | None


def run_lengths(mask: np.ndarray, positions: np.ndarray, carry: tuple[int, int]):
    """Length and first position of the True-run ending at each element of ``mask``.

    ``positions`` are the absolute sample indices of the elements; ``carry`` is the
    (length, start) of the run that ended just before ``mask[0]``.
    """
    n = mask.shape[0]
    idx = np.arange(n)
    last_false = np.maximum.accumulate(np.where(mask, -1, idx))
    inherited = last_false < 0
    length = np.where(inherited, idx + 1 + carry[0], idx - last_false)
    first = positions[np.minimum(last_false + 1, n - 1)]
    start = np.where(inherited, carry[1] if carry[0] > 0 else positions[0], first)
    return length, start


class OnsetDetector:
    """Hysteresis onset/offset detector with timeout (see the module docstring).

    Parameters
    ----------
    config : DetectorConfig
    fs : float
    calibration : RestCalibration
    """

    def __init__(self, config: DetectorConfig, fs: float, calibration: RestCalibration):
        self.config = config
        self.calibrated_level = float(calibration.mean)
        if config.adapt_s > 0 and calibration.floor is None:
            raise ValueError("the adaptive rest level (adapt_s > 0) needs a calibration made "
                             "with it: calibrate the controller again (calibrate(rest))")
        adapt = config.adapt_s > 0
        self.n_track = config.samples(config.adapt_s * 1000.0, fs) if adapt else 0
        self.gain = calibration.mean / calibration.floor if adapt else 1.0
        self.n_settle = config.samples(config.settle_ms, fs)
        self.trace: list[np.ndarray] | None = None  # a list: the level of every sample
        self.n_on = max(config.samples(config.min_on_ms, fs), 1)
        self.n_off = max(config.samples(config.min_off_ms, fs), 1)
        self.n_timeout = max(config.samples(config.timeout_s * 1000.0, fs), 1)
        self.n_refractory = config.samples(config.refractory_ms, fs)
        self.reset()

    def tracked_levels(self, env: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """The rest level at each sample if the detector tracks through all of them.

        Samples heard while listening or waiting for a timed-out contraction to end (after
        the stream's first ``settle_ms``) enter the running minimum; while a contraction
        is recorded the level is frozen (the caller does not track then).
        """
        if not self.n_track:
            return np.full(env.shape, self.level)
        tracked = positions >= self.n_settle
        low, _ = running_min(env[tracked], self._history, self.n_track)
        limit, cal = self.config.adapt_limit, self.calibrated_level
        level = np.full(env.shape, self.level)
        level[tracked] = np.clip(self.gain * low, cal / limit, cal * limit)
        return level

    def _record(self, positions, level) -> None:
        if self.trace is not None and len(positions):
            self.trace.append(np.broadcast_to(np.asarray(level, float), len(positions)).copy())

    def _tracked(self, env, positions, level, k: int) -> None:
        """The first ``k`` samples were tracked: advance the running minimum."""
        if self.n_track and k:
            tracked = positions[:k] >= self.n_settle  # the minima are known: only carry
            self._history = carry_history(self._history, env[:k][tracked], self.n_track)
            self.level = float(level[k - 1])

    @property
    def on(self) -> float:
        """Onset threshold at the latest sample heard while listening."""
        return self.config.on_ratio * self.level

    @property
    def off(self) -> float:
        """Offset threshold: at the level of the latest sample heard while listening."""
        return self.config.off_ratio * self.level

    def reset(self) -> None:
        self.level = self.calibrated_level
        self._history = np.empty(0)
        self.phase = LISTEN
        self.onset: int | None = None
        self.deadline: int | None = None
        self.blocked_until = self.n_settle if self.n_track else 0  # filters settling
        self._carry = (0, 0)

    def process(self, env: np.ndarray, positions: np.ndarray, block_stop: int) -> list[Detection]:
        """Detections in one block.

        Parameters
        ----------
        env : ndarray of shape (n,)
            Envelope of the block's valid samples.
        positions : ndarray of shape (n,)
            Their absolute sample indices.
        block_stop : int
            Absolute index one past the block's last sample (valid or not): the clock.
        """
        out: list[Detection] = []
        pos = 0
        while True:
            e, p = env[pos:], positions[pos:]
            if self.phase == ACTIVE:
                length, start = (run_lengths(e < self.off, p, self._carry) if e.size
                                 else (np.empty(0, int), np.empty(0, int)))
                hits = np.flatnonzero(length >= self.n_off)
                if hits.size and p[hits[0]] < self.deadline:
                    i = hits[0]
                    self._record(p[:i + 1], self.level)
                    out.append(Detection(OFFSET, int(p[i]), self.onset, int(start[i])))
                    self._end(int(p[i]) + 1, LISTEN, (0, 0))
                    pos += i + 1
                elif self.deadline <= block_stop:  # the deadline's sample has arrived
                    out.append(Detection(TIMEOUT, self.deadline - 1, self.onset, self.deadline))
                    k = int(np.searchsorted(p, self.deadline))
                    self._record(p[:k], self.level)
                    carry = (int(length[k - 1]), int(start[k - 1])) if k else self._carry
                    self._end(self.deadline, WAIT_REST, carry)
                    pos += k
                else:
                    if e.size:
                        self._carry = (int(length[-1]), int(start[-1]))
                    self._record(p, self.level)
                    break
                continue
            if not e.size:
                break
            level = self.tracked_levels(e, p)  # listening or waiting: the level is tracked
            if self.phase == LISTEN:
                mask = (e > self.config.on_ratio * level) & (p >= self.blocked_until)
                need = self.n_on
            else:  # WAIT_REST: the contraction that timed out must end first
                mask, need = e < self.config.off_ratio * level, self.n_off
            length, start = run_lengths(mask, p, self._carry)
            hits = np.flatnonzero(length >= need)
            if not hits.size:
                self._carry = (int(length[-1]), int(start[-1]))
                self._record(p, level)
                self._tracked(e, p, level, e.size)
                break
            i = hits[0]
            self._record(p[:i + 1], level[:i + 1])
            self._tracked(e, p, level, i + 1)
            if self.phase == LISTEN:
                self.onset = int(start[i])
                self.deadline = self.onset + self.n_timeout
                out.append(Detection(ONSET, int(p[i]), self.onset, None))
                self.phase = ACTIVE
            else:
                self.phase = LISTEN
            # Above `on` means not below `off` and vice versa: the next run starts afresh.
            self._carry = (0, 0)
            pos += i + 1
        return out

    def _end(self, at: int, phase: str, carry: tuple[int, int]) -> None:
        self.blocked_until = at + self.n_refractory
        self.phase = phase
        self._carry = carry
        self.onset = self.deadline = None

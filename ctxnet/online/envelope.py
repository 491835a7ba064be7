"""The signal envelope the detector watches, and the rest calibration that scales it.

The envelope (:class:`Envelope`) is computed sample by sample with carried filter state,
so it does not depend on how the stream is cut into chunks:

1. each channel is high-passed (2nd-order Butterworth, ``highpass_hz``) to remove the
   electrode offset and movement artefacts, started from its steady state at the first
   sample so that a constant offset gives no step;
2. rectified and divided by that channel's rest amplitude (the rest calibration), so
   every channel counts the same whatever its gain;
3. ``channels="max"`` (default): each channel low-passed (2nd-order Butterworth,
   ``envelope_hz``), then the largest, which also catches a contraction that only a few
   electrodes see; ``channels="mean"``: the channel mean, low-passed (at rest about 1 by
   construction; smoother, but blind to weak, focal contractions).

The rest calibration (:func:`calibrate_rest`) measures, on rest recordings, each
channel's rest amplitude (step 2) and the envelope's rest level, which the detector's
thresholds are multiples of (:mod:`~ctxnet.online.detector`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import signal
from scipy.ndimage import minimum_filter1d

if TYPE_CHECKING:  # the detector's settings; the detector imports this module
    from ctxnet.online.detector import DetectorConfig


@dataclass(frozen=True)
class RestCalibration:
    """What a rest recording says: per-channel rest amplitude and the rest envelope.

    Attributes
    ----------
    scale : tuple of float
        Mean rectified (high-passed) amplitude of each channel at rest.
    mean, std : float
        Mean and standard deviation of the envelope over the rest recording(s).
    n_samples : int
        Rest samples used.
    floor : float or None
        Mean of the envelope's running minimum over ``adapt_s`` (the adaptive level's
        reference; None without adaptation).
    """

    scale: tuple[float, ...]
    mean: float
    std: float
    n_samples: int
    floor: float | None = None

    def __post_init__(self):
        # A stored calibration is read back from JSON: a wrong value must fail here, naming
        # the key, not silently silence the detector (scale -1 or NaN, mean 0).
        scale = np.asarray(self.scale, dtype=float)
        problems = {
            "scale": scale.ndim != 1 or not scale.size or not (np.isfinite(scale)
                                                              & (scale > 0)).all(),
            "mean": not (np.isfinite(self.mean) and self.mean > 0),
            "std": not (np.isfinite(self.std) and self.std >= 0),
            "n_samples": not self.n_samples >= 1,
            "floor": self.floor is not None and not (np.isfinite(self.floor)
                                                    and self.floor > 0)}
        wanted = {"scale": "finite values > 0, one per channel", "mean": "finite and > 0",
                  "std": "finite and >= 0", "n_samples": ">= 1", "floor": "null or > 0"}
        for key, bad in problems.items():
            if bad:
                raise ValueError(f"calibration.{key}={getattr(self, key)!r}: must be "
                                 f"{wanted[key]}")

    def to_dict(self) -> dict:
        return {**asdict(self), "scale": list(self.scale)}

    @classmethod
    def from_dict(cls, data: dict) -> RestCalibration:
        """The calibration of a mapping; a missing or non-numeric key is named."""
        try:
            floor = data.get("floor")
            values = {"scale": tuple(float(s) for s in data["scale"]),
                      "mean": float(data["mean"]), "std": float(data["std"]),
                      "n_samples": int(data["n_samples"]),
                      "floor": None if floor is None else float(floor)}
        except KeyError as exc:
            raise ValueError(f"calibration has no key {exc.args[0]!r}") from None
        except (TypeError, ValueError) as exc:
            raise ValueError(f"calibration: a value is not a number ({exc})") from None
        return cls(**values)


class Envelope:
    """Streaming envelope of a multichannel signal (see the module docstring).

    Parameters
    ----------
    config : DetectorConfig
    fs : float
    scale : array-like of shape (n_channels,)
        Rest amplitude per channel (ones before calibration).
    """

    def __init__(self, config: DetectorConfig, fs: float, scale):
        self.scale = np.asarray(scale, dtype=np.float64)
        self._hp = (None if not config.highpass_hz else
                    signal.butter(2, config.highpass_hz, "highpass", fs=fs, output="sos"))
        self._lp = signal.butter(2, config.envelope_hz, "lowpass", fs=fs, output="sos")
        self._max = config.channels == "max"
        self._weights = 1.0 / (self.scale if self._max else self.scale * self.scale.size)
        self.reset()

    def reset(self) -> None:
        self._zi_hp = None
        self._zi_lp = np.zeros((self._lp.shape[0], 2, *((self.scale.size,) if self._max else ())))

    def highpassed(self, x: np.ndarray) -> np.ndarray:
        """The high-passed channels, continuing the filter state."""
        if self._hp is None:
            return x
        if self._zi_hp is None:  # steady state for the first sample: no step response
            self._zi_hp = signal.sosfilt_zi(self._hp)[:, :, None] * x[0]
        out, self._zi_hp = signal.sosfilt(self._hp, x, axis=0, zi=self._zi_hp)
        return out

    def process(self, x: np.ndarray) -> np.ndarray:
        """Envelope of the (valid) samples ``x`` of shape (n, n_channels)."""
        if x.shape[0] == 0:
            return np.empty(0)
        rectified = np.abs(self.highpassed(x)) * self._weights
        if self._max:
            out, self._zi_lp = signal.sosfilt(self._lp, rectified, axis=0, zi=self._zi_lp)
            return out.max(axis=1)
        # An explicit row sum, not a matrix product, keeps every sample's rounding
        # independent of the chunk size.
        out, self._zi_lp = signal.sosfilt(self._lp, rectified.sum(axis=1), zi=self._zi_lp)
        return out


def calibrate_rest(rest, config: DetectorConfig, fs: float) -> RestCalibration:
    """Rest calibration from one rest recording (n, n_channels) or a list of them.

    Each recording is filtered from a fresh state and its first ``settle_ms`` left out.
    Several recordings are pooled: every sample counts alike (a median over recordings,
    robust to one loud recording, was tried and missed more contractions).
    A channel whose rest amplitude is below a tenth of the median channel's is floored
    there, so that a nearly silent channel cannot dominate the envelope.
    """
    parts = [np.asarray(r, dtype=np.float64)
             for r in (rest if isinstance(rest, (list, tuple)) else [rest])]
    if not parts or any(p.ndim != 2 for p in parts) or len({p.shape[1] for p in parts}) != 1:
        raise ValueError("rest calibration needs 2-D arrays (n_samples, n_channels) with one "
                         "channel count")
    skip = config.samples(config.settle_ms, fs)
    if any(p.shape[0] <= skip + 1 for p in parts) or any(not np.isfinite(p).all() for p in parts):
        raise ValueError(f"rest calibration needs finite recordings longer than settle_ms="
                         f"{config.settle_ms} ms ({skip} samples)")
    n_channels = parts[0].shape[1]
    raw = np.ones(n_channels)
    scale = np.concatenate([np.abs(Envelope(config, fs, raw).highpassed(p))[skip:]
                            for p in parts]).mean(axis=0)
    if not np.median(scale) > 0:
        raise ValueError("rest calibration: the rest recording is flat on most channels")
    scale = np.maximum(scale, 0.1 * np.median(scale))
    envs = [Envelope(config, fs, scale).process(p)[skip:] for p in parts]
    env = np.concatenate(envs)
    level = float(env.mean())
    floor = None
    if config.adapt_s > 0:
        n = config.samples(config.adapt_s * 1000.0, fs)
        floor = float(np.concatenate([running_min(e, np.empty(0), n)[0] for e in envs]).mean())
        if not floor > 0:
            raise ValueError("rest calibration: the rest envelope's minimum is 0; is the "
                             "recording flat?")
    return RestCalibration(tuple(float(s) for s in scale), level, float(env.std()),
                           int(env.size), floor)


def running_min(values: np.ndarray, history: np.ndarray, n: int):
    """Minimum of the last ``n`` values at each element (``history``: the values before).

    Returns the minima and the history to carry (:func:`carry_history`); exact, so it does
    not depend on how the values are split into calls.
    """
    x = np.concatenate([history, values])
    m = minimum_filter1d(x, n, origin=(n - 1) // 2, mode="constant", cval=np.inf)
    return m[history.size:], carry_history(history, values, n)


def carry_history(history: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """The last ``n - 1`` of ``history`` followed by ``values``: what the next minima need."""
    x = np.concatenate([history, values])
    return x[max(x.size - (n - 1), 0):]

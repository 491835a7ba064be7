"""Synthetic sEMG: the embedded default dataset, a stand-in for the paper's signalset 3.

The generator follows the usual forward model of surface EMG:

* a few *muscle sources* per subject, each a stationary Gaussian process whose power
  spectrum is the classic Shwedyk / Shapiro-Kadefors shape
  ``P(f) ~ f^2 / ((f^2 + fl^2) (f^2 + fh^2)^2)``, band-limited to 20-450 Hz;
* class-specific *activation patterns* (muscle synergies) scale the sources; some class
  pairs share most of their synergy (``confusability``), so which classes share a box
  matters, as in the paper;
* a smooth contraction envelope (ramp up, hold with slow fluctuation, ramp down) scaled by
  the *force level*, which also shifts the spectrum upwards (recruitment of larger units);
* a volume-conduction *mixing* onto a ring of electrodes around the forearm (von Mises
  spatial spread), with per-subject electrode placement and per-trial electrode shift and
  gain variation;
* white *sensor noise* and optional *50 Hz interference*.

Subjects differ in how distinct their synergies are and in trial-to-trial variability; one
subject (``hard_subject``, the 9th by default, as subject 9 in the paper) is clearly harder.
Every recording is drawn from its own seed derived from (seed, subject, class, force,
trial), so a selection never changes the values of what it keeps.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

from ctxnet.data.errors import DataError
from ctxnet.data.signalset3 import CLASSES as SIGNALSET3_CLASSES
from ctxnet.data.signalset3 import write_signalset3_layout
from ctxnet.data.source import Entry, Source

SIGNALSET3_NAMES = [name for _, name in SIGNALSET3_CLASSES]
FORCE_LEVELS = ("low", "med", "high")
_FORCE_GAIN = {"low": 1.0, "med": 1.7, "high": 2.6}
_REFERENCE = 0.3
_OUTPUT_GAIN = 0.1
_FORCE_SHIFT = {"low": 1.0, "med": 1.08, "high": 1.16}


class SyntheticEMG(Source):
    """Deterministic synthetic sEMG recordings; see the module docstring for the model.

    Parameters
    ----------
    n_subjects : int
        Number of subjects (``A1`` .. ``A<n>``).
    class_names : list of str or None
        Class names; default the six classes of signalset 3.
    class_codes : list of str or None
        Source codes of the classes; default the signalset-3 codes for its six classes,
        ``C1..C<n>`` otherwise.
    n_generated_channels : int
        Electrodes on the ring.
    sampling_rate : float
        Hz.
    force_levels : list of str
        Force levels generated (a subset of ``low``, ``med``, ``high``).
    n_trials : int
        Trials per (subject, class, force).
    trial_seconds : float
        Length of each trial.
    n_muscles : int
        Number of muscle sources.
    separation : float
        How distinct class synergies are for a typical subject (0: identical, 1: random).
    hard_subject : int or None
        1-based index of the clearly harder subject (``None``: none).
    noise : float
        Sensor noise relative to the mean signal amplitude.
    powerline : float
        Amplitude of 50 Hz interference relative to the signal (0: off).
    seed : int
        Seed of the whole dataset.
    **selection
        See :class:`ctxnet.data.source.Source`; ``forces`` defaults to ``["low"]`` as the
        paper uses the low force level.
    """

    name = "synthetic"

    def __init__(
        self,
        n_subjects: int = 9,
        class_names=None,
        class_codes=None,
        n_generated_channels: int = 8,
        sampling_rate: float = 2000.0,
        force_levels=FORCE_LEVELS,
        n_trials: int = 5,
        trial_seconds: float = 8.0,
        n_muscles: int = 6,
        separation: float = 0.75,
        hard_subject: int | None = 9,
        noise: float = 0.05,
        powerline: float = 0.0,
        seed: int = 0,
        name: str = "synthetic",
        **selection,
    ):
        selection.setdefault("forces", ["low"])
        super().__init__(**selection)
        self.class_names = list(class_names or SIGNALSET3_NAMES)
        if class_codes is None:
            default = self.class_names == SIGNALSET3_NAMES
            class_codes = [c for c, _ in SIGNALSET3_CLASSES] if default else [
                f"C{i + 1}" for i in range(len(self.class_names))
            ]
        if len(class_codes) != len(self.class_names):
            raise DataError("data.class_codes must have one code per class name")
        unknown = [f for f in force_levels if f not in FORCE_LEVELS]
        if unknown:
            raise DataError(f"data.force_levels: unknown level(s) {unknown}; use {FORCE_LEVELS}")
        if n_subjects < 1 or n_trials < 1 or trial_seconds <= 0 or len(self.class_names) < 2:
            raise DataError("synthetic data needs >= 1 subject, >= 1 trial, > 0 s and >= 2 classes")
        self.class_codes = [str(c) for c in class_codes]
        self.n_subjects = int(n_subjects)
        self.n_generated_channels = int(n_generated_channels)
        self.sampling_rate = float(sampling_rate)
        self.force_levels = list(force_levels)
        self.n_trials = int(n_trials)
        self.trial_seconds = float(trial_seconds)
        self.n_muscles = int(n_muscles)
        self.separation = float(separation)
        self.hard_subject = hard_subject
        self.noise = float(noise)
        self.powerline = float(powerline)
        self.seed = int(seed)
        self.name = name

    @property
    def fs(self) -> float:
        return self.sampling_rate

    def class_catalogue(self):
        return list(zip(self.class_codes, self.class_names, strict=True))

    def index(self) -> list[Entry]:
        entries = []
        for s in range(self.n_subjects):
            for c, (code, cname) in enumerate(self.class_catalogue()):
                for force in self.force_levels:
                    for t in range(self.n_trials):
                        origin = (f"synthetic(seed={self.seed}, subject=A{s + 1}, "
                                  f"class={code}, force={force}, trial={t + 1})")
                        entries.append(
                            Entry(f"A{s + 1}", code, cname, force, str(t + 1), origin,
                                  partial(self.generate, s, c, force, t))
                        )
        return entries

    # -- the forward model -------------------------------------------------------------
    def _dataset_params(self) -> dict:
        """Synergies shared by all subjects: random prototypes with chained mixing."""
        rng = np.random.default_rng([self.seed, 7919])
        n_cls = len(self.class_names)
        proto = rng.gamma(0.8, 1.0, size=(n_cls, self.n_muscles)) + 0.05
        # Chain neighbouring classes with varied strength: some pairs nearly confusable,
        # others distinct, so the box a class lands in changes how hard the box is.
        mix = rng.uniform(0.0, 0.75, size=n_cls)
        for c in range(1, n_cls):
            proto[c] = (1 - mix[c]) * proto[c] + mix[c] * proto[c - 1]
        proto /= proto.sum(axis=1, keepdims=True)
        return {"synergy": proto}

    def _subject_params(self, s: int) -> dict:
        rng = np.random.default_rng([self.seed, 104729, s])
        hard = self.hard_subject is not None and s + 1 == int(self.hard_subject)
        base = self._dataset_params()["synergy"]
        # Subject-specific distinctness: pull synergies towards their mean.
        sep = self.separation * (0.65 if hard else rng.uniform(0.7, 1.0))
        own = base * np.exp(rng.normal(0, 0.25, size=base.shape))
        own /= own.sum(axis=1, keepdims=True)
        synergy = own.mean(axis=0) + sep * (own - own.mean(axis=0))
        synergy = np.clip(synergy, 1e-3, None)
        angles = np.sort(rng.uniform(0, 2 * np.pi, self.n_muscles))
        return {
            "synergy": synergy,
            "muscle_angle": angles,
            "spread": rng.uniform(1.5, 3.0, self.n_muscles),  # von Mises concentration
            "fl": rng.uniform(30, 60, self.n_muscles),
            "fh": rng.uniform(70, 140, self.n_muscles),
            "trial_jitter": (0.35 if hard else 0.12) * rng.uniform(0.8, 1.2),
            "noise": self.noise * (2.0 if hard else 1.0),
            "ring_offset": rng.uniform(0, 2 * np.pi),
        }

    def generate(self, s: int, c: int, force: str, t: int) -> np.ndarray:
        """Samples x channels of trial ``t`` of class ``c`` at ``force`` for subject ``s``."""
        p = self._subject_params(s)
        f_idx = FORCE_LEVELS.index(force)
        rng = np.random.default_rng([self.seed, s, c, f_idx, t])
        n = int(round(self.trial_seconds * self.fs))
        fs = self.fs
        jitter = p["trial_jitter"]

        # Muscle sources: spectrally shaped Gaussian noise, generated in the frequency domain.
        freqs = np.fft.rfftfreq(n, 1.0 / fs)
        fl = p["fl"][:, None] * _FORCE_SHIFT[force]
        fh = p["fh"][:, None] * _FORCE_SHIFT[force]
        psd = freqs**2 / ((freqs**2 + fl**2) * (freqs**2 + fh**2) ** 2)
        psd[:, (freqs < 20) | (freqs > 450)] = 0.0
        spectrum = rng.normal(size=psd.shape) + 1j * rng.normal(size=psd.shape)
        sources = np.fft.irfft(spectrum * np.sqrt(psd), n=n, axis=1)
        sources /= sources.std(axis=1, keepdims=True) + 1e-12

        # Activation: synergy x force, varied per trial, times a contraction envelope.
        activation = p["synergy"][c] * np.exp(rng.normal(0, jitter, self.n_muscles))
        time = np.arange(n) / fs
        ramp = np.clip(np.minimum(time, time[-1] - time) / 0.25, 0, 1)
        wobble = 1 + 0.1 * np.sin(2 * np.pi * rng.uniform(0.3, 1.5) * time + rng.uniform(0, 6.3))
        envelope = (0.15 + 0.85 * ramp) * wobble
        muscles = sources * (activation[:, None] * _FORCE_GAIN[force]) * envelope[None, :]

        # Volume conduction onto the electrode ring; electrodes shift a little per trial.
        k = self.n_generated_channels
        electrode = (p["ring_offset"] + 2 * np.pi * np.arange(k) / k
                     + rng.normal(0, 0.15 * (1 + 2 * jitter)))
        mixing = np.exp(p["spread"][None, :]
                        * (np.cos(electrode[:, None] - p["muscle_angle"][None, :]) - 1))
        gains = np.exp(rng.normal(0, jitter, k))
        signal = (mixing * gains[:, None]) @ muscles  # channels x samples

        # Noise and interference are absolute (a fixed amplifier), so at low force they
        # weigh more, as in real recordings; _REFERENCE is a typical low-force amplitude.
        signal += rng.normal(0, p["noise"] * _REFERENCE, size=signal.shape)
        if self.powerline > 0:
            phase = rng.uniform(0, 2 * np.pi, size=(k, 1))
            signal += self.powerline * _REFERENCE * np.sin(2 * np.pi * 50 * time[None, :] + phase)
        return (_OUTPUT_GAIN * signal).T  # samples x channels, in about the units of mV

    def write_signalset3(self, root: str | Path) -> list[Path]:
        """Write every generated recording to disk in the signalset-3 ``.mat`` layout."""
        selection = {"forces": self.force_levels}
        clone = SyntheticEMG(**{**self._generator_params(), **selection, "n_channels": None})
        recs, _, _ = clone.recordings()
        return write_signalset3_layout(recs, root)

    def _generator_params(self) -> dict:
        return {
            "n_subjects": self.n_subjects, "class_names": self.class_names,
            "class_codes": self.class_codes, "n_generated_channels": self.n_generated_channels,
            "sampling_rate": self.sampling_rate, "force_levels": self.force_levels,
            "n_trials": self.n_trials, "trial_seconds": self.trial_seconds,
            "n_muscles": self.n_muscles, "separation": self.separation,
            "hard_subject": self.hard_subject, "noise": self.noise,
            "powerline": self.powerline, "seed": self.seed, "name": self.name,
        }

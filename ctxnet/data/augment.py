"""Signal-domain augmentation of training windows (before features are computed).

Each transform mimics a nuisance a prosthesis meets between sessions: a stronger or
weaker contraction (amplitude scaling), electrode contact and skin impedance (gain per
electrode), background noise, and for armband-like rings a donning shifted by one
electrode (rotation). Used for training only: :class:`ctxnet.models.CtxNetClassifier`
never augments at prediction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SignalAugment:
    """Random copies of windows ``(n, T, C)`` with the nuisances above.

    Parameters
    ----------
    scale : float
        Amplitude scaling by ``exp(u)``, ``u ~ U(-scale, scale)`` per window (0: off;
        0.4 spans about 0.67x-1.5x, Light to Hard force).
    channel_gain : float
        Gain ``1 + g`` per window and electrode, ``g ~ N(0, channel_gain^2)`` (0: off).
    noise : float
        Gaussian noise with a standard deviation of ``noise`` times the weakest electrode's
        RMS of the window, per sample (0: off).
    rotate : int
        Electrodes of a ring: each copy is rolled by a shift drawn from
        ``-rotate..rotate`` (0: off; only for armbands whose channels go round the forearm).
    """

    scale: float = 0.0
    channel_gain: float = 0.0
    noise: float = 0.0
    rotate: int = 0

    def __post_init__(self):
        for name in ("scale", "channel_gain", "noise"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"SignalAugment: {name} must be a finite number >= 0, "
                                 f"got {value!r}")
        if int(self.rotate) != self.rotate or self.rotate < 0:
            raise ValueError(f"SignalAugment: rotate must be an integer >= 0, got "
                             f"{self.rotate!r}")

    @property
    def active(self) -> bool:
        """Whether any transform is on."""
        return bool(self.scale or self.channel_gain or self.noise or self.rotate)

    def __call__(self, X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One augmented copy of every window of ``X`` (a new array; ``X`` is untouched)."""
        X = np.array(X, dtype=np.float64)
        n, _, channels = X.shape
        if self.scale:
            X *= np.exp(rng.uniform(-self.scale, self.scale, size=(n, 1, 1)))
        if self.channel_gain:
            X *= 1.0 + self.channel_gain * rng.standard_normal((n, 1, channels))
        if self.noise:
            level = np.sqrt((X ** 2).mean(axis=1)).min(axis=1)  # weakest electrode's RMS
            X += self.noise * level[:, None, None] * rng.standard_normal(X.shape)
        if self.rotate:
            shifts = rng.integers(-self.rotate, self.rotate + 1, size=n)
            for shift in np.unique(shifts):
                X[shifts == shift] = np.roll(X[shifts == shift], int(shift), axis=2)
        return X

    def copies(self, X: np.ndarray, n_copies: int, seed) -> np.ndarray:
        """``X`` followed by ``n_copies`` augmented copies: ``((1 + n_copies) n, T, C)``.

        Seeded by ``seed`` alone: the same windows give the same copies.
        """
        if not self.active or n_copies < 1:
            return np.asarray(X)
        rng = np.random.default_rng(seed)
        return np.concatenate([np.asarray(X, dtype=np.float64),
                               *(self(X, rng) for _ in range(int(n_copies)))])

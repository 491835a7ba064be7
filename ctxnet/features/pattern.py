"""The spatial pattern of the amplitude across electrodes, invariant to a global gain."""

from __future__ import annotations

import numpy as np

from ._common import WindowFeatures, check_min_samples, check_number


class SpatialPattern(WindowFeatures):
    """Log MAV and log WL of each channel, less their mean over the channels.

    A stronger or weaker contraction of the same movement (or a change of skin impedance)
    scales every electrode by about the same factor; in the log that is one added
    constant, which the mean over the channels takes away. What is left is the spatial
    pattern of the activity, which tells the movements apart whatever the force
    (contraction_intensity's Light, Medium and Hard levels). For a window ``x`` of ``n``
    samples and ``C`` channels:

    - ``mav_pattern`` of channel ``c``: ``log(max(mav_c, floor)) - mean_k log(max(mav_k,
      floor))``, with ``mav_c = mean(|x_c|)``;
    - ``wl_pattern``: the same of the waveform length ``sum(|x_c[i+1] - x_c[i]|)``.

    Each column depends on every channel (through the mean), so the columns of a channel
    are not that channel's alone (:func:`ctxnet.features.column_channels`). With one channel
    every column is 0. Used beside Hudgins' set (``conf/features/td_pattern.yaml``), which
    keeps the absolute amplitude.

    Parameters
    ----------
    floor : float, default=1e-12
        Smallest MAV and WL taken into the log (a silent or dead channel), in signal units.

    Attributes
    ----------
    n_samples_in_, n_channels_in_, n_features_in_ : int
        Window length and channels seen in ``fit``, as for :class:`TimeDomainFeatures`.

    Notes
    -----
    Column order is channel-major: ``ch1_mav_pattern, ch1_wl_pattern, ch2_mav_pattern,
    ...``, 2 columns per channel.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = rng.standard_normal((4, 200, 3))
    >>> P = SpatialPattern().fit_transform(X)
    >>> P.shape
    (4, 6)
    >>> bool(np.allclose(SpatialPattern().fit_transform(5.0 * X), P))  # gain-invariant
    True
    """

    def __init__(self, floor=1e-12):
        self.floor = floor

    def _validate_params(self, n_samples):
        check_number(self.floor, "floor", positive=True)
        check_min_samples(n_samples, 2, type(self).__name__)

    def _stat_names(self):
        return ["mav_pattern", "wl_pattern"]

    def _transform(self, X):
        self._validate_params(X.shape[1])
        floor = float(self.floor)
        mav = np.abs(X).mean(axis=1)
        wl = np.abs(np.diff(X, axis=1)).sum(axis=1)
        logs = np.log(np.maximum(np.stack([mav, wl], axis=2), floor))  # (window, channel, 2)
        pattern = logs - logs.mean(axis=1, keepdims=True)
        return pattern.reshape(len(X), -1)

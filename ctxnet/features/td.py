"""Classical time-domain features of Hudgins et al. (1993): MAV, WL, ZC and SSC."""

from __future__ import annotations

import numpy as np

from . import _kernels
from ._common import (
    WindowFeatures,
    check_min_samples,
    check_n_jobs,
    check_number,
    chunk_windows,
    run_chunks,
)


class TimeDomainFeatures(WindowFeatures):
    """Hudgins' time-domain set: MAV, WL, ZC and SSC of each channel.

    For a channel ``x`` of ``n`` samples:

    - ``mav``: mean absolute value, ``mean(|x|)``;
    - ``wl``: waveform length, ``sum(|x[i+1] - x[i]|)``;
    - ``zc``: zero crossings, the number of ``i`` with ``x[i] * x[i+1] < 0``
      and ``|x[i] - x[i+1]| >= threshold``;
    - ``ssc``: slope sign changes, the number of strict local extrema
      ``x[i]`` (``(x[i] - x[i-1]) * (x[i+1] - x[i]) < 0``) where at least one
      of the two differences has ``|difference| >= threshold``.

    WL, ZC and SSC are counts and sums, as Hudgins defines them, so they grow
    with the window length. With ``threshold=0`` SSC is the same test as the
    DWT features' SSC (which reports a rate instead of a count).

    Parameters
    ----------
    threshold : float, default=0.0
        Noise threshold of ZC and SSC, in signal units.
    n_jobs : int or None, default=None
        Threads over chunks of windows, as in :class:`DWTFeatures`.

    Attributes
    ----------
    n_samples_in_ : int
        Window length seen in ``fit``.
    n_channels_in_ : int
        Number of channels seen in ``fit``.
    n_features_in_ : int
        Same as ``n_channels_in_`` (see :class:`DWTFeatures`).

    Notes
    -----
    Column order is channel-major: ``ch1_mav, ch1_wl, ch1_zc, ch1_ssc,
    ch2_mav, ...``, 4 columns per channel.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).standard_normal((10, 500, 8))
    >>> TimeDomainFeatures(threshold=0.01).fit_transform(X).shape
    (10, 32)
    """

    def __init__(self, threshold=0.0, n_jobs=None):
        self.threshold = threshold
        self.n_jobs = n_jobs

    def _validate_params(self, n_samples):
        check_number(self.threshold, "threshold")
        check_n_jobs(self.n_jobs)
        check_min_samples(n_samples, 3, type(self).__name__)

    def _stat_names(self):
        return ["mav", "wl", "zc", "ssc"]

    def _transform(self, X):
        self._validate_params(X.shape[1])
        n_windows, _, n_channels = X.shape
        threshold = float(self.threshold)
        # (window, channel, [mav, wl, zc, ssc]): the column order.
        out = np.empty((n_windows, n_channels, 4))

        def process(start, stop):
            _kernels.td_features(X[start:stop], threshold, out[start:stop])

        run_chunks(process, n_windows, chunk_windows(n_channels), self.n_jobs)
        return out.reshape(n_windows, n_channels * 4)

"""DWT features of the paper: MAV, SSC and AR coefficients per wavelet band."""

from __future__ import annotations

import numpy as np
import pywt

from . import _kernels
from ._common import WindowFeatures, check_int, check_n_jobs, chunk_windows, run_chunks
from ._wavelet import band_lengths, discrete_wavelet, filters


class DWTFeatures(WindowFeatures):
    """MAV, SSC and AR coefficients of each DWT band of each channel.

    Each channel of each window is decomposed with
    ``pywt.wavedec(x, wavelet, level=level, mode="symmetric")`` into the bands
    ``cA<level>, cD<level>, ..., cD1``; each band ``c`` of length ``L`` gives

    - ``mav``: ``mean(|c|)``;
    - ``ssc``: the slope-sign-change *rate*, the fraction of the ``L - 2``
      inner samples where ``(c[i] - c[i-1]) * (c[i+1] - c[i]) < 0`` (strict,
      no threshold);
    - ``ar0 .. ar<p>``: the AR(``ar_order``) model fitted by conditional least
      squares with an intercept, as ``statsmodels`` ``AutoReg(c, lags=p,
      trend="c")``: ``ar0`` is the intercept, ``ar<k>`` the lag-``k``
      coefficient. With ``ar_intercept=False`` the model is still fitted with
      an intercept, but the ``ar0`` column is left out.

    These are the conventions of the paper authors' own feature code. All
    windows and channels are processed by one compiled kernel (numba), with
    no Python loop per window or channel: in one pass over the input it
    computes the DWT of blocks of up to 64 series side by side and, while
    each band is in cache, its MAV, SSC and the few lag moments from which
    the AR fit is solved. The first call on a machine compiles the kernel
    (about 10-20 s; it is then cached on disk, where a cache directory is
    writable, and loads in well under a second).

    Parameters
    ----------
    wavelet : str, default="db6"
        Name of a discrete PyWavelets wavelet.
    level : int, default=3
        Number of decomposition levels; ``n_samples`` must be at least
        ``(dec_len - 1) * 2 ** level`` (88 for db6 at level 3).
    ar_order : int, default=3
        Order ``p`` of the AR model; every band needs ``2 * p + 1`` coefficients.
    ar_intercept : bool, default=True
        Keep the AR intercept as a feature (the authors' tooling does).
    n_jobs : int or None, default=None
        Threads over chunks of windows; ``None`` means 1 unless inside a
        ``joblib.parallel_config`` context, ``-1`` means all cores. The result
        does not depend on it.

    Attributes
    ----------
    n_samples_in_ : int
        Window length seen in ``fit``.
    n_channels_in_ : int
        Number of channels seen in ``fit``.
    n_features_in_ : int
        Same as ``n_channels_in_``: the channels are the input features that
        ``get_feature_names_out(input_features)`` names.

    Notes
    -----
    Column order is band-major, then channel, then statistic::

        for band in (cA3, cD3, cD2, cD1):
            for channel in (ch1, ..., chC):
                mav, ssc, ar0, ar1, ar2, ar3

    giving names such as ``cA3_ch1_mav``, ``cA3_ch1_ssc``, ``cA3_ch1_ar0``;
    ``(level + 1) * C * (ar_order + 3)`` columns, 192 for 8 channels with the
    defaults (160 with ``ar_intercept=False``).

    Degenerate input never raises. A band whose lagged values are collinear
    (an all-zero channel, or the approximation band of a constant one) has no
    unique AR fit and gets the minimum-norm least-squares solution: all zeros
    for an all-zero channel, ``[m, 0, ..., 0]`` for the approximation band of
    a constant channel, ``m`` the band's constant value (the band is centred on
    its mean before the fit).
    Where the signal is exactly flat, the detail coefficients are rounding
    noise (about 1e-16 of the signal); SSC, a pure sign test, then counts that
    noise, in pywt as here, and the two can differ at those samples only.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).standard_normal((10, 500, 8))
    >>> DWTFeatures().fit_transform(X).shape
    (10, 192)
    """

    def __init__(self, wavelet="db6", level=3, ar_order=3, ar_intercept=True, n_jobs=None):
        self.wavelet = wavelet
        self.level = level
        self.ar_order = ar_order
        self.ar_intercept = ar_intercept
        self.n_jobs = n_jobs

    def _validate_params(self, n_samples):
        wavelet = discrete_wavelet(self.wavelet)
        level = check_int(self.level, "level", 1)
        order = check_int(self.ar_order, "ar_order", 1)
        if not isinstance(self.ar_intercept, (bool, np.bool_)):
            raise ValueError(f"ar_intercept must be True or False; got {self.ar_intercept!r}")
        check_n_jobs(self.n_jobs)
        if level > pywt.dwt_max_level(n_samples, wavelet.dec_len):
            need = (wavelet.dec_len - 1) * 2**level
            raise ValueError(
                f"n_samples={n_samples} is too short for wavelet={wavelet.name!r} at "
                f"level={level}: need n_samples >= {need}"
            )
        lengths = band_lengths(n_samples, wavelet.dec_len, level)
        shortest = min(lengths)
        if shortest < 2 * order + 1:
            raise ValueError(
                f"ar_order={order} needs bands of at least {2 * order + 1} coefficients, but "
                f"n_samples={n_samples} gives {shortest} at level={level}; use longer windows "
                "or a lower ar_order"
            )
        return wavelet, level, order, lengths

    def _band_names(self):
        return [f"cA{self.level}"] + [f"cD{j}" for j in range(self.level, 0, -1)]

    def _name_prefixes(self):
        # Band-major columns: each band repeats all channels.
        return [f"{band}_" for band in self._band_names()]

    def _stat_names(self):
        first = 0 if self.ar_intercept else 1
        return ["mav", "ssc"] + [f"ar{k}" for k in range(first, self.ar_order + 1)]

    def _transform(self, X):
        wavelet, level, order, lengths = self._validate_params(X.shape[1])
        n_windows, _, n_channels = X.shape
        dec_lo, dec_hi = filters(wavelet)
        # (window, band, channel, [mav, ssc, ar0 .. ar<p>]): the column order.
        out = np.empty((n_windows, len(lengths), n_channels, order + 3))

        def process(start, stop):
            _kernels.dwt_features(X[start:stop], dec_lo, dec_hi, level, order, out[start:stop])

        run_chunks(process, n_windows, chunk_windows(n_channels), self.n_jobs)
        if not self.ar_intercept:
            out = np.delete(out, 2, axis=-1)
        return out.reshape(n_windows, -1)

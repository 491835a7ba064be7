"""DWT features of the paper: MAV, SSC and AR coefficients per wavelet band."""

from __future__ import annotations

import numpy as np
import pywt

from ._ar import lag_moments, n_moments, solve_ar
from ._common import (
    WindowFeatures,
    check_int,
    check_n_jobs,
    chunk_windows,
    run_chunks,
    ssc_count,
    to_time_major,
)
from ._wavelet import BandedDWT, discrete_wavelet

# Series per batch of the AR solve (see _transform).
SOLVE_SLICE = 2048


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
    windows and channels are processed at once, with no Python loop per
    window or channel: the DWT runs as BLAS matrix products on time-major
    blocks, and the AR fits are solved in a batch from a few lag moments per
    band.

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
    for an all-zero channel, ``[level, 0, ..., 0]`` for the approximation band
    of a constant channel (the band is centred on its mean before the fit).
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
        plan = BandedDWT(wavelet, level, n_samples)
        shortest = min(plan.band_lengths)
        if shortest < 2 * order + 1:
            raise ValueError(
                f"ar_order={order} needs bands of at least {2 * order + 1} coefficients, but "
                f"n_samples={n_samples} gives {shortest} at level={level}; use longer windows "
                "or a lower ar_order"
            )
        return plan

    def _band_names(self):
        return [f"cA{self.level}"] + [f"cD{j}" for j in range(self.level, 0, -1)]

    def _stat_names(self):
        first = 0 if self.ar_intercept else 1
        return ["mav", "ssc"] + [f"ar{k}" for k in range(first, self.ar_order + 1)]

    def get_feature_names_out(self, input_features=None):
        """Names of the output columns, such as ``cA3_ch1_mav``.

        Parameters
        ----------
        input_features : sequence of str, optional
            Channel names to use instead of ``ch1 .. chC``.

        Returns
        -------
        ndarray of str, shape (n_features_out,)
        """
        channels = self._channel_names(input_features)
        names = [
            f"{band}_{ch}_{stat}"
            for band in self._band_names()
            for ch in channels
            for stat in self._stat_names()
        ]
        return np.asarray(names, dtype=object)

    def _transform(self, X):
        plan = self._validate_params(X.shape[1])
        n_windows, _, n_channels = X.shape
        p = self.ar_order
        lengths = plan.band_lengths
        n_bands, n_series = len(lengths), n_windows * n_channels
        mav = np.empty((n_bands, n_series))
        ssc = np.empty((n_bands, n_series))
        moments = np.empty((n_bands, n_moments(p), n_series))
        shift = np.empty(n_series)
        ones = np.ones(max(lengths))

        def process(state, start, stop):
            width = (stop - start) * n_channels
            if width not in state:
                state[width] = (
                    plan.workspace(width),
                    np.empty((max(lengths), width)),
                    [np.empty((max(lengths), width), dtype=bool) for _ in range(3)],
                )
            ws, scratch, work = state[width]
            cols = slice(start * n_channels, stop * n_channels)
            to_time_major(X[start:stop], ws.signal)

            def on_band(b, c):
                L = c.shape[0]
                # A BLAS matrix-vector product sums over time faster than .sum(axis=0).
                np.dot(ones[:L], np.abs(c, out=scratch[:L]), out=mav[b, cols])
                ssc_count(c, ssc[b, cols], work)
                if b == 0:
                    # The approximation band carries the DC offset: centre it so
                    # the lag products do not cancel (details have zero mean).
                    s = shift[cols]
                    np.dot(ones[:L], c, out=s)
                    s /= L
                    c = np.subtract(c, s, out=scratch[:L])
                lag_moments(c, p, moments[b, :, cols])

            plan.run(ws, on_band)

        run_chunks(process, n_windows, chunk_windows(n_channels), self.n_jobs)

        L = np.asarray(lengths, dtype=np.float64)[:, None]
        stats = [mav / L, ssc / (L - 2)]
        shifts = np.zeros((n_bands, n_series))
        shifts[0] = shift
        coefs = np.empty((p + 1, n_bands, n_series))

        def solve(state, start, stop):
            sl = slice(start, stop)
            coefs[:, :, sl] = solve_ar(moments[:, :, sl].transpose(1, 0, 2), L, p, shifts[:, sl])

        # All bands at once, in slices small enough for the temporaries of the
        # batched solve to stay in cache.
        run_chunks(solve, n_series, SOLVE_SLICE, self.n_jobs)
        first = 0 if self.ar_intercept else 1
        stats += list(coefs[first:])
        # (stat, band, window * channel) -> (window, band, channel, stat)
        out = np.stack(stats, axis=-1).reshape(n_bands, n_windows, n_channels, len(stats))
        return np.ascontiguousarray(out.transpose(1, 0, 2, 3)).reshape(n_windows, -1)

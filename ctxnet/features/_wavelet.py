"""Wavelet set-up of the DWT features: filters, band lengths, and the bare DWT.

The DWT itself runs inside the compiled kernel (:mod:`._kernels`), in
PyWavelets' ``"symmetric"`` mode (half-sample symmetric extension), so the
bands equal ``pywt.wavedec(x, wavelet, level, mode="symmetric")`` to rounding,
with the same lengths (checked in the tests through :func:`wavedec`).
"""

from __future__ import annotations

import numpy as np
import pywt

from . import _kernels


def discrete_wavelet(name):
    """Return the ``pywt.Wavelet`` called ``name``, or raise a ValueError naming ``wavelet``."""
    if isinstance(name, pywt.Wavelet):
        return name
    if not isinstance(name, str) or name not in pywt.wavelist(kind="discrete"):
        raise ValueError(
            f"wavelet must name a discrete PyWavelets wavelet such as 'db6'; got {name!r}"
        )
    return pywt.Wavelet(name)


def filters(wavelet):
    """The decomposition filters ``(dec_lo, dec_hi)`` as contiguous float64 arrays."""
    return (
        np.ascontiguousarray(wavelet.dec_lo, dtype=np.float64),
        np.ascontiguousarray(wavelet.dec_hi, dtype=np.float64),
    )


def band_lengths(n_samples, filter_len, level):
    """Lengths of ``cA<level>, cD<level>, ..., cD1`` for series of ``n_samples``.

    Each level maps ``n`` samples to ``(n + F - 1) // 2`` coefficients, as
    ``pywt.dwt_coeff_len(n, F, "symmetric")``.
    """
    lengths, n = [], n_samples
    for _ in range(level):
        n = (n + filter_len - 1) // 2
        lengths.append(n)
    return [n] + lengths[::-1]


def wavedec(X, wavelet, level):
    """The bands of every (window, channel), computed by the features' kernel.

    Parameters
    ----------
    X : array-like of shape (n_windows, n_samples, n_channels)
    wavelet : str or pywt.Wavelet
    level : int
        At most ``pywt.dwt_max_level(n_samples, wavelet.dec_len)``.

    Returns
    -------
    list of ndarray of shape (n_windows, L_b, n_channels)
        ``[cA<level>, cD<level>, ..., cD1]``, the layout of
        ``pywt.wavedec(X, wavelet, level=level, axis=1)``.
    """
    wavelet = discrete_wavelet(wavelet)
    X = np.ascontiguousarray(X, dtype=np.float64)
    lengths = band_lengths(X.shape[1], wavelet.dec_len, level)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
    out = np.empty((X.shape[0], X.shape[2], sum(lengths)))
    _kernels.wavedec(X, *filters(wavelet), level, starts, out)
    return [out[:, :, s : s + L].transpose(0, 2, 1) for s, L in zip(starts, lengths, strict=True)]

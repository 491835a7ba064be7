"""Khushaba's time-domain power spectral descriptors (TD-PSD; Al-Timemy et al. 2016)."""

from __future__ import annotations

import warnings

import numpy as np

from ._common import (
    WindowFeatures,
    check_finite_windows,
    check_min_samples,
    check_n_jobs,
    check_number,
    chunk_windows,
    run_chunks,
)

# Added to x**2 before the logarithm, as the authors' code does (MATLAB's eps).
_LOG_FLOOR = np.finfo(np.float64).eps


def _descriptors(S, power):
    """The six log-descriptors of each row of ``S`` (..., n_samples) -> (..., 6).

    Spectral moments from the time domain (Parseval): m0 from the signal, m2 and
    m4 from its first and second differences, each compressed by ``m**power / power``.
    """
    n = S.shape[-1]
    d1 = np.diff(S, axis=-1)
    d2 = np.diff(d1, axis=-1)
    m0 = np.sqrt(np.sum(S * S, axis=-1)) ** power / power
    m2 = np.sqrt(np.sum(d1 * d1, axis=-1) / (n - 1)) ** power / power
    m4 = np.sqrt(np.sum(d2 * d2, axis=-1) / (n - 1)) ** power / power
    sparseness = m0 / np.sqrt(np.abs((m0 - m2) * (m0 - m4)))
    irregularity = m2 / np.sqrt(m0 * m4)
    wl_ratio = np.sum(np.abs(d1), axis=-1) / np.sum(np.abs(d2), axis=-1)
    return np.log(np.abs(np.stack(
        [m0, m0 - m2, m0 - m4, sparseness, irregularity, wl_ratio], axis=-1)))


class TDPSDFeatures(WindowFeatures):
    """Khushaba's TD-PSD set: six spectral descriptors per channel, computed in the time domain.

    Designed by the signalset-3 authors for robustness to the force level
    (A. Al-Timemy, R. N. Khushaba, G. Bugmann, J. Escudero, IEEE TNSRE 24(6),
    2016; R. N. Khushaba et al., Neural Networks 55, 2014). For a channel ``x``
    of ``n`` samples, with ``d1, d2`` its first and second differences and
    ``c(m) = m**power / power``:

    - ``m0 = c(sqrt(sum(x**2)))``, ``m2 = c(sqrt(sum(d1**2) / (n - 1)))``,
      ``m4 = c(sqrt(sum(d2**2) / (n - 1)))`` (the zero, second and fourth
      order spectral moments, by Parseval's theorem);
    - the descriptors ``log|f|`` of ``f`` in ``m0``, ``m0 - m2``, ``m0 - m4``,
      the sparseness ``m0 / sqrt(|(m0 - m2) (m0 - m4)|)``, the irregularity
      factor ``m2 / sqrt(m0 m4)`` and the waveform-length ratio
      ``sum|d1| / sum|d2|``;
    - each column is the orientation of one descriptor between ``x`` and its
      nonlinear version ``log(x**2 + eps)``: ``-2 a b / (a**2 + b**2)``, in
      ``[-1, 1]``, where ``a`` is the descriptor of ``x`` and ``b`` that of
      ``log(x**2 + eps)`` (``eps`` the float64 machine epsilon).

    These are the formulas of the authors' published ``getTDPSDfeat`` (Rami
    Khushaba's repository; an older copy, ``getTDPSDfeatv1``, leaves out the
    ``n - 1`` of ``m2`` and ``m4``, differentiates a zero-padded signal, which
    amounts to second and fourth differences, and takes the square root of the
    waveform-length ratio). Decision: where a descriptor is undefined or
    infinite - a flat channel has ``m0 = 0`` and ``log 0``, an exactly linear
    ramp a zero second difference (one with rounding noise in its samples is no
    longer exactly linear and gets the noise's values), ``0 / 0`` in the ratios -
    the column is 0,
    the limit of the orientation when one side diverges, so a dead electrode
    never stops a recognizer; a NaN or infinity in ``X`` still raises, naming
    the window, sample and channel.

    Parameters
    ----------
    power : float, default=0.1
        Exponent ``λ`` of the moment compression ``m**λ / λ`` (the authors' 0.1), in
        ``[0.001, 1]``: a compression, neither an expansion (which overflows) nor so
        small that the moments round to one value.
    n_jobs : int or None, default=None
        Threads over chunks of windows, as in :class:`DWTFeatures`.

    Attributes
    ----------
    n_samples_in_, n_channels_in_, n_features_in_ : int
        Window length and channels seen in ``fit``, as :class:`TimeDomainFeatures`.

    Notes
    -----
    Column order is channel-major, as :class:`TimeDomainFeatures`: ``ch1_m0,
    ch1_m0_m2, ch1_m0_m4, ch1_sparseness, ch1_irregularity, ch1_wl_ratio,
    ch2_m0, ...``, 6 columns per channel (the authors' code orders them
    descriptor-major; the set is the same). The window's scale cancels in the
    orientation only in part: ``m0`` grows with the amplitude, the ratios do not.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).standard_normal((10, 500, 8))
    >>> F = TDPSDFeatures().fit_transform(X)
    >>> F.shape, bool(np.all(np.abs(F) <= 1))
    ((10, 48), True)
    """

    def __init__(self, power=0.1, n_jobs=None):
        self.power = power
        self.n_jobs = n_jobs

    def _validate_params(self, n_samples):
        check_number(self.power, "power", positive=True)
        if not 1e-3 <= self.power <= 1:
            raise ValueError(f"power must be in [0.001, 1] (the authors' 0.1); got {self.power!r}")
        check_n_jobs(self.n_jobs)
        check_min_samples(n_samples, 3, type(self).__name__)  # a second difference

    def _stat_names(self):
        return ["m0", "m0_m2", "m0_m4", "sparseness", "irregularity", "wl_ratio"]

    def _transform(self, X):
        self._validate_params(X.shape[1])
        n_windows, n_samples, n_channels = X.shape
        # The degenerate-descriptor rule below must not hide a NaN of the input,
        # nor an overflow: below this bound sum(d2**2) <= 16 n max|x|**2 stays finite.
        if not np.isfinite(X).all():
            check_finite_windows(X)
        if np.abs(X).max() > np.sqrt(np.finfo(np.float64).max / (16 * n_samples)):
            raise ValueError("X has values too large: the TD-PSD moments overflow float64")
        if np.mean(X * X) < 100 * _LOG_FLOOR:
            # The recipe's eps is absolute: at this scale log(x**2 + eps) is nearly flat.
            warnings.warn("TDPSDFeatures: the windows' mean square is below 100 x the float64 "
                          "epsilon, so log(x**2 + eps) is nearly constant and many columns "
                          "degenerate to 0: scale the recordings up (e.g. to millivolts)",
                          stacklevel=3)
        power = float(self.power)
        out = np.empty((n_windows, n_channels, 6))

        def process(start, stop):
            # (window, channel, sample) rows: every sum runs along one contiguous
            # row, so a window's columns do not depend on the batch around it.
            x = np.ascontiguousarray(X[start:stop].transpose(0, 2, 1))
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                a = _descriptors(x, power)
                b = _descriptors(np.log(x * x + _LOG_FLOOR), power)
                orientation = -2.0 * a * b / (a * a + b * b)
            out[start:stop] = np.where(np.isfinite(orientation), orientation, 0.0)

        run_chunks(process, n_windows, chunk_windows(n_channels), self.n_jobs)
        return out.reshape(n_windows, n_channels * 6)

"""Multilevel DWT of many series at once, as small dense matrix products.

``pywt.wavedec`` loops in C over every 1-D series; for thousands of short
windows that loop is the bottleneck. One DWT level is a correlation with the
two decomposition filters at stride 2, so ``BLOCK`` consecutive outputs of a
filter depend on ``2 * BLOCK + F - 2`` consecutive inputs through one fixed
block matrix. With the series laid out time-major, ``(n_samples, n_series)``,
every block of inputs is a BLAS-ready strided view, and one stacked
``np.matmul`` per filter computes a whole level for all series.

The extension is PyWavelets' ``"symmetric"`` mode (half-sample symmetric), so
the bands equal ``pywt.wavedec(x, wavelet, level, mode="symmetric")`` to
rounding (checked in the tests).
"""

from __future__ import annotations

import numpy as np
import pywt
from numpy.lib.stride_tricks import as_strided

# Outputs per block and filter: small blocks waste few multiplications on the
# zeros of the block matrix, large ones make fewer, larger BLAS calls; 2 was
# fastest for db6 (1 to 8 tried).
BLOCK = 2


def discrete_wavelet(name):
    """Return the ``pywt.Wavelet`` called ``name``, or raise a ValueError naming ``wavelet``."""
    if isinstance(name, pywt.Wavelet):
        return name
    if not isinstance(name, str) or name not in pywt.wavelist(kind="discrete"):
        raise ValueError(
            f"wavelet must name a discrete PyWavelets wavelet such as 'db6'; got {name!r}"
        )
    return pywt.Wavelet(name)


class BandedDWT:
    """Plan of a ``level``-level DWT of series of ``n_samples`` samples.

    Parameters
    ----------
    wavelet : pywt.Wavelet
        A discrete wavelet with filter length ``F``.
    level : int
        Number of decomposition levels.
    n_samples : int
        Length of each series; every level's input must hold at least
        ``F - 1`` samples (true whenever ``level <= pywt.dwt_max_level``).

    Attributes
    ----------
    band_lengths : list of int
        Lengths of ``cA<level>, cD<level>, ..., cD1``.
    """

    def __init__(self, wavelet, level, n_samples):
        F, B = wavelet.dec_len, BLOCK
        self.filter_len, self.block = F, B
        self.pad_left = F - 2
        self.block_in = 2 * B + F - 2
        # Correlating with the reversed filters reproduces pywt's convolution.
        self.matrices = []
        for taps in (wavelet.dec_lo, wavelet.dec_hi):
            A = np.zeros((B, self.block_in))
            for i in range(B):
                A[i, 2 * i : 2 * i + F] = taps[::-1]
            self.matrices.append(A)
        self.levels = []  # (input length, output length, blocks, padded rows)
        n = n_samples
        for _ in range(level):
            if n < F - 1:
                raise ValueError(f"a series of {n} samples is too short for filter length {F}")
            out_len = (n + F - 1) // 2
            blocks = -(-out_len // B)
            self.levels.append((n, out_len, blocks, 2 * B * blocks + F - 2))
            n = out_len
        self.n_samples = n_samples
        self.band_lengths = [n] + [lv[1] for lv in reversed(self.levels)]

    def workspace(self, n_series):
        """Allocate the buffers and views for blocks of ``n_series`` series."""
        return _Workspace(self, n_series)

    def run(self, ws, on_band):
        """Decompose the signal held in ``ws.signal`` and hand each band over.

        Parameters
        ----------
        ws : workspace from :meth:`workspace`
            Its ``signal`` view, ``(n_samples, n_series)``, must be filled.
        on_band : callable
            Called as ``on_band(index, band)`` as soon as each band exists
            (``index`` 0 is ``cA<level>``, 1 is ``cD<level>``, ... ``level``
            is ``cD1``), so its features are taken while it is in cache.
        """
        lo, hi = self.matrices
        level = len(self.levels)
        for i, (n, _, _, rows) in enumerate(self.levels):
            self._extend(ws.padded[i], n, rows)
            np.matmul(hi, ws.blocks[i], out=ws.hi_out[i])
            np.matmul(lo, ws.blocks[i], out=ws.lo_out[i])
            on_band(level - i, ws.details[i])
        on_band(0, ws.approx)

    def _extend(self, xp, n, rows):
        """Fill the symmetric extension around ``xp[pad_left : pad_left + n]``."""
        p, F = self.pad_left, self.filter_len
        # x[-j] = x[j - 1] on the left, x[n - 1 + j] = x[n - j] on the right.
        xp[:p] = xp[p : 2 * p][::-1]
        end = p + n
        right = min(F - 1, rows - end)
        xp[end : end + right] = xp[end - right : end][::-1]
        # Rows past the extension only feed outputs that are dropped.
        xp[end + right : rows] = 0.0


class _Workspace:
    """Buffers of one thread for one block width; views are made once, here."""

    def __init__(self, plan, n_series):
        N, p, B = n_series, plan.pad_left, plan.block
        self.padded, self.blocks, self.hi_out, self.lo_out, self.details = [], [], [], [], []
        xp = np.empty((plan.levels[0][3], N))
        for i, (_, out_len, blocks, _) in enumerate(plan.levels):
            self.padded.append(xp)
            rs = xp.strides[0]
            self.blocks.append(
                as_strided(xp, shape=(blocks, plan.block_in, N), strides=(2 * B * rs, rs, 8))
            )
            hi = np.empty((blocks * B, N))
            self.hi_out.append(hi.reshape(blocks, B, N))
            self.details.append(hi[:out_len])
            # The lo output lands where the next level reads it: no copy.
            next_rows = plan.levels[i + 1][3] if i + 1 < len(plan.levels) else 0
            xp = np.empty((max(next_rows, p + blocks * B), N))
            self.lo_out.append(xp[p : p + blocks * B].reshape(blocks, B, N))
        self.approx = xp[p : p + plan.levels[-1][1]]
        self.signal = self.padded[0][p : p + plan.n_samples]

"""Compiled kernels of the feature extractors (numba).

:func:`dwt_features` computes, for every (window, channel), the multilevel DWT
in PyWavelets' ``"symmetric"`` mode and, while each band is in cache, its MAV,
SSC count and AR(p) fit; :func:`td_features` computes Hudgins' MAV, WL, ZC and
SSC. Both make one pass over the input and allocate only small buffers.

Layout. Up to ``MAX_LANES`` series (a series is one (window, channel) pair,
numbered window-major) are copied side by side into time-major buffers
``(n_rows, lanes)``, and every inner loop runs over the lanes. Those loops have
a run-time trip count, which is what lets LLVM's loop vectoriser take them
(numba leaves the SLP vectoriser off, and fixed-size loops get unrolled into
scalar code). No sum is reassociated (``fastmath`` is off): each lane is the
plain sequential computation of its own series, in the order pywt and a
per-sample loop use, so results do not depend on which series share a block
or on how the windows are split between calls. Sums over time are taken a few
rows per pass (``ROWS``) to save loads and stores of the accumulators, still
in sequential order.

The innermost (lane) index is always a plain loop variable, never ``lane +
k``: numba wraps negative indices around, and on a computed innermost index
that makes LLVM emit gathers and scatters instead of plain vector loads.

All jitted code lives in this one module on purpose: numba's on-disk cache
(``cache=True``) is only invalidated by edits to the source file of the
cached function, not to the files of the functions it calls.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Series side by side in a block: long enough to amortise the set-up of each
# vectorised loop, short enough for the three DWT buffers to stay in L2
# (8 to 128 tried; 64 and 128 were fastest, and 64 needs half the cache).
MAX_LANES = 64
# Filter taps per pass of the DWT's vectorised loop (the filters are
# zero-padded to a multiple of it), and rows per pass of the sums over time;
# the unrolled loop bodies below are written for these values.
TAPS = 4
ROWS = 4

# Relative LDL^T pivots d_j / A_jj (the pivots of the Jacobi-scaled lag
# covariance) below this mark a (nearly) collinear design, e.g. an all-zero or
# constant band; such systems get the minimum-norm least-squares solution.
SINGULAR_PIVOT = 1e-10
# Relative cut-off of the eigenvalues in that solution, as in
# ``np.linalg.pinv(G, rcond=PINV_RCOND, hermitian=True)``.
PINV_RCOND = 1e-12


def _jit(func):
    """``njit`` with an on-disk cache where one can be written, without one elsewhere."""
    options = dict(nogil=True, fastmath=False, error_model="numpy")
    try:
        return njit(cache=True, **options)(func)
    except RuntimeError:
        # No writable cache directory (read-only install and no writable user
        # cache): numba refuses cache=True; compile once per process instead.
        return njit(cache=False, **options)(func)


# --- blocks of series -------------------------------------------------------------


@_jit
def _gather(X, s0, nl, buf, pad):
    """``buf[pad + t, l] = X[w, t, c]`` for the ``nl`` series ``s0 + l`` = (w, c)."""
    C = X.shape[2]
    lane = 0
    while lane < nl:  # one window at a time: rows of consecutive channels
        w, c0 = divmod(s0 + lane, C)
        width = min(C - c0, nl - lane)
        x = X[w]
        for t in range(x.shape[0]):
            src = x[t, c0 : c0 + width]
            dst = buf[pad + t, lane : lane + width]
            for k in range(width):
                dst[k] = src[k]
        lane += width


@_jit
def _series(s, C):
    """(window, channel) of series ``s``."""
    return divmod(s, C)


# --- DWT --------------------------------------------------------------------------


@_jit
def padded_filters(dec_lo, dec_hi):
    """The filters as ``(n_blocks, TAPS)`` arrays, zero-padded at the end."""
    F = dec_lo.size
    n_blocks = -(-F // TAPS)
    lo = np.zeros((n_blocks, TAPS))
    hi = np.zeros((n_blocks, TAPS))
    for j in range(F):
        lo[j // TAPS, j % TAPS] = dec_lo[j]
        hi[j // TAPS, j % TAPS] = dec_hi[j]
    return lo, hi


@_jit
def _pad(filter_len):
    """Rows before the signal in a level buffer: the reach of the padded filters."""
    return -(-filter_len // TAPS) * TAPS - 1


@_jit
def _buffers(n_samples, lanes, filter_len):
    """Two ping-pong buffers for the extended inputs of the levels, one for the details.

    Rows beyond the extensions (below, the reach of the zero taps of the
    padding; above, the inputs of the spare coefficient of :func:`_dwt_level`)
    are zeroed here, once, so that they stay finite.
    """
    rows = _pad(filter_len) + n_samples + filter_len + 2
    return (
        np.zeros((rows, lanes)),
        np.zeros((rows, lanes)),
        np.zeros(((n_samples + filter_len) // 2 + 1, lanes)),
    )


@_jit
def _symmetric_index(t, n):
    """Index into ``x[0 .. n-1]`` of sample ``t`` of the half-sample symmetric extension."""
    r = t % (2 * n)  # numba follows Python: r >= 0
    return r if r < n else 2 * n - 1 - r


@_jit
def _extend(buf, pad, n, nl, filter_len):
    """Fill the symmetric extension around ``buf[pad : pad + n, :nl]``.

    ``x[-1 - k] = x[k]`` and ``x[n + k] = x[n - 1 - k]``, repeated with period
    ``2 n`` where the filter is longer than the signal (PyWavelets' mode).
    """
    for k in range(1, pad + 1):
        src = buf[pad + _symmetric_index(-k, n)]
        dst = buf[pad - k]
        for lane in range(nl):
            dst[lane] = src[lane]
    for k in range(filter_len - 1):
        src = buf[pad + _symmetric_index(n + k, n)]
        dst = buf[pad + n + k]
        for lane in range(nl):
            dst[lane] = src[lane]


@_jit
def _dwt_level(src, pad, n, nl, filter_len, lo_taps, hi_taps, lo, hi):
    """One DWT level of the extended signals ``src[pad : pad + n, :nl]``.

    Writes the ``(n + F - 1) // 2`` approximation coefficients to ``lo[pad:]``
    and the detail coefficients to ``hi[0:]``, and returns their number.
    Output ``o`` is ``sum_j h[j] x[2 o + 1 - j]``, summed in pywt's order
    (``0 + h[0] x[..] + h[1] x[..] + ...``); the zero taps of the padding add
    nothing. Two outputs per pass share the loads of their common inputs (an
    odd count computes one coefficient more, into a spare row, unused).
    """
    out_len = (n + filter_len - 1) // 2
    for o in range(0, out_len, 2):
        r = pad + 2 * o + 1  # newest input of output o; o + 1 reaches two rows further
        y = pad + o
        for jb in range(lo_taps.shape[0]):
            a0, a1, a2, a3 = lo_taps[jb, 0], lo_taps[jb, 1], lo_taps[jb, 2], lo_taps[jb, 3]
            b0, b1, b2, b3 = hi_taps[jb, 0], hi_taps[jb, 1], hi_taps[jb, 2], hi_taps[jb, 3]
            if jb == 0:
                for lane in range(nl):
                    v0, v1, v2 = src[r + 2, lane], src[r + 1, lane], src[r, lane]
                    v3, v4, v5 = src[r - 1, lane], src[r - 2, lane], src[r - 3, lane]
                    lo[y, lane] = 0.0 + a0 * v2 + a1 * v3 + a2 * v4 + a3 * v5
                    hi[o, lane] = 0.0 + b0 * v2 + b1 * v3 + b2 * v4 + b3 * v5
                    lo[y + 1, lane] = 0.0 + a0 * v0 + a1 * v1 + a2 * v2 + a3 * v3
                    hi[o + 1, lane] = 0.0 + b0 * v0 + b1 * v1 + b2 * v2 + b3 * v3
            else:
                for lane in range(nl):
                    v0, v1, v2 = src[r + 2, lane], src[r + 1, lane], src[r, lane]
                    v3, v4, v5 = src[r - 1, lane], src[r - 2, lane], src[r - 3, lane]
                    lo[y, lane] = lo[y, lane] + a0 * v2 + a1 * v3 + a2 * v4 + a3 * v5
                    hi[o, lane] = hi[o, lane] + b0 * v2 + b1 * v3 + b2 * v4 + b3 * v5
                    lo[y + 1, lane] = lo[y + 1, lane] + a0 * v0 + a1 * v1 + a2 * v2 + a3 * v3
                    hi[o + 1, lane] = hi[o + 1, lane] + b0 * v0 + b1 * v1 + b2 * v2 + b3 * v3
            r -= TAPS
    return out_len


@_jit
def wavedec(X, dec_lo, dec_hi, level, starts, out):
    """The DWT bands alone: ``out[w, c, starts[b] : starts[b] + L_b]`` is band ``b``.

    Bands are ordered as ``pywt.wavedec`` returns them (``cA<level>``,
    ``cD<level>``, ..., ``cD1``). The same steps as :func:`dwt_features`;
    used to test the DWT on its own.
    """
    n_windows, n_samples, C = X.shape
    S = n_windows * C
    F = dec_lo.size
    pad = _pad(F)
    lo_taps, hi_taps = padded_filters(dec_lo, dec_hi)
    a, b, hi = _buffers(n_samples, min(S, MAX_LANES), F)
    for s0 in range(0, S, MAX_LANES):
        nl = min(MAX_LANES, S - s0)
        _gather(X, s0, nl, a, pad)
        n = n_samples
        for i in range(level):
            _extend(a, pad, n, nl, F)
            n = _dwt_level(a, pad, n, nl, F, lo_taps, hi_taps, b, hi)
            a, b = b, a
            for lane in range(nl):
                w, c = _series(s0 + lane, C)
                for t in range(n):
                    out[w, c, starts[level - i] + t] = hi[t, lane]
        for lane in range(nl):
            w, c = _series(s0 + lane, C)
            for t in range(n):
                out[w, c, starts[0] + t] = a[pad + t, lane]


# --- band statistics and AR fits ----------------------------------------------------


@_jit
def _abs_sums(c, start, stop, nl, mav, total):
    """``mav += sum |c[t]|`` and ``total += sum c[t]`` over rows ``start .. stop - 1``."""
    t = start
    while t + ROWS <= stop:
        for lane in range(nl):
            v0, v1, v2, v3 = c[t, lane], c[t + 1, lane], c[t + 2, lane], c[t + 3, lane]
            m = mav[lane]
            m += abs(v0)
            m += abs(v1)
            m += abs(v2)
            m += abs(v3)
            mav[lane] = m
            s = total[lane]
            s += v0
            s += v1
            s += v2
            s += v3
            total[lane] = s
        t += ROWS
    for r in range(t, stop):
        for lane in range(nl):
            mav[lane] += abs(c[r, lane])
            total[lane] += c[r, lane]


@_jit
def _turns(c, start, stop, nl, count):
    """Count the strict local extrema among rows ``start + 1 .. stop - 2``.

    Row ``t`` counts when ``(c[t] - c[t-1]) * (c[t+1] - c[t]) < 0``, decided
    from comparisons (the signs of the differences, without forming them).
    """
    t = start + 1
    while t + ROWS <= stop - 1:
        for lane in range(nl):
            v0, v1, v2 = c[t - 1, lane], c[t, lane], c[t + 1, lane]
            v3, v4, v5 = c[t + 2, lane], c[t + 3, lane], c[t + 4, lane]
            u1, d1 = v1 > v0, v1 < v0
            u2, d2 = v2 > v1, v2 < v1
            u3, d3 = v3 > v2, v3 < v2
            u4, d4 = v4 > v3, v4 < v3
            u5, d5 = v5 > v4, v5 < v4
            count[lane] += (((u1 & d2) | (d1 & u2)) + ((u2 & d3) | (d2 & u3))) + (
                ((u3 & d4) | (d3 & u4)) + ((u4 & d5) | (d4 & u5))
            )
        t += ROWS
    for r in range(t, stop - 1):
        for lane in range(nl):
            prev, cur, nxt = c[r - 1, lane], c[r, lane], c[r + 1, lane]
            count[lane] += ((cur > prev) & (nxt < cur)) | ((cur < prev) & (nxt > cur))


@_jit
def _lag_products(c, start, stop, nl, order, R):
    """``R[d] += sum_t c[t] c[t + d]`` over rows ``start <= t < stop - d``, d = 0 .. p.

    Four lags and ``ROWS`` rows per pass (``R`` has rows for the lags up to
    the next multiple of four; the extra ones are left unspecified).
    """
    for d0 in range(0, order + 1, 4):
        t = start
        while t + ROWS + d0 + 3 <= stop:
            for lane in range(nl):
                x0, x1, x2, x3 = c[t, lane], c[t + 1, lane], c[t + 2, lane], c[t + 3, lane]
                y0, y1, y2 = c[t + d0, lane], c[t + d0 + 1, lane], c[t + d0 + 2, lane]
                y3, y4, y5 = c[t + d0 + 3, lane], c[t + d0 + 4, lane], c[t + d0 + 5, lane]
                y6 = c[t + d0 + 6, lane]
                r0, r1, r2, r3 = R[d0, lane], R[d0 + 1, lane], R[d0 + 2, lane], R[d0 + 3, lane]
                r0 += x0 * y0
                r0 += x1 * y1
                r0 += x2 * y2
                r0 += x3 * y3
                r1 += x0 * y1
                r1 += x1 * y2
                r1 += x2 * y3
                r1 += x3 * y4
                r2 += x0 * y2
                r2 += x1 * y3
                r2 += x2 * y4
                r2 += x3 * y5
                r3 += x0 * y3
                r3 += x1 * y4
                r3 += x2 * y5
                r3 += x3 * y6
                R[d0, lane], R[d0 + 1, lane], R[d0 + 2, lane], R[d0 + 3, lane] = r0, r1, r2, r3
            t += ROWS
        for d in range(d0, min(d0 + 4, order + 1)):
            for s in range(t, stop - d):
                for lane in range(nl):
                    R[d, lane] += c[s, lane] * c[s + d, lane]


@_jit
def _solve_ar(R, total, shift, c, off, L, nl, p, work):
    """AR(p) coefficients ``[intercept, a_1 .. a_p]`` of every lane, as a (p + 1, lanes) array.

    The model is the least-squares regression of ``x[t]`` on ``1, x[t-1], ..,
    x[t-p]`` for ``t = p .. L-1`` (statsmodels' ``AutoReg(trend="c")``), where
    ``x = u + shift`` and ``u = c[off : off + L]``. Its normal equations come
    from the moments of ``u``: the lag products ``R_d`` less the products of
    the ``p`` rows the regression leaves out at either end, and the sum
    ``total`` less those rows. The intercept is eliminated by centring (the
    Schur complement of the normal equations) and the slopes come from an
    LDL^T factorisation of the lag covariance, whose pivots are tested
    relative to its diagonal (Jacobi scaling, so the test does not depend on
    the units). Collinear lags (a flat or all-zero band) have no unique
    solution; they get the minimum-norm least-squares one (:func:`_min_norm`),
    so the result is deterministic and nothing raises. Non-finite moments give
    non-finite coefficients. Every step runs across the lanes.
    """
    q = p + 1
    U, Lf, s, mean, piv, x, beta, tmp, singular = work
    m = L - p
    head, tail = off, off + L - p
    for k in range(q):
        for lag in range(k, q):
            d = lag - k
            u = U[k, lag]
            for lane in range(nl):
                u[lane] = R[d, lane]
            for i in range(p - lag):  # rows s < p - lag
                for lane in range(nl):
                    u[lane] -= c[head + i, lane] * c[head + i + d, lane]
            for i in range(p - lag, p - d):  # rows s >= L - lag
                for lane in range(nl):
                    u[lane] -= c[tail + i, lane] * c[tail + i + d, lane]
            for lane in range(nl):
                U[lag, k, lane] = u[lane]
        v = s[k]
        for lane in range(nl):
            v[lane] = total[lane]
        for i in range(p - k):
            for lane in range(nl):
                v[lane] -= c[head + i, lane]
        for i in range(p - k, p):
            for lane in range(nl):
                v[lane] -= c[tail + i, lane]
        for lane in range(nl):
            mean[k, lane] = v[lane] / m
    # A[i, j] = cov(i+1, j+1) and b[i] = cov(0, i+1), the lag covariances about
    # the means over the regression rows; A = L D L^T, D in piv.
    for lane in range(nl):
        singular[lane] = False
    for j in range(p):
        a, dj = tmp[0], piv[j]
        for lane in range(nl):
            a[lane] = U[j + 1, j + 1, lane] - s[j + 1, lane] * mean[j + 1, lane]
            dj[lane] = a[lane]
        for k in range(j):
            for lane in range(nl):
                dj[lane] -= Lf[j, k, lane] * Lf[j, k, lane] * piv[k, lane]
        for lane in range(nl):
            singular[lane] |= not dj[lane] > SINGULAR_PIVOT * a[lane]
        for i in range(j + 1, p):
            v = Lf[i, j]
            for lane in range(nl):
                v[lane] = U[j + 1, i + 1, lane] - s[j + 1, lane] * mean[i + 1, lane]
            for k in range(j):
                for lane in range(nl):
                    v[lane] -= Lf[i, k, lane] * Lf[j, k, lane] * piv[k, lane]
            for lane in range(nl):
                v[lane] /= dj[lane]
    for i in range(p):  # L y = b
        v = x[i]
        for lane in range(nl):
            v[lane] = U[0, i + 1, lane] - s[0, lane] * mean[i + 1, lane]
        for k in range(i):
            for lane in range(nl):
                v[lane] -= Lf[i, k, lane] * x[k, lane]
    for i in range(p - 1, -1, -1):  # D L^T a = y
        v = x[i]
        for lane in range(nl):
            v[lane] /= piv[i, lane]
        for k in range(i + 1, p):
            for lane in range(nl):
                v[lane] -= Lf[k, i, lane] * x[k, lane]
    b0 = beta[0]
    for lane in range(nl):
        b0[lane] = mean[0, lane]
    for k in range(p):
        for lane in range(nl):
            b0[lane] -= x[k, lane] * mean[k + 1, lane]
            beta[k + 1, lane] = x[k, lane]
    for lane in range(nl):
        if singular[lane]:
            finite = True
            for k in range(q):
                finite &= np.isfinite(s[k, lane])
                for lag in range(q):
                    finite &= np.isfinite(U[k, lag, lane])
            if finite:
                _min_norm(U[:, :, lane], s[:, lane], m, beta[:, lane])
    for lane in range(nl):
        slopes = 0.0
        for k in range(p):
            slopes += beta[k + 1, lane]
        b0[lane] += shift[lane] * (1.0 - slopes)
    return beta


@_jit
def _solve_workspace(order, lanes):
    """Work arrays of :func:`_solve_ar`."""
    q = order + 1
    return (
        np.zeros((q, q, lanes)),  # U
        np.zeros((q, q, lanes)),  # Lf
        np.zeros((q, lanes)),  # s
        np.zeros((q, lanes)),  # mean
        np.zeros((q, lanes)),  # piv
        np.zeros((q, lanes)),  # x
        np.zeros((q, lanes)),  # beta
        np.zeros((1, lanes)),  # tmp
        np.zeros(lanes, dtype=np.bool_),  # singular
    )


@_jit
def _min_norm(U, s, m, beta):
    """Minimum-norm solution of the full normal equations ``G beta = g``, into ``beta``.

    ``G = [[m, s_1 .. s_p], [s_k, U_kl]]`` and ``g = [s_0, U_01 .. U_0p]``;
    the pseudo-inverse drops the eigenvalues of ``G`` up to ``PINV_RCOND``
    times the largest, as ``np.linalg.pinv(G, rcond=PINV_RCOND, hermitian=True)``.
    """
    q = s.size
    G = np.empty((q, q))
    g = np.empty(q)
    G[0, 0] = m
    g[0] = s[0]
    for k in range(1, q):
        G[0, k] = s[k]
        G[k, 0] = s[k]
        g[k] = U[0, k]
        for lag in range(1, q):
            G[k, lag] = U[k, lag]
    V = _jacobi_eigh(G)
    cutoff = 0.0
    for k in range(q):
        cutoff = max(cutoff, abs(G[k, k]))
    cutoff *= PINV_RCOND
    beta[:] = 0.0
    for k in range(q):
        lam = G[k, k]
        if abs(lam) > cutoff:
            proj = 0.0
            for i in range(q):
                proj += V[i, k] * g[i]
            proj /= lam
            for i in range(q):
                beta[i] += V[i, k] * proj


@_jit
def _jacobi_eigh(A):
    """Eigen-decomposition of a small symmetric matrix by cyclic Jacobi rotations.

    Overwrites ``A`` with (numerically) its diagonal of eigenvalues and returns
    the orthogonal matrix ``V`` of eigenvectors (columns), ``A = V diag V^T``.
    Jacobi's method is accurate to a few ulps relative to ``||A||`` and its
    result depends on nothing but ``A``.
    """
    q = A.shape[0]
    V = np.eye(q)
    for _ in range(64):  # converges quadratically; a few sweeps in practice
        off = 0.0
        scale = 0.0
        for i in range(q):
            scale += A[i, i] * A[i, i]
            for j in range(i + 1, q):
                off += A[i, j] * A[i, j]
        if not off > 1e-32 * scale:  # also stops on NaN
            break
        for i in range(q - 1):
            for j in range(i + 1, q):
                aij = A[i, j]
                if aij == 0.0:
                    continue
                # Rotation that zeroes A[i, j] (Golub & Van Loan, Alg. 8.4.1).
                tau = (A[j, j] - A[i, i]) / (2.0 * aij)
                if tau >= 0:
                    t = 1.0 / (tau + np.sqrt(1.0 + tau * tau))
                else:
                    t = -1.0 / (-tau + np.sqrt(1.0 + tau * tau))
                cs = 1.0 / np.sqrt(1.0 + t * t)
                sn = t * cs
                for k in range(q):  # A <- A J
                    aki, akj = A[k, i], A[k, j]
                    A[k, i] = cs * aki - sn * akj
                    A[k, j] = sn * aki + cs * akj
                for k in range(q):  # A <- J^T A
                    aik, ajk = A[i, k], A[j, k]
                    A[i, k] = cs * aik - sn * ajk
                    A[j, k] = sn * aik + cs * ajk
                for k in range(q):  # V <- V J
                    vki, vkj = V[k, i], V[k, j]
                    V[k, i] = cs * vki - sn * vkj
                    V[k, j] = sn * vki + cs * vkj
    return V


@_jit
def dwt_features(X, dec_lo, dec_hi, level, order, out):
    """DWT features of every (window, channel) of ``X``, into ``out``.

    Parameters
    ----------
    X : float64 array (n_windows, n_samples, n_channels), C-contiguous
    dec_lo, dec_hi : float64 arrays (F,)
        Decomposition filters (``pywt.Wavelet.dec_lo`` and ``dec_hi``).
    level, order : int
        DWT levels, each of whose inputs must hold at least ``F - 1`` samples,
        and AR order ``p``; every band must hold more than ``2 p`` coefficients.
    out : float64 array (n_windows, level + 1, n_channels, p + 3)
        Receives ``mav, ssc, intercept, a_1 .. a_p`` per band (``cA<level>``,
        ``cD<level>`` .. ``cD1``) and channel.

    Notes
    -----
    The AR fit of a band ``u`` only needs its lag products ``R_d = sum_s u[s]
    u[s + d]`` (``d = 0 .. p``), its sum and its first and last ``p`` samples
    (see :func:`_solve_ar`), so each band is read three times from cache
    (sums of ``|u|`` and ``u``, slope sign changes, lag products) and never
    stored.
    """
    n_windows, n_samples, C = X.shape
    S = n_windows * C
    F = dec_lo.size
    pad = _pad(F)
    lo_taps, hi_taps = padded_filters(dec_lo, dec_hi)
    lanes = min(S, MAX_LANES)
    a, b, hi = _buffers(n_samples, lanes, F)
    q = order + 1
    acc = np.empty((4 + -(-q // 4) * 4, lanes))
    mav, count, total, shift = acc[0], acc[1], acc[2], acc[3]
    R = acc[4:]
    work = _solve_workspace(order, lanes)
    for s0 in range(0, S, MAX_LANES):
        nl = min(MAX_LANES, S - s0)
        _gather(X, s0, nl, a, pad)
        L = n_samples
        for i in range(level + 1):
            # Each band's features are taken as soon as it exists, in cache.
            if i < level:
                _extend(a, pad, L, nl, F)
                L = _dwt_level(a, pad, L, nl, F, lo_taps, hi_taps, b, hi)
                a, b = b, a
                band, c, off = level - i, hi, 0
            else:
                band, c, off = 0, a, pad
            end = off + L
            acc[:, :nl] = 0.0
            _abs_sums(c, off, end, nl, mav, total)
            _turns(c, off, end, nl, count)
            if band == 0:
                # The approximation band carries the DC offset: centre it (in
                # place, it is not needed afterwards) so that the lag products
                # do not cancel. Detail bands have zero mean.
                for lane in range(nl):
                    shift[lane] = total[lane] / L
                    total[lane] = 0.0
                for t in range(off, end):
                    for lane in range(nl):
                        c[t, lane] -= shift[lane]
                        total[lane] += c[t, lane]
            _lag_products(c, off, end, nl, order, R)
            beta = _solve_ar(R, total, shift, c, off, L, nl, order, work)
            for lane in range(nl):
                w, ch = _series(s0 + lane, C)
                out[w, band, ch, 0] = mav[lane] / L
                out[w, band, ch, 1] = count[lane] / (L - 2)
                for k in range(q):
                    out[w, band, ch, 2 + k] = beta[k, lane]


# --- time-domain features -------------------------------------------------------------


@_jit
def td_features(X, threshold, out):
    """Hudgins' MAV, WL, ZC and SSC of every (window, channel) of ``X``, into ``out``.

    ``out`` has shape ``(n_windows, n_channels, 4)``. With ``threshold > 0`` a
    zero crossing needs ``|x[i+1] - x[i]| >= threshold``, and a slope sign
    change needs that of at least one of its two differences.
    """
    n_windows, n, C = X.shape
    S = n_windows * C
    lanes = min(S, MAX_LANES)
    x = np.empty((n, lanes))
    acc = np.empty((5, lanes))
    mav, wl, zc, ssc, total = acc[0], acc[1], acc[2], acc[3], acc[4]
    gate = threshold > 0
    for s0 in range(0, S, MAX_LANES):
        nl = min(MAX_LANES, S - s0)
        _gather(X, s0, nl, x, 0)
        acc[:, :nl] = 0.0
        _abs_sums(x, 0, n, nl, mav, total)
        for t in range(n - 1):
            for lane in range(nl):
                cur, nxt = x[t, lane], x[t + 1, lane]
                step = abs(nxt - cur)
                wl[lane] += step
                cross = ((cur > 0) & (nxt < 0)) | ((cur < 0) & (nxt > 0))
                zc[lane] += cross & (not gate or step >= threshold)
        for t in range(1, n - 1):
            for lane in range(nl):
                prev, cur, nxt = x[t - 1, lane], x[t, lane], x[t + 1, lane]
                turn = ((cur > prev) & (nxt < cur)) | ((cur < prev) & (nxt > cur))
                big = not gate or abs(cur - prev) >= threshold or abs(nxt - cur) >= threshold
                ssc[lane] += turn & big
        for lane in range(nl):
            w, ch = _series(s0 + lane, C)
            out[w, ch, 0] = mav[lane] / n
            out[w, ch, 1] = wl[lane]
            out[w, ch, 2] = zc[lane]
            out[w, ch, 3] = ssc[lane]

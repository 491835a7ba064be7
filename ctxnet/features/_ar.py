"""Batched AR(p) fits by conditional least squares with an intercept.

For a series ``c`` of length ``L`` the model is the ordinary least-squares
regression of ``c[t]`` on ``[1, c[t-1], ..., c[t-p]]`` for ``t = p .. L-1``,
which is what ``statsmodels.tsa.ar_model.AutoReg(c, lags=p, trend="c")``
fits. Its normal equations only need a few moments of ``c``: the lag products
``R_d = sum_s c[s] c[s+d]`` (``d = 0 .. p``), the sum, and the first and last
``p`` samples, which correct the sums for the ``p`` rows the regression
leaves out at either end. :func:`lag_moments` computes those moments in
``p + 2`` passes over a time-major block; :func:`solve_ar` turns them into
coefficients for every series at once.
"""

from __future__ import annotations

import numpy as np

# Relative LDL^T pivots d_j / A_jj (the pivots of the Jacobi-scaled lag
# covariance) below this mark a (nearly) collinear design, e.g. an all-zero or
# constant band; such systems get the pseudo-inverse instead.
SINGULAR_PIVOT = 1e-10


def n_moments(order):
    """Number of moment rows :func:`lag_moments` writes for AR order ``order``."""
    return 3 * order + 2


def lag_moments(c, order, out):
    """Write the moments of each column of ``c`` that the AR fit needs.

    Parameters
    ----------
    c : ndarray of shape (L, n_series)
        Time-major block of series (rows may be strided).
    order : int
        AR order ``p``; ``L`` must exceed ``2 * p``.
    out : ndarray of shape (3 * p + 2, n_series)
        Receives ``R_0 .. R_p``, the sum, the first ``p`` and the last ``p``
        samples, in that order.
    """
    L, p = c.shape[0], order
    for d in range(p + 1):
        # einsum fuses the product and the sum: no temporary the size of c.
        np.einsum("tn,tn->n", c[: L - d], c[d:], out=out[d])
    # A BLAS matrix-vector product sums over time faster than .sum(axis=0).
    np.dot(np.ones(L), c, out=out[p + 1])
    out[p + 2 : 2 * p + 2] = c[:p]
    out[2 * p + 2 :] = c[L - p :]


def _lagged_sums(moments, order):
    """Cross products and sums of the lagged columns ``u_k = c[t-k]``, t = p .. L-1.

    Returns ``U`` of shape (n_pairs, ...) for the pairs ``k <= l`` in
    :func:`_pairs` order and ``s`` of shape (p + 1, ...).
    """
    p = order
    R, total = moments[: p + 1], moments[p + 1]
    head, tail = moments[p + 2 : 2 * p + 2], moments[2 * p + 2 :]
    # U[k, l] is R_(l-k) less the products that fall outside the regression
    # rows: s < p - l at the head, s >= L - l at the tail.
    pairs = _pairs(p)
    lags = [lag - k for k, lag in pairs]
    U = R[lags]
    for row, (k, lag) in enumerate(pairs):
        d = lag - k
        for i in range(p - lag):
            U[row] -= head[i] * head[i + d]
        for i in range(p - lag, p - d):
            U[row] -= tail[i] * tail[i + d]
    s = np.empty((p + 1,) + total.shape)
    for k in range(p + 1):
        s[k] = total - head[: p - k].sum(axis=0) - tail[p - k :].sum(axis=0)
    return U, s


def _pairs(order):
    """Index pairs ``(k, l)``, ``k <= l <= p``, of the symmetric cross products."""
    return [(k, lag) for k in range(order + 1) for lag in range(k, order + 1)]


def _ldl_solve(A, b):
    """Solve ``A x = b`` elementwise over arrays by an LDL^T factorisation.

    ``A(i, j)`` gives the array of entry ``(i, j)``, ``i <= j``; ``b`` is a list
    of arrays. Returns the solution list and a mask of the systems whose
    relative pivots ``d_j / A_jj`` fell below :data:`SINGULAR_PIVOT` (their
    solutions are meaningless). The relative pivots are those of the
    Jacobi-scaled matrix, so the test does not depend on the units.
    """
    q = len(b)
    Lf = [[None] * q for _ in range(q)]
    d = [None] * q
    ok = np.ones(np.shape(b[0]), dtype=bool)
    for j in range(q):
        ajj = A(j, j)
        dj = ajj - sum(Lf[j][k] ** 2 * d[k] for k in range(j))
        ok &= dj > SINGULAR_PIVOT * ajj
        d[j] = dj  # failed pivots give inf/NaN in their own systems only
        for i in range(j + 1, q):
            Lf[i][j] = (A(j, i) - sum(Lf[i][k] * Lf[j][k] * d[k] for k in range(j))) / d[j]
    y = [None] * q
    for i in range(q):  # L y = b
        y[i] = b[i] - sum(Lf[i][k] * y[k] for k in range(i))
    x = [None] * q
    for i in reversed(range(q)):  # D L^T x = y
        x[i] = y[i] / d[i] - sum(Lf[k][i] * x[k] for k in range(i + 1, q))
    return x, ~ok


def solve_ar(moments, length, order, shift=None):
    """AR coefficients ``[intercept, a_1, ..., a_p]`` of every series.

    Parameters
    ----------
    moments : ndarray of shape (3 * p + 2, ...)
        Output of :func:`lag_moments`, any trailing shape.
    length : int or ndarray broadcastable to the trailing shape
        Length ``L`` of the series.
    order : int
        AR order ``p``.
    shift : ndarray of the trailing shape, optional
        Offset that was subtracted from the series before the moments were
        taken (to keep the sums well conditioned); the intercept is mapped
        back to the original series.

    Returns
    -------
    ndarray of shape (p + 1, ...)

    Notes
    -----
    The intercept is eliminated by centring (the Schur complement of the
    normal equations), and the slopes come from an LDL^T factorisation of the
    lag covariance. Systems with collinear lags (a flat or all-zero band) have
    no unique solution; they get the minimum-norm least-squares solution
    through a pseudo-inverse, as statsmodels does, so the result is
    deterministic and nothing raises.
    """
    p = order
    U, s = _lagged_sums(moments, p)
    m = np.asarray(length, dtype=np.float64) - p
    mean = s / m
    index = {pair: row for row, pair in enumerate(_pairs(p))}

    def cov(k, lag):  # lag covariance about the mean over the regression rows
        return U[index[k, lag]] - s[k] * mean[lag]

    slopes, singular = _ldl_solve(
        lambda i, j: cov(i + 1, j + 1), [cov(0, k) for k in range(1, p + 1)]
    )
    intercept = mean[0] - sum(a * mk for a, mk in zip(slopes, mean[1:], strict=True))
    beta = np.stack(np.broadcast_arrays(intercept, *slopes))
    # Non-finite moments (from NaN input) fail the pivot test too; they stay NaN.
    singular &= np.isfinite(moments).all(axis=0)
    if singular.any():
        beta[:, singular] = _min_norm(U, s, m, singular, index)
    if shift is not None:
        beta[0] += shift * (1.0 - beta[1:].sum(axis=0))
    return beta


def _min_norm(U, s, m, rows, index):
    """Minimum-norm least-squares AR fits of the systems selected by ``rows``."""
    q = len(s)
    G = np.empty((int(rows.sum()), q, q))
    rhs = np.empty((G.shape[0], q, 1))
    G[:, 0, 0] = np.broadcast_to(m, rows.shape)[rows]
    rhs[:, 0, 0] = s[0][rows]
    for k in range(1, q):
        G[:, 0, k] = G[:, k, 0] = s[k][rows]
        rhs[:, k, 0] = U[index[0, k]][rows]
        for lag in range(k, q):
            G[:, k, lag] = G[:, lag, k] = U[index[k, lag]][rows]
    return (np.linalg.pinv(G, rcond=1e-12, hermitian=True) @ rhs)[..., 0].T

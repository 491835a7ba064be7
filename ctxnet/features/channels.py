"""Which electrodes each output column of a fitted feature extractor is computed from."""

from __future__ import annotations

import numpy as np

#: Windows probed by :func:`column_channels` (the first of ``X``): enough that a statistic
#: such as a zero-crossing count, which one window may leave unchanged, changes in some.
N_PROBE_WINDOWS = 8


def column_channels(extractor, X) -> np.ndarray:
    """``(n_channels, n_columns)`` booleans: column ``j`` of ``extractor.transform`` depends
    on channel ``c``.

    Found by probing, so any extractor works (the project's and a user's): channel ``c`` of
    the first :data:`N_PROBE_WINDOWS` windows of ``X`` is replaced by an unrelated signal of
    its scale, and every column whose value moves depends on it. A column computed from
    several channels depends on each; a constant column on none.

    Parameters
    ----------
    extractor : fitted transformer of windows ``(n, T, C)`` -> ``(n, F)``
    X : ndarray (n, T, C)
        Windows of the data the extractor is for (their scale sets the probe's).

    Returns
    -------
    ndarray of bool, shape (C, F)

    Examples
    --------
    >>> from ctxnet.features import TimeDomainFeatures
    >>> X = np.random.default_rng(0).standard_normal((8, 200, 2))
    >>> column_channels(TimeDomainFeatures().fit(X), X).astype(int)
    array([[1, 1, 1, 1, 0, 0, 0, 0],
           [0, 0, 0, 0, 1, 1, 1, 1]])
    """
    X = np.asarray(X, dtype=np.float64)[:N_PROBE_WINDOWS]
    if X.ndim != 3 or len(X) == 0:
        raise ValueError(f"column_channels needs windows (n, T, C), got shape {X.shape}")
    base = extractor.transform(X)
    rng = np.random.default_rng(0)
    depends = np.zeros((X.shape[2], base.shape[1]), dtype=bool)
    for c in range(X.shape[2]):
        probe = X.copy()
        scale = max(float(np.std(X[:, :, c])), 1e-6)
        probe[:, :, c] = 3.0 * scale * rng.standard_normal(X.shape[:2])
        moved = extractor.transform(probe)
        depends[c] = np.any(~np.isclose(moved, base, rtol=1e-9, atol=0.0), axis=0)
    return depends

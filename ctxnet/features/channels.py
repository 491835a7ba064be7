"""Which electrodes each output column of a fitted feature extractor is computed from."""

from __future__ import annotations

import numpy as np

#: Windows probed by :func:`column_channels` (the first of ``X``): enough that a statistic
#: such as a zero-crossing count, which one window may leave unchanged, changes in some.
N_PROBE_WINDOWS = 8


def column_channels(extractor, X) -> np.ndarray:
    """``(n_channels, n_columns)`` booleans: column ``j`` of ``extractor.transform`` depends
    on channel ``c``.

    Found by probing, so it needs no column names (the project's extractors and a user's):
    channel ``c`` of the first :data:`N_PROBE_WINDOWS` windows of ``X`` is replaced by
    Gaussian noise at three times the median electrode's standard deviation in ``X``, and
    every column whose value moves depends on it. A column computed from several channels
    depends on each; a constant column on none. A statistic that the probe leaves unchanged
    in all the probed windows (one that ignores such a signal) is missed.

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
    X = np.asarray(X)
    if X.ndim != 3 or len(X) == 0:
        raise ValueError(f"column_channels needs windows (n, T, C), got shape {X.shape}")
    # The probe's scale is the typical electrode's, so a dead channel is probed at a level
    # its thresholded statistics (zero crossings, slope sign changes) respond to.
    scale = max(float(np.median(np.std(X, axis=(0, 1)))), 1e-6)
    X = X[:N_PROBE_WINDOWS].astype(np.float64)
    base = extractor.transform(X)
    rng = np.random.default_rng(0)
    depends = np.zeros((X.shape[2], base.shape[1]), dtype=bool)
    for c in range(X.shape[2]):
        probe = X.copy()
        probe[:, :, c] = 3.0 * scale * rng.standard_normal(X.shape[:2])
        moved = extractor.transform(probe)
        depends[c] = np.any(~np.isclose(moved, base, rtol=1e-9, atol=0.0, equal_nan=True),
                            axis=0)
    return depends

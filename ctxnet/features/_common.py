"""Shared machinery of the feature extractors: input checks, chunking, the estimator base.

The features themselves are computed by the compiled kernels of
:mod:`._kernels`, one call per chunk of windows.
"""

from __future__ import annotations

import numbers
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from joblib import effective_n_jobs
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted

# Series (window x channel pairs) per kernel call: enough to make the call
# overhead negligible and to give threads (n_jobs) a few chunks each.
SERIES_PER_CHUNK = 4096


def check_windows(X, *, name="X", check_finite=True):
    """Validate a batch of windows and return it as float64.

    Parameters
    ----------
    X : array-like of shape (n_windows, n_samples, n_channels)
        Real-valued windows.
    name : str, default="X"
        Name of the argument, used in error messages.
    check_finite : bool, default=True
        Scan for NaN and infinity. ``transform`` skips the scan and checks
        its (much smaller) output instead, since every sample reaches a MAV.

    Returns
    -------
    X : ndarray of shape (n_windows, n_samples, n_channels), dtype float64

    Raises
    ------
    ValueError
        If ``X`` is not numeric, not 3-D, empty, or holds NaN or infinity.
    """
    try:
        X = np.asarray(X)
    except Exception as exc:  # ragged lists and the like
        raise ValueError(f"{name} must be a numeric array: {exc}") from exc
    if X.dtype.kind not in "biuf":
        raise ValueError(f"{name} must hold real numbers; got dtype {X.dtype}")
    if X.ndim != 3:
        hint = " (for one window use X[np.newaxis])" if X.ndim == 2 else ""
        raise ValueError(
            f"{name} must be 3-D (n_windows, n_samples, n_channels); "
            f"got ndim={X.ndim} with shape {X.shape}{hint}"
        )
    if min(X.shape) == 0:
        raise ValueError(
            f"{name} must have at least one window, sample and channel; got shape {X.shape}"
        )
    X = np.ascontiguousarray(X, dtype=np.float64)
    if check_finite:
        check_finite_windows(X, name)
    return X


def check_finite_windows(X, name="X"):
    """Raise a ValueError locating the first NaN or infinity in ``X``, if any."""
    if not np.isfinite(X).all():
        w, t, c = np.argwhere(~np.isfinite(X))[0]
        raise ValueError(
            f"{name} contains NaN or infinity (first at window {w}, sample {t}, channel {c})"
        )


def check_int(value, name, minimum):
    """Return ``value`` as int if it is an integer >= ``minimum``, else raise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


def check_n_jobs(n_jobs):
    """Raise unless ``n_jobs`` is None or a non-zero integer (joblib's convention)."""
    if n_jobs is not None and (
        isinstance(n_jobs, bool) or not isinstance(n_jobs, numbers.Integral) or n_jobs == 0
    ):
        raise ValueError(f"n_jobs must be None or a non-zero integer; got {n_jobs!r}")


def chunk_windows(n_channels):
    """Windows per kernel call (see :data:`SERIES_PER_CHUNK`)."""
    return max(1, SERIES_PER_CHUNK // n_channels)


def run_chunks(process, n_items, step, n_jobs):
    """Call ``process(start, stop)`` over chunks ``[start, stop)`` of ``n_items``.

    Chunk boundaries depend only on ``n_items`` and ``step``, never on
    ``n_jobs``, and each chunk writes a disjoint slice of the output; the
    kernels compute every series on its own anyway, so the result does not
    depend on threading. The kernels release the GIL, which is what lets
    threads help.
    """
    bounds = [(s, min(s + step, n_items)) for s in range(0, n_items, step)]
    workers = max(1, min(effective_n_jobs(n_jobs), len(bounds)))

    def work(part):
        for start, stop in part:
            process(start, stop)

    if workers == 1:
        work(bounds)
        return
    parts = [bounds[i::workers] for i in range(workers)]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for _ in pool.map(work, parts):
            pass


class WindowFeatures(TransformerMixin, BaseEstimator):
    """Common fit/transform plumbing for extractors over ``(n_windows, n_samples, n_channels)``.

    Subclasses implement ``_validate_params(n_samples)`` and ``_transform(X)``
    (X checked, C-contiguous float64); this base records ``n_channels_in_``
    and ``n_samples_in_`` and checks later inputs against them.
    """

    def fit(self, X, y=None):
        """Validate the parameters and record the window shape.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_samples, n_channels)
            Training windows; only their shape is used.
        y : ignored
            Present for API consistency.

        Returns
        -------
        self : object
            The fitted extractor.
        """
        self._fit(check_windows(X))
        return self

    def fit_transform(self, X, y=None):
        """Fit to ``X`` and return its features (see :meth:`transform`)."""
        X = check_windows(X, check_finite=False)
        self._fit(X)
        return self._checked_transform(X)

    def transform(self, X):
        """Compute the features of each window.

        Parameters
        ----------
        X : array-like of shape (n_windows, n_samples, n_channels)
            Windows with the shape seen in ``fit``.

        Returns
        -------
        ndarray of shape (n_windows, n_features_out), dtype float64
        """
        check_is_fitted(self, "n_channels_in_")
        X = check_windows(X, check_finite=False)
        for field, got, want in (
            ("n_samples", X.shape[1], self.n_samples_in_),
            ("n_channels", X.shape[2], self.n_channels_in_),
        ):
            if got != want:
                raise ValueError(
                    f"X has {field}={got}, but {type(self).__name__} was fitted with {field}={want}"
                )
        return self._checked_transform(X)

    def _fit(self, X):
        self._validate_params(X.shape[1])
        self.n_samples_in_ = X.shape[1]
        self.n_channels_in_ = X.shape[2]

    def _checked_transform(self, X):
        out = self._transform(X)
        # Every sample reaches some MAV, so a NaN or infinity in X shows up
        # here; scanning the small output instead of X saves a pass over X.
        if not np.isfinite(out).all():
            check_finite_windows(X)
            raise ValueError("X has values too large: the features overflow float64")
        return out

    def _channel_names(self, input_features):
        check_is_fitted(self, "n_channels_in_")
        if input_features is None:
            return [f"ch{i + 1}" for i in range(self.n_channels_in_)]
        names = [str(f) for f in input_features]
        if len(names) != self.n_channels_in_:
            raise ValueError(
                f"input_features must name the {self.n_channels_in_} channels; "
                f"got {len(names)} names"
            )
        return names

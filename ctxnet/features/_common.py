"""Shared machinery of the feature extractors: input checks, layout, chunking, SSC.

Internally every extractor works on *time-major* 2-D blocks of shape
``(n_samples, n_series)``, where one series is one (window, channel) pair
(window-major, channel-minor). Reductions then run over the first axis with
long contiguous rows, which is what makes numpy fast without any Python loop
per window or channel.
"""

from __future__ import annotations

import numbers
import threading
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import numpy as np
from joblib import effective_n_jobs
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import ThreadpoolController

# Series (window x channel columns) handled per chunk: large enough to amortise
# the per-call overhead of numpy, small enough for the work arrays to stay in L2.
COLUMNS_PER_CHUNK = 256


_BLAS = {"controller": None, "limiter": None, "depth": 0}
_BLAS_LOCK = threading.Lock()


@contextmanager
def single_threaded_blas():
    """Keep BLAS to one thread while the block lasts (the BLAS calls here are small).

    OpenBLAS splitting our many small matrix products over its own threads
    made a transform about 1.6x slower on a 2-core machine; chunks of windows
    are the unit of parallelism instead (``n_jobs``). The limit is
    process-wide, so nested and concurrent transforms share one, set by the
    first to enter and restored by the last to leave.
    """
    with _BLAS_LOCK:
        if _BLAS["depth"] == 0:
            if _BLAS["controller"] is None:  # inspecting the libraries is the slow part
                _BLAS["controller"] = ThreadpoolController()
            _BLAS["limiter"] = _BLAS["controller"].limit(limits=1, user_api="blas")
        _BLAS["depth"] += 1
    try:
        yield
    finally:
        with _BLAS_LOCK:
            _BLAS["depth"] -= 1
            if _BLAS["depth"] == 0:
                _BLAS["limiter"].restore_original_limits()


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
    """Windows per chunk, so that a chunk's work arrays stay in a core's L2 cache."""
    return max(1, COLUMNS_PER_CHUNK // n_channels)


def to_time_major(Xc, out):
    """Copy C-contiguous windows ``(w, n, C)`` into ``out``, viewed as ``(n, w * C)``."""
    w, n, C = Xc.shape
    # Moving whole channel rows as opaque items is faster than a 3-D transpose.
    item = np.dtype((np.void, C * Xc.itemsize))
    out.view(item).reshape(n, w)[...] = Xc.view(item).reshape(w, n).T


def ssc_count(x, out, work, threshold=0.0, absdiff=None):
    """Count slope sign changes along axis 0 of a time-major block.

    A sample ``x[i]`` (``0 < i < n - 1``) counts when it is a strict local
    extremum, i.e. ``(x[i] - x[i-1]) * (x[i+1] - x[i]) < 0``, and, for a
    positive ``threshold``, at least one of the two differences has
    ``|difference| >= threshold`` (Hudgins et al. 1993). With
    ``threshold=0`` this is the authors' SSC.

    Parameters
    ----------
    x : ndarray of shape (n, n_series)
    out : ndarray of shape (n_series,)
        Receives the counts.
    work : sequence of three bool ndarrays, each at least (n - 1, n_series)
        Scratch space, so that no temporary is allocated.
    threshold : float, default=0.0
    absdiff : ndarray of shape (n - 1, n_series), optional
        ``|x[1:] - x[:-1]|``; required when ``threshold > 0``.
    """
    n = x.shape[0]
    up, down, turn = (w[: n - 1] for w in work)
    # Comparisons give the signs of the differences without forming them.
    np.greater(x[1:], x[:-1], out=up)
    np.less(x[1:], x[:-1], out=down)
    np.logical_and(up[:-1], down[1:], out=turn[:-1])  # peaks
    np.logical_and(down[:-1], up[1:], out=down[:-1])  # troughs
    np.logical_or(turn[:-1], down[:-1], out=turn[:-1])
    if threshold > 0:
        np.greater_equal(absdiff, threshold, out=up)
        np.logical_or(up[:-1], up[1:], out=down[:-1])
        np.logical_and(turn[:-1], down[:-1], out=turn[:-1])
    out[...] = count_rows(turn[:-1])


def count_rows(mask):
    """Number of True values in each column of a 2-D bool array."""
    # A uint8 -> uint16 reduction is several times faster than summing bools.
    dtype = np.uint16 if mask.shape[0] < 2**16 else np.int64
    return mask.view(np.uint8).sum(axis=0, dtype=dtype)


def run_chunks(process, n_items, step, n_jobs):
    """Call ``process(state, start, stop)`` over chunks ``[start, stop)`` of ``n_items``.

    Chunk boundaries depend only on ``n_items`` and ``step``, never on
    ``n_jobs``, and each chunk writes a disjoint slice of the output, so the
    result does not depend on threading. Each thread has its own ``state``
    dict for its buffers. numpy and BLAS release the GIL in the heavy calls,
    which is what lets threads help.
    """
    bounds = [(s, min(s + step, n_items)) for s in range(0, n_items, step)]
    workers = max(1, min(effective_n_jobs(n_jobs), len(bounds)))

    def work(part):
        state = {}
        # Non-finite input is reported from the output; no warnings on the way.
        with np.errstate(all="ignore"):
            for start, stop in part:
                process(state, start, stop)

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
        with np.errstate(all="ignore"), single_threaded_blas():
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

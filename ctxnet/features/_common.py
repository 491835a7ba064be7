"""Shared machinery of the feature extractors: input checks, chunking, the estimator base.

The features themselves are computed by the compiled kernels of
:mod:`._kernels`, one call per chunk of windows.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from joblib import effective_n_jobs
from scipy import sparse
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted

from ctxnet.checks import is_integer, is_real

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
    TypeError
        If ``X`` is sparse, or an object array holding something that is not
        a number (as ``float()`` raises).
    ValueError
        If ``X`` is not numeric, not 3-D, empty, or holds NaN or infinity.
    """
    if sparse.issparse(X):
        # np.asarray would wrap it in a 0-d object array; say what is wrong instead.
        raise TypeError(
            f"Sparse input is not supported: {name} must be a dense array "
            "(n_windows, n_samples, n_channels); use X.toarray()"
        )
    try:
        X = np.asarray(X)
    except Exception as exc:  # ragged lists and the like
        raise ValueError(f"{name} must be a numeric array: {exc}") from exc
    if X.dtype == object:
        # Numbers held as objects (e.g. from mixed Python types) are numbers,
        # as in sklearn's check_array; anything else keeps float()'s error type.
        try:
            X = X.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{name} must hold real numbers: {exc}") from exc
    if X.dtype.kind == "c":
        raise ValueError(f"Complex data not supported: {name} must hold real numbers")
    if X.dtype.kind not in "biuf":
        raise ValueError(f"{name} must hold real numbers; got dtype {X.dtype}")
    if X.ndim != 3:
        hints = {
            1: " (Reshape your data: one single-channel window is X.reshape(1, -1, 1))",
            2: " (for one window use X[np.newaxis])",
        }
        hint = hints.get(X.ndim, "")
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
    if not is_integer(value) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


def check_number(value, name, *, positive=False):
    """Refuse anything but a finite real number >= 0 (> 0 with ``positive``), bools too."""
    if not is_real(value) or not np.isfinite(value) or value < 0 or (positive and value == 0):
        raise ValueError(f"{name} must be a finite number {'> 0' if positive else '>= 0'}; "
                         f"got {value!r}")


def check_min_samples(n_samples, minimum, owner):
    """Refuse windows shorter than ``minimum`` samples, naming the extractor."""
    if n_samples < minimum:
        raise ValueError(
            f"n_samples={n_samples} is too short: {owner} needs at least {minimum} samples")


def check_n_jobs(n_jobs):
    """Raise unless ``n_jobs`` is None or a non-zero integer (joblib's convention)."""
    if n_jobs is not None and (not is_integer(n_jobs) or n_jobs == 0):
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

    Subclasses implement ``_validate_params(n_samples)``, ``_transform(X)``
    (X checked, C-contiguous float64) and ``_stat_names()``, the statistics
    computed per channel, in column order; extractors whose columns come in
    groups that each repeat all channels (the DWT bands) also override
    ``_name_prefixes()``. This base records ``n_channels_in_`` and
    ``n_samples_in_``, checks later inputs against them, and names the
    output columns ``<prefix><channel>_<stat>``.

    The input is 3-D, which the scikit-learn tags declare (``two_d_array`` is
    False, ``three_d_array`` True); ``n_features_in_`` is the number of
    channels, the input features that ``get_feature_names_out`` names.
    """

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # Batches of windows, never a 2-D table (sklearn skips its 2-D checks).
        tags.input_tags.two_d_array = False
        tags.input_tags.three_d_array = True
        return tags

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
        # Channels are what input_features of get_feature_names_out names.
        self.n_features_in_ = X.shape[2]

    def _checked_transform(self, X):
        out = self._transform(X)
        # Every sample reaches some MAV, so a NaN or infinity in X shows up
        # here; scanning the small output instead of X saves a pass over X.
        if not np.isfinite(out).all():
            check_finite_windows(X)
            raise ValueError("X has values too large: the features overflow float64")
        return out

    def _stat_names(self):
        """Names of the statistics computed per channel, in column order."""
        raise NotImplementedError

    def _name_prefixes(self):
        """Prefixes of the column groups that each repeat all channels; one empty group here."""
        return [""]

    def get_feature_names_out(self, input_features=None):
        """Names of the output columns, such as ``ch1_mav`` or ``cA3_ch1_mav``.

        Parameters
        ----------
        input_features : sequence of str, optional
            Channel names to use instead of ``ch1 .. chC``.

        Returns
        -------
        ndarray of str, shape (n_features_out,)
            ``<prefix><channel>_<stat>`` for each prefix, then channel, then
            statistic: the column order of :meth:`transform`.

        Raises
        ------
        ValueError
            If ``input_features`` does not name ``n_channels_in_`` channels.
        """
        channels = self._channel_names(input_features)
        stats = self._stat_names()
        names = [
            f"{prefix}{ch}_{stat}"
            for prefix in self._name_prefixes()
            for ch in channels
            for stat in stats
        ]
        return np.asarray(names, dtype=object)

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

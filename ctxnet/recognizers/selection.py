"""Mutual-information feature selection, vectorised over features.

:func:`mutual_info_classif_fast` reproduces the numbers of
:func:`sklearn.feature_selection.mutual_info_classif` for continuous features (the
kNN estimator of Ross 2014) without a Python loop and a tree per feature: in one
dimension every neighbour query reduces to sorted columns, windows and searches.
:class:`MutualInfoSelector` keeps the best fraction of features by that score.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import digamma
from sklearn.base import BaseEstimator
from sklearn.feature_selection import SelectorMixin
from sklearn.preprocessing import scale
from sklearn.utils import check_random_state
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, check_X_y, validate_data

from ctxnet.checks import is_integer, is_real

__all__ = ["MutualInfoSelector", "mutual_info_classif_fast"]


def _radius_sorted(xc: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Distance to the k-th other same-class point, as sklearn's KDTree gives it.

    ``xc`` is (n_features, n_c). The k nearest others of a point in 1-D fill a window
    of k + 1 consecutive sorted values containing it, so the radius is the smallest
    window extent. KDTree returns ``sqrt(fl(d * d)) == |d|`` with ``d = fl(x_i - x_j)``,
    which the subtractions below reproduce bit for bit. Returns the sorted values (the
    queries, in any order, since only the mean over samples is used) and the radii.
    """
    n_c = xc.shape[1]
    s = np.sort(xc, axis=1)
    # Infinite padding turns windows that leave the class into infinite extents.
    pad = np.full((xc.shape[0], k), np.inf)
    p = np.concatenate([-pad, s, pad], axis=1)
    radius = np.full_like(s, np.inf)
    for a in range(k + 1):  # a neighbours on the left, k - a on the right
        left = s - p[:, k - a : k - a + n_c]
        right = p[:, 2 * k - a : 2 * k - a + n_c] - s
        np.minimum(radius, np.maximum(left, right), out=radius)
    return s, radius


def _radius_brute(xc: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The same radius for small classes, where sklearn switches to brute force.

    ``NearestNeighbors(algorithm="auto")`` uses brute force when ``k >= n_c // 2``,
    and its Euclidean ArgKmin computes ``(x_i**2 - 2 x_i x_j) + x_j**2`` (the GEMM
    trick) before the square root: a few ulps off ``|x_i - x_j|``, which moves the
    boundary of the later radius count, so that arithmetic is replicated exactly.
    """
    sq = xc * xc
    d2 = (sq[:, :, None] + -2.0 * (xc[:, :, None] * xc[:, None, :])) + sq[:, None, :]
    np.maximum(d2, 0.0, out=d2)
    # Position k among all n_c distances (self is exactly 0) = k-th other point.
    return xc, np.sqrt(np.partition(d2, k, axis=2)[:, :, k])


def _count_within(s: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Count, per feature and query, the values ``v`` of ``s`` with ``|fl(q - v)| <= r``.

    This is KDTree's ``query_radius(count_only=True)`` test (``fl(d*d) <= fl(r*r)``
    is equivalent to ``|d| <= r`` in binary floating point). ``s`` is (n_features, n)
    sorted along rows; ``q`` and ``r`` are (n_features, m). The counted values form a
    contiguous run, located by ``searchsorted`` on ``q -/+ r`` and then moved to the
    exact boundary of the predicate, since ``q + r`` rounds.
    """
    n_feat, n = s.shape
    lo = np.empty(q.shape, dtype=np.intp)
    hi = np.empty(q.shape, dtype=np.intp)
    below, above = q - r, q + r
    for j in range(n_feat):  # numpy has no batched searchsorted; rows are cheap
        # Sides chosen so a neighbour exactly at the (unshrunk) radius, whose key
        # often rounds onto it, already lands on the right side.
        lo[j] = np.searchsorted(s[j], below[j], side="right")
        hi[j] = np.searchsorted(s[j], above[j], side="left")
    # Sentinel columns: both predicates below are true at -inf, false at +inf.
    flat = np.pad(s, ((0, 0), (1, 1)), constant_values=(-np.inf, np.inf)).ravel()
    row = np.arange(n_feat)[:, None] * (n + 2)
    # lo: number of v with fl(q - v) > r; hi: number of v with fl(v - q) <= r. Each
    # is the last padded column where its (monotone) predicate holds.
    bounds = []
    for b, pred in ((lo, lambda v: q - v > r), (hi, lambda v: v - q <= r)):
        while True:
            idx = row + b
            inc = pred(flat[idx + 1])
            dec = ~pred(flat[idx])
            if not (inc.any() or dec.any()):
                break
            b = b + inc - dec
        bounds.append(b)
    return bounds[1] - bounds[0]


def mutual_info_classif_fast(X, y, n_neighbors: int = 3, random_state=None) -> np.ndarray:
    """Mutual information between each continuous feature and a class label.

    The numbers of ``sklearn.feature_selection.mutual_info_classif(X, y,
    discrete_features=False, n_neighbors=n_neighbors, copy=True,
    random_state=random_state)`` to floating-point rounding (sums in another order:
    differences up to about 1e-15, which could only swap two features whose scores tie
    to that precision), including its scaling of each feature by its std,
    its ``1e-10`` tie-breaking noise (drawn in the same order from the same
    generator) and its brute-force/KDTree boundary arithmetic, but vectorised.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_features)
        Continuous features; not modified.
    y : array-like of shape (n_samples,)
        Class labels. Samples of a class with a single sample are ignored.
    n_neighbors : int, default=3
        Number of neighbours of the estimator (capped at ``n_c - 1`` per class).
    random_state : int, RandomState instance or None, default=None
        Seeds the noise, as in scikit-learn.

    Returns
    -------
    mi : ndarray of shape (n_features,)
        Estimated mutual information in nats, clipped at 0.

    Raises
    ------
    ValueError
        If ``n_neighbors`` is not a positive integer, or no class has two samples.
    """
    if not is_integer(n_neighbors) or n_neighbors < 1:
        raise ValueError(f"n_neighbors must be an integer >= 1, got {n_neighbors!r}")
    check_classification_targets(y)
    X, y = check_X_y(X, y)
    # sklearn's exact sequence: ``X[:, mask]`` is an F-ordered copy, and the std and
    # mean reductions sum in a layout-dependent order, so mimic it to the last bit.
    X = X.astype(np.float64, copy=True)
    cols = np.ones(X.shape[1], dtype=bool)
    X[:, cols] = scale(X[:, cols], with_mean=False, copy=False)
    rng = check_random_state(random_state)
    means = np.maximum(1, np.mean(np.abs(X[:, cols]), axis=0))
    X[:, cols] += 1e-10 * means * rng.standard_normal(size=X.shape)
    X = np.ascontiguousarray(X.T)  # (n_features, n_samples): row-wise work from here on

    _, inverse, counts = np.unique(y, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    queries, radii, k_all, n_all = [], [], [], []
    for label in np.flatnonzero(counts > 1):
        xc = X[:, inverse == label]
        n_c = xc.shape[1]
        k = min(n_neighbors, n_c - 1)
        # sklearn's NearestNeighbors(algorithm="auto") rule for this fit.
        radius_fn = _radius_brute if k >= n_c // 2 else _radius_sorted
        q, r = radius_fn(xc, k)
        queries.append(q)
        radii.append(r)
        k_all.append(np.full(n_c, k))
        n_all.append(np.full(n_c, n_c))
    if not queries:
        raise ValueError(
            "mutual information needs a class with at least two samples; every class "
            "here has one sample"
        )

    n = int(np.sum(counts[counts > 1]))
    q = np.concatenate(queries, axis=1)
    # sklearn shrinks the radius by one ulp so that the k-th neighbour is excluded.
    r = np.nextafter(np.concatenate(radii, axis=1), 0)
    m = _count_within(np.sort(X[:, counts[inverse] > 1], axis=1), q, r)
    psi = digamma(np.arange(n + 1, dtype=np.float64))  # m in 1..n: a lookup table
    mi = (
        digamma(n)
        + np.mean(digamma(np.concatenate(k_all)))
        - np.mean(digamma(np.concatenate(n_all)))
        - np.mean(psi[m], axis=1)
    )
    return np.maximum(mi, 0.0)


class MutualInfoSelector(SelectorMixin, BaseEstimator):
    """Keep the features with the highest mutual information with the class.

    Parameters
    ----------
    ratio : float, default=0.5
        Fraction of features kept, in (0, 1]: ``ceil(ratio * n_features)`` of them
        (at least one). The product is rounded to 9 decimals first, so that e.g.
        ``0.7 * 10 = 7.000000000000001`` keeps 7, not 8.
    n_neighbors : int, default=3
        Neighbours of the kNN estimator, see :func:`mutual_info_classif_fast`.
    random_state : int, RandomState instance or None, default=0
        Seeds the tie-breaking noise of the estimator.

    Attributes
    ----------
    scores_ : ndarray of shape (n_features,)
        Mutual information of each feature with the class.
    n_features_in_ : int
        Number of features seen in :meth:`fit`.
    support_ : ndarray of shape (n_features,), dtype bool
        Kept features: the top scores, ties broken by the lower index.
    feature_names_in_ : ndarray of str, shape (n_features,)
        Column names of ``X`` in :meth:`fit`, where ``X`` had string column names.
    """

    def __init__(self, ratio: float = 0.5, n_neighbors: int = 3, random_state=0):
        self.ratio = ratio
        self.n_neighbors = n_neighbors
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # The scores are against the class: fit(X, None) must say so, not fail to unpack.
        tags.target_tags.required = True
        # transform only picks columns (SelectorMixin validates it with dtype=None).
        tags.transformer_tags.preserves_dtype = ["float64", "float32"]
        return tags

    def fit(self, X, y):
        """Score the features and choose the kept ones.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Continuous features.
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        self : MutualInfoSelector
            The fitted selector.

        Raises
        ------
        ValueError
            If ``ratio`` is not in (0, 1], ``y`` is None or not class labels, or
            ``X`` is not a finite 2-D array (see also :func:`mutual_info_classif_fast`).
        """
        ratio = self.ratio
        if not is_real(ratio) or not 0 < ratio <= 1:
            raise ValueError(f"ratio must be a number in (0, 1], got {ratio!r}")
        X, y = validate_data(self, X, y)
        self.scores_ = mutual_info_classif_fast(
            X, y, n_neighbors=self.n_neighbors, random_state=self.random_state
        )
        n_keep = max(1, math.ceil(round(ratio * self.n_features_in_, 9)))
        # Stable sort on -score: equal scores keep the lower feature index first.
        order = np.argsort(-self.scores_, kind="stable")
        self.support_ = np.zeros(self.n_features_in_, dtype=bool)
        self.support_[order[:n_keep]] = True
        return self

    def _get_support_mask(self) -> np.ndarray:
        check_is_fitted(self, "support_")
        return self.support_

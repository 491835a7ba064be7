"""scikit-learn's estimator checks on the feature extractors and the MI selector.

The extractors take batches of windows ``(n_windows, n_samples, n_channels)``
and declare it in their tags (``three_d_array``, not ``two_d_array``), so
sklearn's checks, which build 2-D tables, would skip them altogether. To still
run the checks, each extractor is checked through a thin adapter subclass
that turns a table ``(n_rows, n_columns)`` into windows (one window per row,
one channel per column) and hands everything else to the extractor unchanged:
parameters, cloning, validation, errors and output are the extractor's own.
"""

from __future__ import annotations

import inspect

import pytest

# expected_failed_checks and get_tags are the estimator-check API of sklearn >= 1.6.
pytest.importorskip("sklearn", minversion="1.6")

import numpy as np
from scipy import sparse
from sklearn.utils import get_tags
from sklearn.utils.estimator_checks import parametrize_with_checks

from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.recognizers.selection import MutualInfoSelector

# Samples per adapter window: above the minimum of the small DWT settings below
# (db2 at level 2 with ar_order=2 needs 12) and above the checks' column counts.
WINDOW_SAMPLES = 32


def as_windows(X):
    """Windows of a 2-D table: row ``i`` is window ``i``, column ``c`` channel ``c``.

    Channel ``c`` of window ``i`` reads row ``i`` cyclically from column ``c``,
    ``W[i, t, c] = X[i, (t + c) % n_columns]``, so every value of a row reaches
    every channel (a NaN anywhere in the row shows up), windows are not
    constant, and rows stay independent (subset and order invariance). Only
    indexing is used, so the dtype (object, complex, int) and read-only status
    reach the extractor as given. Anything that is not a 2-D table (1-D, 3-D,
    sparse) is passed through for the extractor to accept or reject.
    """
    if sparse.issparse(X):
        return X
    table = np.asarray(X)
    if table.ndim != 2:
        return X
    n_rows, n_columns = table.shape
    if n_columns == 0:
        windows = np.empty((n_rows, WINDOW_SAMPLES, 0), dtype=table.dtype)
    else:
        t, c = np.ogrid[:WINDOW_SAMPLES, :n_columns]
        windows = table[:, (t + c) % n_columns]
    # A read-only input (check_readonly_memmap_input) stays read-only.
    windows.flags.writeable = table.flags.writeable
    return windows.tolist() if isinstance(X, list) else windows


class _TableAdapter:
    """Turns 2-D tables into windows before the extractor's own methods."""

    def fit(self, X, y=None):
        return super().fit(as_windows(X), y)

    def fit_transform(self, X, y=None):
        return super().fit_transform(as_windows(X), y)

    def transform(self, X):
        return super().transform(as_windows(X))

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = True  # what the adapter adds
        return tags


class TableDWTFeatures(_TableAdapter, DWTFeatures):
    """:class:`DWTFeatures` on 2-D tables, for sklearn's checks."""


class TableTimeDomainFeatures(_TableAdapter, TimeDomainFeatures):
    """:class:`TimeDomainFeatures` on 2-D tables, for sklearn's checks."""


ADAPTED = {TableDWTFeatures: DWTFeatures, TableTimeDomainFeatures: TimeDomainFeatures}


# Small settings: short windows, few bands; the kernels are the same compiled ones.
ESTIMATORS = [
    TableDWTFeatures(wavelet="db2", level=2, ar_order=2),
    TableTimeDomainFeatures(threshold=0.05),
    MutualInfoSelector(ratio=0.5),
]


def expected_failed_checks(estimator):
    """Checks that cannot apply, each with the reason (the value)."""
    if isinstance(estimator, _TableAdapter):
        return {
            # sklearn matches its 2-D wording "X has 1 features, but ... is expecting 4
            # features"; the extractor names the axis at fault instead ("X has
            # n_channels=1, but ... was fitted with n_channels=4"), tested elsewhere.
            "check_n_features_in_after_fitting": "3-D extractor names n_channels, not features",
            # sklearn matches check_array's 2-D message "0 feature(s) (shape=(12, 0))";
            # the extractor gets 3-D windows and reports "at least one window, sample and
            # channel" with the 3-D shape (the 0-row case of this check passes).
            "check_estimators_empty_data_messages": "3-D extractor reports the 3-D shape",
        }
    return {}


# Strict (sklearn >= 1.8): a listed check that starts passing fails, so the list stays exact.
STRICT = (
    {"xfail_strict": True}
    if "xfail_strict" in inspect.signature(parametrize_with_checks).parameters
    else {}
)


@parametrize_with_checks(ESTIMATORS, expected_failed_checks=expected_failed_checks, **STRICT)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


@pytest.mark.parametrize("extractor", [DWTFeatures(), TimeDomainFeatures()])
def test_extractors_declare_3d_input(extractor):
    tags = get_tags(extractor).input_tags
    assert tags.three_d_array and not tags.two_d_array


@pytest.mark.parametrize("adapter", ESTIMATORS[:2], ids=lambda e: type(e).__name__)
def test_adapter_only_reshapes(adapter):
    """The adapter's output is the extractor's on the windows, bit for bit."""
    X = np.random.default_rng(0).standard_normal((9, 5))
    extractor = ADAPTED[type(adapter)](**adapter.get_params())
    windows = as_windows(X)
    assert windows.shape == (9, WINDOW_SAMPLES, 5)
    np.testing.assert_array_equal(adapter.fit_transform(X), extractor.fit_transform(windows))
    names = extractor.get_feature_names_out()
    np.testing.assert_array_equal(adapter.get_feature_names_out(), names)
    assert adapter.n_features_in_ == extractor.n_features_in_ == extractor.n_channels_in_ == 5


@pytest.mark.parametrize("cls", [DWTFeatures, TimeDomainFeatures])
def test_extractor_input_errors_follow_sklearn(cls):
    X = np.random.default_rng(1).standard_normal((4, 100, 3))
    with pytest.raises(TypeError, match="Sparse input is not supported"):
        cls().fit(sparse.csr_array(X[0]))
    with pytest.raises(ValueError, match="Complex data not supported"):
        cls().fit(X + 0j)
    with pytest.raises(ValueError, match="Reshape your data"):
        cls().fit(X[0, :, 0])
    np.testing.assert_array_equal(cls().fit_transform(X.astype(object)), cls().fit_transform(X))
    bad = X.astype(object)
    bad[0, 0, 0] = {"foo": "bar"}
    with pytest.raises(TypeError, match="X must hold real numbers: .*argument must be"):
        cls().fit(bad)

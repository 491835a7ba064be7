"""The fast mutual information equals scikit-learn's, and the selector keeps its top features."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.feature_selection import mutual_info_classif
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline

from ctxnet.recognizers import selection
from ctxnet.recognizers.selection import MutualInfoSelector, mutual_info_classif_fast

ATOL = 1e-9


def reference(X, y, n_neighbors=3, random_state=0):
    with warnings.catch_warnings():  # tiny label sets look like regression targets
        warnings.simplefilter("ignore", UserWarning)
        return mutual_info_classif(
            X,
            y,
            discrete_features=False,
            n_neighbors=n_neighbors,
            copy=True,
            random_state=random_state,
        )


def fast(X, y, n_neighbors=3, random_state=0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return mutual_info_classif_fast(X, y, n_neighbors=n_neighbors, random_state=random_state)


def assert_same(X, y, n_neighbors=3, random_state=0):
    expected = reference(X, y, n_neighbors, random_state)
    got = fast(X, y, n_neighbors, random_state)
    assert got.shape == (np.asarray(X).shape[1],)
    np.testing.assert_allclose(got, expected, rtol=0, atol=ATOL)


def make_data(seed, n, n_features, n_classes, kind):
    """Continuous, rounded (ties) or integer-valued (many repeats) features."""
    rng = np.random.default_rng(seed)
    y = rng.integers(0, n_classes, n)
    X = rng.standard_normal((n, n_features)) * rng.uniform(0.1, 10, n_features)
    X += 0.5 * y[:, None] * rng.uniform(0, 1, n_features) + rng.uniform(-50, 50, n_features)
    if kind == "rounded":
        X = np.round(X, 1)
    elif kind == "integers":
        X = rng.integers(0, 4, (n, n_features)).astype(float)
    return X, y


@settings(deadline=None, max_examples=30)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 80),
    n_features=st.integers(1, 8),
    n_classes=st.integers(1, 6),
    n_neighbors=st.integers(1, 6),
    kind=st.sampled_from(["continuous", "rounded", "integers"]),
    random_state=st.integers(0, 1000),
)
def test_matches_sklearn_property(seed, n, n_features, n_classes, n_neighbors, kind, random_state):
    X, y = make_data(seed, n, n_features, n_classes, kind)
    try:
        expected = reference(X, y, n_neighbors, random_state)
    except ValueError:  # every class has a single sample
        with pytest.raises(ValueError, match="at least two samples"):
            fast(X, y, n_neighbors, random_state)
        return
    np.testing.assert_allclose(fast(X, y, n_neighbors, random_state), expected, rtol=0, atol=ATOL)


@pytest.mark.parametrize(
    ("n", "n_features", "n_classes"), [(400, 24, 6), (200, 16, 3), (120, 5, 2), (60, 3, 9)]
)
@pytest.mark.parametrize("kind", ["continuous", "rounded", "integers"])
def test_matches_sklearn_shapes(n, n_features, n_classes, kind):
    X, y = make_data(n + n_features, n, n_features, n_classes, kind)
    assert_same(X, y)


@pytest.mark.parametrize("n_neighbors", [1, 2, 5, 10])
def test_matches_sklearn_other_neighbors(n_neighbors):
    X, y = make_data(7, 150, 6, 4, "rounded")
    assert_same(X, y, n_neighbors=n_neighbors)


def test_ties_repeats_and_constant_column():
    rng = np.random.default_rng(1)
    y = np.repeat([0, 1, 2], [30, 25, 20])
    X = np.column_stack(
        [
            np.full(75, 3.0),  # constant: std 0, only the noise separates values
            np.repeat([1.0, 2.0, 3.0], 25),  # three values, many exact ties
            np.where(y == 1, 5.0, 0.0),  # ties aligned with the classes
            np.round(rng.standard_normal(75), 0),
            np.zeros(75),
            1e6 + rng.integers(0, 2, 75),  # large offset, tiny spread
        ]
    )
    assert_same(X, y)
    assert_same(X, y, random_state=123)


@pytest.mark.parametrize(
    "sizes", [[1, 5, 6], [2, 2, 9], [1, 1, 2], [2, 3, 4, 5, 6, 7, 8], [1, 30], [2, 40]]
)
def test_tiny_classes(sizes):
    # Classes of up to 7 samples make sklearn switch to brute force neighbours.
    rng = np.random.default_rng(len(sizes))
    y = np.repeat(np.arange(len(sizes)), sizes)
    X = rng.standard_normal((y.size, 5)) * 2 + 40
    X[:, 1] = np.round(X[:, 1])
    assert_same(X, y)


def test_only_singleton_classes_raise():
    with pytest.raises(ValueError):
        reference(np.eye(3), [0, 1, 2])
    with pytest.raises(ValueError, match="at least two samples"):
        fast(np.eye(3), [0, 1, 2])


def test_input_layouts_labels_and_no_mutation():
    X, y = make_data(3, 90, 7, 3, "rounded")
    labels = np.array(["rest", "fist", "pinch"])[y]
    X_before = X.copy()
    expected = reference(X, labels)
    np.testing.assert_allclose(fast(X, labels), expected, rtol=0, atol=ATOL)
    np.testing.assert_array_equal(X, X_before)
    np.testing.assert_allclose(fast(np.asfortranarray(X), labels), expected, rtol=0, atol=ATOL)
    assert_same(X.astype(np.float32), y)
    assert_same(X.tolist(), y.tolist())


def test_random_state_instance_and_none_consume_like_sklearn():
    X, y = make_data(5, 70, 4, 3, "continuous")
    expected = reference(X, y, random_state=np.random.RandomState(9))
    got = fast(X, y, random_state=np.random.RandomState(9))
    np.testing.assert_allclose(got, expected, rtol=0, atol=ATOL)
    # None means numpy's global RandomState: both must draw the same noise from it.
    np.random.seed(4)  # noqa: NPY002 - the global generator is what is under test
    expected = reference(X, y, random_state=None)
    np.random.seed(4)  # noqa: NPY002
    np.testing.assert_allclose(fast(X, y, random_state=None), expected, rtol=0, atol=ATOL)


@pytest.mark.parametrize("bad", [0, -1, 2.5, True])
def test_bad_n_neighbors(bad):
    X, y = make_data(0, 20, 2, 2, "continuous")
    with pytest.raises(ValueError, match="n_neighbors"):
        mutual_info_classif_fast(X, y, n_neighbors=bad)


@pytest.mark.parametrize(("ratio", "n_features"), [(0.5, 24), (0.5, 7), (0.25, 10), (1.0, 6)])
def test_selector_keeps_top_by_sklearn_scores(ratio, n_features):
    X, y = make_data(11, 160, n_features, 4, "rounded")
    selector = MutualInfoSelector(ratio=ratio, random_state=3).fit(X, y)
    scores = reference(X, y, random_state=3)
    n_keep = int(np.ceil(ratio * n_features))
    expected = np.zeros(n_features, dtype=bool)
    expected[np.argsort(-scores, kind="stable")[:n_keep]] = True
    np.testing.assert_array_equal(selector.get_support(), expected)
    np.testing.assert_allclose(selector.scores_, scores, rtol=0, atol=ATOL)
    assert selector.transform(X).shape == (160, n_keep)
    np.testing.assert_array_equal(selector.transform(X), X[:, expected])


def test_selector_rounding_and_ties(monkeypatch):
    X, y = make_data(2, 50, 10, 2, "continuous")
    assert MutualInfoSelector(ratio=0.7).fit(X, y).get_support().sum() == 7  # not 8
    assert MutualInfoSelector(ratio=0.01).fit(X, y).get_support().sum() == 1
    # Equal scores: the lower feature index wins the tie.
    tied = np.array([0.1, 0.3, 0.1, 0.3, 0.0])
    monkeypatch.setattr(selection, "mutual_info_classif_fast", lambda X, y, **kw: tied)
    support = MutualInfoSelector(ratio=0.5).fit(X[:, :5], y).get_support()
    np.testing.assert_array_equal(support, [True, True, False, True, False])


def test_selector_clone_params_and_pipeline():
    selector = MutualInfoSelector(ratio=0.25, n_neighbors=4, random_state=7)
    assert selector.get_params() == {"ratio": 0.25, "n_neighbors": 4, "random_state": 7}
    twin = clone(selector)
    assert twin is not selector and twin.get_params() == selector.get_params()
    X, y = make_data(8, 120, 12, 3, "continuous")
    pipe = make_pipeline(MutualInfoSelector(ratio=0.5), LogisticRegression(max_iter=500))
    pipe.fit(X, y)
    assert pipe.predict(X).shape == (120,)
    assert pipe[0].get_support().sum() == 6
    assert clone(pipe).get_params()["mutualinfoselector__ratio"] == 0.5


@pytest.mark.parametrize("bad", [0, 0.0, -0.5, 1.5, "half", None, True])
def test_selector_bad_ratio(bad):
    X, y = make_data(0, 30, 4, 2, "continuous")
    with pytest.raises(ValueError, match="ratio"):
        MutualInfoSelector(ratio=bad).fit(X, y)

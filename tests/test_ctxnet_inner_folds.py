"""OCtx's selection folds of CtxNet: ``inner_folds``, or one per training repetition
(``inner_per_repetition``) where the fit's splits hold out whole repetitions."""

from __future__ import annotations

import numpy as np
import pytest

from ctxnet.data import SyntheticEMG
from ctxnet.features import TimeDomainFeatures
from tests.test_ctxnet_inputs import same_weights
from tests.test_ctxnet_training_data import composed_ctxnet, tiny


@pytest.fixture(scope="module")
def windows():
    w = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=2, seed=5).windows()
    return w.subset(w.y < 6)


def fit(windows, groups=None, **params):
    clf = tiny(features=TimeDomainFeatures()).set_params(**params)
    return clf.fit(windows.X, windows.y, groups=groups)


def test_one_fold_per_training_repetition_is_the_k_fold_of_that_many_folds(windows):
    """Three repetitions: three selection networks (each leaves one repetition out) join the
    final network, exactly the fit with inner_folds=3; the key alone asked for two."""
    groups = windows.repetition
    assert np.unique(groups).size == 3
    per_repetition = fit(windows, groups, inner_per_repetition=True)
    three = fit(windows, groups, inner_folds=3)
    two = fit(windows, groups)
    assert (per_repetition.inner_folds_, three.inner_folds_, two.inner_folds_) == (3, 3, 2)
    assert len(per_repetition.network_.members) == 1 + 3
    assert len(two.network_.members) == 1 + 2
    assert same_weights(per_repetition, three) and per_repetition.binding_ == three.binding_


def test_without_repetitions_the_inner_folds_are_as_given(windows):
    by_windows = fit(windows, inner_per_repetition=True)
    reference = fit(windows)
    assert by_windows.inner_folds_ == reference.inner_folds_ == 2
    assert same_weights(by_windows, reference) and by_windows.binding_ == reference.binding_


def test_a_bad_inner_per_repetition_is_refused_before_training(windows):
    clf = tiny(features=TimeDomainFeatures(), inner_per_repetition="yes")
    with pytest.raises(ValueError, match=r"model.inner_per_repetition='yes': use true"):
        clf.check_settings()
    with pytest.raises(ValueError, match=r"model.inner_per_repetition='yes'"):
        clf.fit(windows.X, windows.y, groups=windows.repetition)
    assert not hasattr(clf, "network_")


def test_the_key_reaches_the_network_from_the_config():
    node, clf = composed_ctxnet("ctxnet")
    assert node.inner_per_repetition is False and clf.inner_per_repetition is False


def test_a_repetition_lacking_a_class_shares_a_fold_so_every_fold_validates_every_class(
        windows):
    """Three repetitions, one without class 0: two folds (class 0 has two repetitions), as
    a k-fold of three folds would be refused for that class."""
    groups = windows.repetition
    kept = ~((windows.y == 0) & (groups == np.unique(groups)[-1]))
    lacking = windows.subset(kept)
    clf = fit(lacking, lacking.repetition, inner_per_repetition=True)
    assert clf.inner_folds_ == 2 and len(clf.network_.members) == 1 + 2
    reference = fit(lacking, lacking.repetition)
    assert same_weights(clf, reference)

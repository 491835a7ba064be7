"""What ranks CtxNet's candidate input sets (``input_criterion``, ctxnet.models.inputs)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from sklearn.base import clone

from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.models import CtxNetClassifier, selection
from ctxnet.models.network import batched_logits
from ctxnet.models.octx import fewest_training_repetitions, held_out_log_loss, inner_splits
from ctxnet.protocol.cells import choice_columns
from ctxnet.recognizers import as_structure
from tests.test_ctxnet_inputs import same_weights
from tests.test_ctxnet_training_data import STRUCTURE as STRUCTURE_FILE
from tests.test_ctxnet_training_data import tiny

STRUCTURE = as_structure(STRUCTURE_FILE)


@pytest.fixture(scope="module")
def windows():
    w = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2, seed=3).windows()
    return w.subset(w.y < 6)


def test_uniform_logits_lose_the_mean_log_size_of_the_sets_that_hold_the_class():
    y = np.array([0, 1, 2, 3, 4, 5, 5, 2])
    sets = STRUCTURE.class_sets()
    # every (object, set holding its class) pair counts once: uniform in a set of k: log k
    pairs = [math.log(len(s)) for label in y for s in sets if label in s]
    loss = held_out_log_loss(STRUCTURE, y, [(np.arange(8), torch.zeros(8, 6))])
    assert loss == pytest.approx(np.mean(pairs), rel=1e-6)
    # two folds: the mean of the folds' losses, each on its own validation objects
    sure = torch.full((8, 6), -30.0)
    sure[torch.arange(8), torch.as_tensor(y)] = 30.0
    folds = [(np.arange(4), torch.zeros(4, 6)), (np.arange(4, 8), sure[4:])]
    first = [math.log(len(s)) for label in y[:4] for s in sets if label in s]
    assert held_out_log_loss(STRUCTURE, y, folds) == pytest.approx(np.mean(first) / 2,
                                                                   rel=1e-6)


def test_sure_right_logits_lose_nothing_and_sure_wrong_ones_a_lot():
    y = np.array([0, 1, 2, 3, 4, 5])
    right = torch.full((6, 6), -30.0)
    right[torch.arange(6), torch.as_tensor(y)] = 30.0
    wrong = torch.roll(right, 1, dims=1)  # every object's mass on another class
    assert held_out_log_loss(STRUCTURE, y, [(np.arange(6), right)]) == pytest.approx(0, abs=1e-6)
    assert held_out_log_loss(STRUCTURE, y, [(np.arange(6), wrong)]) > 10


def test_nll_ranks_by_the_held_out_log_loss_and_trains_every_fold(windows, monkeypatch):
    seen = {}

    def spy(structure, y, held_out):  # "td" loses less, whatever the SqCov says
        name = "td" if seen else "dwt"
        seen[name] = [(len(val), tuple(logits.shape)) for val, logits in held_out]
        return {"dwt": 0.9, "td": 0.4}[name]

    monkeypatch.setattr(selection, "held_out_log_loss", spy)
    extractors = {"dwt": DWTFeatures(), "td": TimeDomainFeatures()}
    clf = tiny(features=extractors, input_criterion="nll").fit(windows.X, windows.y)
    choice = clf.input_choice_
    assert choice.name == "td" and choice.scores == {"dwt": -0.9, "td": -0.4}
    assert choice.stopped == ()  # no SqCov bound stops a candidate under nll
    for folds in seen.values():  # both inner folds of both candidates, all-class logits
        assert len(folds) == 2 and all(shape == (n, 6) for n, shape in folds)
    assert sum(n for n, _ in seen["td"]) == len(windows.y)  # k-fold: every window once
    alone = tiny(features=TimeDomainFeatures()).fit(windows.X, windows.y)
    assert clf.binding_ == alone.binding_ and same_weights(clf, alone)  # fits as if alone


def test_the_default_criterion_is_the_inner_sqcov(windows):
    assert CtxNetClassifier().input_criterion == "sqcov"
    extractors = {"dwt": DWTFeatures(), "td": TimeDomainFeatures()}
    by_sqcov = tiny(features=extractors).fit(windows.X, windows.y)
    assert by_sqcov.input_choice_.scores[by_sqcov.input_choice_.name] == by_sqcov.choice_.score


@pytest.mark.parametrize("params, message", [
    ({"features": {"td": TimeDomainFeatures()}, "input_criterion": "loss"},
     r"input_criterion must be one of \['sqcov', 'nll', 'auto'\], not 'loss'"),
    ({"features": TimeDomainFeatures(), "input_criterion": "nll"},
     r"input_criterion='nll' ranks candidate feature sets, but features is not a mapping"),
])
def test_a_bad_criterion_is_refused_by_the_estimator_and_by_the_jobs(params, message):
    from ctxnet.jobs.factory import check_network_methods

    with pytest.raises(ValueError, match=message):
        tiny(**params).check_settings()
    with pytest.raises(ValueError, match="networks.ctxnet: " + message):
        check_network_methods({"ctxnet": params}, ["octx"])


def test_auto_ranks_by_log_loss_where_an_inner_fold_trains_on_two_repetitions(windows):
    extractors = {"dwt": DWTFeatures(), "td": TimeDomainFeatures()}
    reps = np.arange(len(windows.y)) % 4  # four repetitions: each of 2 inner folds trains on 2
    many = np.arange(len(windows.y)) % 6  # six: each trains on three
    assert fewest_training_repetitions(windows.y, reps, 2, 0.2, 0) == 2
    assert fewest_training_repetitions(windows.y, many, 2, 0.2, 0) == 3
    assert fewest_training_repetitions(windows.y, reps, 1, 0.2, 0) == 3  # one split: 1 of 4 out
    assert fewest_training_repetitions(windows.y, None, 2, 0.2, 0) is None
    fits = {}
    for name, groups in (("reps", reps), ("many", many), ("windows", None)):
        fits[name] = {c: tiny(features=dict(extractors), input_criterion=c).fit(
            windows.X, windows.y, groups=groups) for c in ("auto", "nll", "sqcov")}
    for name, resolved in (("reps", "nll"), ("many", "sqcov"), ("windows", "sqcov")):
        auto, same = fits[name]["auto"], fits[name][resolved]
        assert auto.input_criterion_ == resolved == same.input_criterion_
        assert auto.input_choice_.scores == same.input_choice_.scores
        assert same_weights(auto, same)  # the very fit of the criterion it resolves to
    one = tiny(features=TimeDomainFeatures()).fit(windows.X, windows.y)
    assert one.input_criterion_ is None  # one input set, nothing to rank


def test_the_nll_score_is_the_log_loss_of_the_winners_own_selection_networks(windows, tmp_path):
    extractors = {"dwt": DWTFeatures(), "td": TimeDomainFeatures()}
    clf = tiny(features=extractors, input_criterion="nll").fit(windows.X, windows.y)
    choice = clf.input_choice_
    selection_networks = [m for m, head in zip(clf.network_.members, clf.member_heads_,
                                               strict=True) if head == "shared"]
    objects = clf.features_.transform(windows.X).astype(np.float32)
    splits = inner_splits(windows.y, 2, clf.val_fraction, 0)  # tiny: 2 inner folds, seed 0
    held_out = [(val, batched_logits(net, objects[val], masked=False)[:, 0, :])
                for net, (_, val) in zip(selection_networks, splits, strict=True)]
    assert choice.scores[choice.name] == pytest.approx(
        -held_out_log_loss(clf.structure_, windows.y, held_out), abs=1e-5)
    assert choice_columns(clf)["input_criterion"] == "nll"
    assert choice_columns(tiny(features=TimeDomainFeatures()).fit(
        windows.X, windows.y))["input_criterion"] == ""
    # the file holds the winner alone: it loads, and a clone of it refits as one extractor
    reloaded = CtxNetClassifier.load(clf.save(tmp_path / "nll.ckpt"))
    assert reloaded.input_criterion == "sqcov"
    assert np.array_equal(reloaded.box_proba(windows.X), clf.box_proba(windows.X))
    refit = clone(reloaded).fit(windows.X, windows.y)
    assert refit.input_choice_ is None and refit.input_criterion_ is None

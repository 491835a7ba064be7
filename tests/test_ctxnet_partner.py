"""A partner candidate (ctxnet.models.inputs: ``partner``): never chosen, its selection
networks join every final ensemble, and the other candidates fit as without it."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.models import CtxNetClassifier
from ctxnet.models.inputs import entered_candidates, feature_candidates
from ctxnet.models.network import batched_logits, remask
from tests.test_ctxnet_inputs import same_weights
from tests.test_ctxnet_training_data import composed_ctxnet, tiny


@pytest.fixture(scope="module")
def windows():
    w = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2, seed=3).windows()
    return w.subset(w.y < 6)


LINEAR = {"features": DWTFeatures(), "encoder_params": {"hidden": []}, "partner": True}


def contenders() -> dict:
    return {"dwt": DWTFeatures(), "td": TimeDomainFeatures()}


def test_a_partner_joins_every_ensemble_and_leaves_the_choice_and_its_fit(windows, tmp_path):
    without = tiny(features=contenders()).fit(windows.X, windows.y)
    with_partner = tiny(features={**contenders(), "linear": dict(LINEAR)}).fit(windows.X,
                                                                               windows.y)
    linear_alone = {"linear": {k: v for k, v in LINEAR.items() if k != "partner"}}
    alone = tiny(features=linear_alone).fit(windows.X, windows.y)
    choice = with_partner.input_choice_
    assert choice.name == without.input_choice_.name and "linear" not in choice.scores
    assert choice.scores == without.input_choice_.scores
    assert choice.joint == (choice.name, "linear") and choice.joined
    assert with_partner.binding_ == without.binding_
    n_won, n_partner = len(without.member_heads_), 2  # tiny: two inner folds
    assert with_partner.member_heads_ == [*without.member_heads_, *["shared"] * n_partner]
    width = without.input_shape_[0]
    assert with_partner.member_columns_ == ([(0, width)] * n_won + [
        (width, width + alone.input_shape_[0])] * n_partner)
    # the winner's members, then the partner's selection networks: those of a fit of the
    # linear network alone (every candidate starts from the same random state), re-masked
    masks = with_partner.network_.masks
    members = zip(alone.network_.members, alone.member_heads_, strict=True)
    selection = [remask(m, masks) for m, head in members if head == "shared"]
    objects = alone.features_.transform(windows.X).astype(np.float32)
    partner_sum = sum(torch.softmax(batched_logits(net, objects), dim=-1) for net in selection)
    expected = (without.box_proba(windows.X) * n_won + partner_sum.numpy()) / (n_won + n_partner)
    proba = with_partner.box_proba(windows.X)
    assert np.allclose(proba, expected, atol=1e-6)
    reloaded = CtxNetClassifier.load(with_partner.save(tmp_path / "partner.ckpt"))
    assert np.array_equal(reloaded.box_proba(windows.X), proba)


def test_a_partner_under_repetitions_leaves_a_window_cv_fit_unchanged(windows):
    partner = {**LINEAR, "validation": "repetitions"}
    without = tiny(features=contenders()).fit(windows.X, windows.y)
    with_partner = tiny(features={**contenders(), "linear": partner}).fit(windows.X, windows.y)
    assert with_partner.member_columns_ is None and not with_partner.input_choice_.joined
    assert same_weights(with_partner, without)


@pytest.mark.parametrize("features, params, message", [
    ({"dwt": DWTFeatures(), "linear": {**LINEAR, "partner": "yes"}}, {},
     r"features.linear.partner must be true or false, not 'yes'"),
    ({"linear": dict(LINEAR)}, {}, r"only partner\(s\) \['linear'\] are entered under windows"),
    ({"dwt": DWTFeatures(), "linear": dict(LINEAR)}, {"ensemble_inputs": "inner"},
     r"partner\(s\) \['linear'\] always join the ensemble"),
])
def test_bad_partners_are_refused_before_training(windows, features, params, message,
                                                  monkeypatch):
    from ctxnet.models import stages

    def no_training(*args, **kwargs):
        raise AssertionError("a network trained before the refusal")

    monkeypatch.setattr(stages, "train_network", no_training)
    with pytest.raises(ValueError, match=message):
        tiny(features=features, **params).fit(windows.X, windows.y)


def test_the_partner_option_adds_a_linear_partner_under_repetitions_only():
    """Session 35's M: ctxnet_auto_pattern_only with a linear network on dwt_td beside
    every repetition-wise ensemble; under window CV the candidates are the default's."""
    from ctxnet.models.encoders import build_encoder

    default, _ = composed_ctxnet("ctxnet_auto_pattern_only")
    node, clf = composed_ctxnet("ctxnet_auto_partner")
    assert {k for k in node if node[k] != default[k]} == {"features"}
    assert {k: node.features[k] for k in default.features} == dict(default.features)
    assert node.features.linear.features == default.features.dwt_td.features
    candidates = feature_candidates(clf.features)
    assert candidates["linear"].partner and candidates["linear"].encoder_params == {"hidden": []}
    assert list(entered_candidates(candidates, None)) == ["td_pattern"]
    assert list(entered_candidates(candidates, [0])) == ["dwt_td", "td", "linear"]
    encoder = build_encoder(clf.encoder, (32,), {**(clf.encoder_params or {}), "hidden": []})
    assert not any(isinstance(m, torch.nn.Linear) for m in encoder.modules())


def test_a_repetition_wise_partner_beside_the_losers_leaves_the_winners_members(windows):
    """With groups (the shipped option's only use) and ``ensemble_inputs=True``: the
    winner's members are those of the fit without the partner, weight for weight, then the
    loser's selection networks, then the partner's (one block of columns each)."""
    groups = windows.repetition
    params = {"ensemble_inputs": True}
    without = tiny(features=contenders(), **params).fit(windows.X, windows.y, groups=groups)
    partner = {**LINEAR, "validation": "repetitions"}
    with_partner = tiny(features={**contenders(), "linear": partner}, **params).fit(
        windows.X, windows.y, groups=groups)
    assert with_partner.input_choice_.joint == (*without.input_choice_.joint, "linear")
    n = len(without.member_heads_)
    assert with_partner.member_columns_[:n] == without.member_columns_
    first = with_partner.network_.members[:n]
    for ours, theirs in zip(first, without.network_.members, strict=True):
        a, b = ours.state_dict(), theirs.state_dict()
        assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    start = without.member_columns_[-1][1]
    assert all(c[0] == start for c in with_partner.member_columns_[n:])
    assert len(with_partner.member_columns_) > n


def test_the_jobs_refuse_a_partner_with_the_inner_joint_ensemble_before_any_data():
    from ctxnet.jobs.factory import check_network_methods

    network = {"features": {"dwt": DWTFeatures(), "linear": dict(LINEAR)},
               "ensemble_inputs": "inner"}
    with pytest.raises(ValueError, match=r"networks.ctxnet: features: partner\(s\) "
                                         r"\['linear'\] always join the ensemble"):
        check_network_methods({"ctxnet": network}, ["octx"])


def test_the_benchmarks_one_fold_timing_never_times_a_partner():
    from benchmarks.ctxnet import timed_params

    td = TimeDomainFeatures()
    params = timed_params({"features": {"linear": dict(LINEAR), "td": td}})
    assert params["features"] is td

"""A candidate input set with its own encoder arguments, and one that is never pruned
(ctxnet.models.inputs: ``encoder_params``, ``prune``)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from sklearn.base import clone
from torch import nn

from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures, TDPSDFeatures, TimeDomainFeatures
from ctxnet.models import CtxNetClassifier, selection
from tests.test_ctxnet_training_data import composed_ctxnet, tiny

LINEAR = {"hidden": []}


@pytest.fixture(scope="module")
def windows():
    w = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2, seed=3).windows()
    return w.subset(w.y < 6)


def linear_candidate(**more):
    return {"features": TimeDomainFeatures(), "encoder_params": dict(LINEAR), **more}


def n_linear_layers(network: nn.Module) -> int:
    return sum(isinstance(m, nn.Linear) for m in network.encoder.modules())


def members(clf: CtxNetClassifier) -> list[nn.Module]:
    """Every member's CtxNetwork (unwrapped from its input columns)."""
    nets = getattr(clf.network_, "members", [clf.network_])
    return [getattr(net, "network", net) for net in nets]


def test_a_candidate_with_its_own_encoder_fits_as_the_estimator_with_those_arguments(
        windows, tmp_path):
    chosen = tiny(features={"lin": linear_candidate()}).fit(windows.X, windows.y)
    alone = tiny(features=TimeDomainFeatures())
    alone.set_params(encoder_params={**alone.encoder_params, **LINEAR}).fit(windows.X, windows.y)
    first, second = chosen.network_.state_dict(), alone.network_.state_dict()
    assert first.keys() == second.keys() and all(torch.equal(first[k], second[k])
                                                 for k in first)
    assert chosen.encoder_params["hidden"] == [16] and chosen.binding_ == alone.binding_
    assert all(n_linear_layers(net) == 0 for net in members(chosen))  # heads on the features
    assert chosen.member_encoder_params_ == [LINEAR] * len(members(chosen))
    reloaded = CtxNetClassifier.load(chosen.save(tmp_path / "linear.ckpt"))
    assert np.array_equal(reloaded.box_proba(windows.X), chosen.box_proba(windows.X))
    # the file describes the winner's encoder: a clone of the loaded estimator fits it again
    assert reloaded.encoder_params["hidden"] == [] and reloaded.member_encoder_params_ is None
    refit = clone(reloaded).set_params(binding="optimised").fit(windows.X, windows.y)
    assert all(n_linear_layers(net) == 0 for net in members(refit))
    mlp = tiny(features={"td": TimeDomainFeatures()}).fit(windows.X, windows.y)
    assert mlp.member_encoder_params_ is None and all(n_linear_layers(net) > 0
                                                      for net in members(mlp))


def test_joined_members_keep_their_own_encoders_through_save_and_load(windows, tmp_path):
    clf = tiny(features={"dwt": DWTFeatures(), "lin": linear_candidate(prune=False)},
               ensemble_inputs=True).fit(windows.X, windows.y)
    params = clf.member_encoder_params_
    winner = clf.input_choice_.name
    n_lin = sum(p == LINEAR for p in params)
    assert len(params) == len(members(clf)) and n_lin == (2 if winner == "dwt"
                                                          else len(params) - 2)
    for net, extra in zip(members(clf), params, strict=True):
        assert (n_linear_layers(net) == 0) == (extra == LINEAR)
    reloaded = CtxNetClassifier.load(clf.save(tmp_path / "mixed.ckpt"))
    assert reloaded.member_encoder_params_ == params
    assert np.array_equal(reloaded.box_proba(windows.X), clf.box_proba(windows.X))


def test_a_linear_candidate_before_a_winning_mlp_leaves_the_mlp_as_if_alone(windows):
    first = {"features": TimeDomainFeatures(), "encoder_params": dict(LINEAR),
             "lr": 1e-6}  # so that it cannot win
    clf = tiny(features={"lin": first, "dwt": DWTFeatures()}).fit(windows.X, windows.y)
    alone = tiny(features=DWTFeatures()).fit(windows.X, windows.y)
    assert clf.input_choice_.name == "dwt" and clf.member_encoder_params_ is None
    first_w, second_w = clf.network_.state_dict(), alone.network_.state_dict()
    assert all(torch.equal(first_w[k], second_w[k]) for k in second_w)


@pytest.mark.parametrize("prune", [True, False])
def test_an_unpruned_candidate_is_never_told_a_score_to_beat(windows, monkeypatch, prune):
    told = []
    choose = selection.OCtxSelectionMixin._choose_binding

    def spy(self, *args, stop_below=None, **kw):
        told.append(stop_below)
        return choose(self, *args, stop_below=stop_below, **kw)

    monkeypatch.setattr(selection.OCtxSelectionMixin, "_choose_binding", spy)
    clf = tiny(features={"td": TimeDomainFeatures(), "lin": linear_candidate(prune=prune)})
    clf.fit(windows.X, windows.y)
    first = clf.input_choice_.scores["td"]
    assert told[:2] == [None, first if prune else None]  # then the winner's binding
    if not prune:
        assert "lin" not in clf.input_choice_.stopped


@pytest.mark.parametrize(("candidate", "message"), [
    ({"encoder_params": [64]}, r"features.lin.encoder_params must be a mapping"),
    ({"encoder_params": {"hiden": []}}, r"features.lin.encoder_params: encoder 'mlp' takes no "
                                        r"argument\(s\) \['hiden'\]; it takes \[.*'hidden'"),
    ({"prune": "no"}, r"features.lin.prune must be true or false, not 'no'"),
    ({"pretrained_encoder": "loso"}, r"features.lin: pretrained_encoder='loso' pretrains the "
                                     r"estimator's encoder"),
    ({"monitor": "val_f1"}, r"features.lin.monitor='val_f1': must be one of"),
])
def test_bad_candidate_encoder_settings_are_refused_before_training(windows, candidate,
                                                                    message):
    spec = {"features": TimeDomainFeatures(), "encoder_params": dict(LINEAR), **candidate}
    with pytest.raises(ValueError, match=message):
        tiny(features={"lin": spec}).fit(windows.X, windows.y)


def test_a_changed_encoder_cannot_take_the_estimators_pretrained_weights(windows):
    weights = tiny(features=TimeDomainFeatures()).fit(windows.X, windows.y)
    state = members(weights)[0].encoder.state_dict()
    with pytest.raises(ValueError, match=r"features.lin: its encoder_params \{'hidden': \[\]\} "
                                         r"change the encoder .* its own pretrained_encoder"):
        tiny(features={"lin": linear_candidate()}, pretrained_encoder=state).fit(windows.X,
                                                                                windows.y)


def test_the_jobs_refuse_an_unknown_encoder_argument_before_any_data_is_read():
    from ctxnet.jobs.factory import check_network_methods

    spec = {"features": TimeDomainFeatures(), "encoder_params": {"widths": [8]}}
    with pytest.raises(ValueError, match=r"networks.ctxnet: features.lin.encoder_params: "
                                         r"encoder 'mlp' takes no argument\(s\) \['widths'\]"):
        check_network_methods({"ctxnet": {"features": {"lin": spec}}}, ["octx"])


def test_the_linear_option_is_ctxnet_joint_with_an_unpruned_linear_candidate():
    node, clf = composed_ctxnet("ctxnet_linear")
    joint, _ = composed_ctxnet("ctxnet_joint")
    assert {k for k in node if node[k] != joint[k]} == {"features"}
    assert list(clf.features) == ["dwt_td", "td", "td_tdpsd", "linear"]
    linear = clf.features["linear"]
    assert linear["encoder_params"] == {"hidden": []} and linear["prune"] is False
    assert [type(part) for _, part in linear["features"].transformer_list] == [
        TimeDomainFeatures, TDPSDFeatures]


def test_the_estimators_own_encoder_arguments_are_checked_before_training(windows, monkeypatch):
    from functools import partial

    from ctxnet.jobs.factory import check_network_methods
    from ctxnet.models.encoders import MLPEncoder

    def td(**params):
        return tiny(features=TimeDomainFeatures()).set_params(**params)

    trained = []
    monkeypatch.setattr(selection.OCtxSelectionMixin, "_choose_binding",
                        lambda *a, **k: trained.append(1))
    with pytest.raises(ValueError, match=r"^encoder_params: encoder 'mlp' takes no "
                                         r"argument\(s\) \['hiden'\]; it takes \["):
        td(encoder_params={"hiden": [8]}).fit(windows.X, windows.y)
    with pytest.raises(ValueError, match=r"^encoder: encoder .* \['widths'\]"):
        td(encoder=partial(MLPEncoder, widths=[8]), encoder_params=None).fit(windows.X,
                                                                            windows.y)
    assert trained == []  # refused before any training
    with pytest.raises(ValueError, match=r"^networks.ctxnet: encoder_params: .*\['hiden'\]"):
        check_network_methods({"ctxnet": {"encoder_params": {"hiden": [8]}}}, ["octx"])
    check_network_methods({"ctxnet": {"encoder_params": {"hidden": [8]}}}, ["octx"])

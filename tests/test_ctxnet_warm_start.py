"""Shrink-and-perturb of pretrained encoder weights (``encoder_shrink``, ``encoder_perturb``):
what the loaded weights become, that a fit starts from them, and what is refused."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.jobs import RecognizerFactory
from ctxnet.jobs.factory import check_network_methods
from ctxnet.jobs.pretraining import LosoFactories
from ctxnet.models import CtxNetClassifier
from ctxnet.models.persistence import load_encoder_weights
from ctxnet.models.pretrain import loso_pretrain

NET = {"binding": "plain", "encoder_params": {"hidden": [16], "dropout": 0.0},
       "max_epochs": 0, "patience": None, "batch_size": 16}


@pytest.fixture(scope="module")
def part():
    windows = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2).windows()
    return DWTFeatures().fit_transform(windows.X), windows.y


def encoder_of(clf):
    return {k: v.clone() for k, v in clf.network_.encoder.state_dict().items()}


def test_loading_shrinks_the_parameters_towards_the_fresh_ones_and_keeps_the_buffers():
    torch.manual_seed(0)
    module = nn.Sequential(nn.Linear(3, 4), nn.BatchNorm1d(4))
    fresh = {k: v.clone() for k, v in module.state_dict().items()}
    state = {k: torch.randn_like(v) if v.is_floating_point() else v + 3
             for k, v in fresh.items()}
    load_encoder_weights(module, state, "mlp", shrink=0.5, perturb=0.1)
    loaded = module.state_dict()
    parameters = dict(module.named_parameters())
    for key in parameters:
        assert torch.allclose(loaded[key], 0.5 * state[key] + 0.1 * fresh[key])
    for key in set(loaded) - set(parameters):  # running statistics and their count
        assert torch.equal(loaded[key], state[key])
    load_encoder_weights(module, state, "mlp")  # 1 and 0: as they are
    assert all(torch.equal(module.state_dict()[k], v) for k, v in state.items())


def test_a_fit_starts_from_the_shrunk_and_perturbed_weights_and_repeats_them(part):
    """0 epochs: the encoder of the fit is exactly 0.5 x pretrained + 0.1 x the encoder that
    the same seed builds from random weights; the same seed gives the same weights."""
    X, y = part
    fresh = encoder_of(CtxNetClassifier(**NET, random_state=4).fit(X, y))
    pretrained = encoder_of(CtxNetClassifier(**NET, random_state=9).fit(X, y))
    fits = [CtxNetClassifier(**NET, pretrained_encoder=pretrained, encoder_shrink=0.5,
                             encoder_perturb=0.1, random_state=4).fit(X, y) for _ in range(2)]
    start = encoder_of(fits[0])
    weights = dict(fits[0].network_.encoder.named_parameters())
    for key in weights:
        assert torch.allclose(start[key], 0.5 * pretrained[key] + 0.1 * fresh[key])
    assert all(torch.equal(start[k], v) for k, v in encoder_of(fits[1]).items())
    # And a training moves on from there (the heads are trained too).
    trained = CtxNetClassifier(**{**NET, "max_epochs": 2}, pretrained_encoder=pretrained,
                               encoder_shrink=0.5, encoder_perturb=0.1, random_state=4).fit(X, y)
    assert any(not torch.equal(encoder_of(trained)[k], start[k]) for k in weights)
    assert np.isin(trained.predict(X[:5]), np.arange(6)).all()


@pytest.mark.parametrize("params, message", [
    ({"encoder_shrink": 0.5},
     r"^model: encoder_shrink=0.5, encoder_perturb=0.0 shrink and perturb pretrained encoder "
     r"weights, and none are loaded: give pretrained_encoder"),
    ({"encoder_perturb": 0.1}, r"^model: encoder_shrink=1.0, encoder_perturb=0.1"),
    ({"encoder_shrink": 0, "pretrained_encoder": {}},
     r"^model.encoder_shrink=0.0: must be in \(0, 1\] \(1: the pretrained weights as they are\)"),
    ({"encoder_perturb": -0.1, "pretrained_encoder": {}},
     r"^model.encoder_perturb=-0.1: must be finite and >= 0"),
])
def test_settings_that_would_do_nothing_or_cannot_work_are_refused(part, params, message):
    with pytest.raises(ValueError, match=message):
        CtxNetClassifier(**NET, **params).fit(*part)


def test_a_candidates_warm_start_needs_its_own_or_the_estimators_weights():
    td = TimeDomainFeatures()
    net = {"features": {"td": td, "td_sp": {"features": td, "encoder_shrink": 0.5}}}
    with pytest.raises(ValueError, match=r"^networks.ctxnet: features.td_sp: encoder_shrink="
                                         r"0.5, encoder_perturb=0.0 shrink and perturb"):
        check_network_methods({"ctxnet": net}, ["octx"])
    loso = {"features": {"td": td, "td_sp": {"features": td, "encoder_shrink": 0.5,
                                             "pretrained_encoder": "loso"}}}
    assert check_network_methods({"ctxnet": loso}, ["octx"], pretraining=True)
    # One input set: the jobs' LOSO pretraining gives the estimator its own weights.
    one = {"features": td, "encoder_shrink": 0.5}
    assert check_network_methods({"ctxnet": one}, ["octx"], pretraining=True)
    with pytest.raises(ValueError, match=r"^networks.ctxnet: model: encoder_shrink=0.5"):
        check_network_methods({"ctxnet": one}, ["octx"])


def test_a_saved_warm_started_fit_reloads_and_clones_without_its_warm_start(part, tmp_path):
    """The weights it shaped are in the file: the loaded estimator predicts the same, and a
    clone of it fits without pretrained weights (as train.py's saved model does)."""
    from sklearn.base import clone

    X, y = part
    pretrained = encoder_of(CtxNetClassifier(**NET, random_state=9).fit(X, y))
    clf = CtxNetClassifier(**{**NET, "max_epochs": 1}, pretrained_encoder=pretrained,
                           encoder_shrink=0.5, encoder_perturb=0.1).fit(X, y)
    loaded = CtxNetClassifier.load(clf.save(tmp_path / "model.ckpt"))
    assert (loaded.encoder_shrink, loaded.encoder_perturb) == (1.0, 0.0)
    np.testing.assert_array_equal(loaded.predict(X), clf.predict(X))
    assert clone(loaded).fit(X, y).predict(X[:3]).shape == (3,)


def test_the_pretraining_itself_starts_from_random_weights():
    """The warm start is the fine-tune's: pretraining ignores it (same encoder)."""
    windows = SyntheticEMG(n_subjects=2, n_trials=2, trial_seconds=2).windows()
    X = DWTFeatures().fit_transform(windows.X)
    params = {"encoder_params": {"hidden": [8]}, "max_epochs": 2}
    plain = loso_pretrain(X, windows.y, windows.subject, "A1", **params)
    warm = loso_pretrain(X, windows.y, windows.subject, "A1", **params, encoder_shrink=0.5,
                         encoder_perturb=0.1)
    assert all(torch.equal(v, warm.encoder_state[k]) for k, v in plain.encoder_state.items())


def test_the_loso_candidate_keeps_its_warm_start_settings():
    td = TimeDomainFeatures()
    net = {"encoder_params": {"hidden": [8]}, "max_epochs": 1, "patience": None,
           "features": {"td": td, "td_sp": {"features": td, "pretrained_encoder": "loso",
                                            "encoder_shrink": 0.5, "encoder_perturb": 0.1}}}
    made = LosoFactories(RecognizerFactory({"ctxnet": net}), {"max_epochs": 1, "patience": None},
                         SyntheticEMG(n_subjects=2, n_trials=2, trial_seconds=2), td,
                         verbose=False)("A1").networks["ctxnet"]
    candidate = made["features"]["td_sp"]
    assert (candidate["encoder_shrink"], candidate["encoder_perturb"]) == (0.5, 0.1)
    assert isinstance(candidate["pretrained_encoder"], dict)

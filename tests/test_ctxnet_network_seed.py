"""``network_seed``: another random stream for the networks' training alone, under the same
protocol seed (splits, folds, shuffling and draws unchanged)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import ctxnet.models.datamodule as datamodule
from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures
from ctxnet.jobs.factory import check_network_methods
from ctxnet.models import CtxNetClassifier
from ctxnet.models.training import network_stream
from tests.conftest import CONF

SPLIT = datamodule.stratified_split  # the real one, which the spy below calls


@pytest.fixture(scope="module")
def part():
    windows = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2).windows()
    return DWTFeatures().fit_transform(windows.X), windows.y


def fit(part, monkeypatch, **params):
    """A small RCtx fit (early stopping on a split), with the seeds of every split it made."""
    seeds = []

    def recording(y, fraction, seed, *args, **kwargs):
        seeds.append(int(seed))
        return SPLIT(y, fraction, seed, *args, **kwargs)

    monkeypatch.setattr(datamodule, "stratified_split", recording)
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    clf = CtxNetClassifier(structure=structure, binding="random", max_epochs=3, batch_size=16,
                           encoder_params={"hidden": [16], "dropout": 0.2}, random_state=3,
                           **params).fit(*part)
    return clf, seeds


def same_weights(first, second) -> bool:
    pairs = zip(first.network_.state_dict().values(), second.network_.state_dict().values(),
                strict=True)
    return all(torch.equal(a, b) for a, b in pairs)


def test_network_seed_moves_the_weights_only_and_none_is_the_protocol_seed(part, monkeypatch):
    default, default_splits = fit(part, monkeypatch)
    same, _ = fit(part, monkeypatch, network_seed=3)
    other, other_splits = fit(part, monkeypatch, network_seed=11)
    assert same_weights(default, same)
    assert not same_weights(default, other)
    # The protocol's part stays: the RCtx draw and every split's seed.
    assert other.binding_ == default.binding_
    assert default_splits and other_splits == default_splits
    again, _ = fit(part, monkeypatch, network_seed=11)  # and the same seed, the same weights
    assert same_weights(other, again)


@pytest.mark.parametrize("bad", [-1, 2**32, 1.5, True, "3"])
def test_a_bad_network_seed_is_refused_before_any_training(bad):
    with pytest.raises(ValueError, match=r"network_seed=.*integer seed"):
        CtxNetClassifier(network_seed=bad).check_settings()
    with pytest.raises(ValueError, match=r"networks\.ctxnet: network_seed="):
        check_network_methods({"ctxnet": {"network_seed": bad}}, ["octx"])


def test_network_stream_is_the_seed_given_or_the_protocol_seed():
    assert network_stream(7, None) == 7
    assert network_stream(7, np.int64(2)) == 2
    assert network_stream(7, 0) == 0

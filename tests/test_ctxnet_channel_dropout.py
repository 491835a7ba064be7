"""Electrodes dropped during training (``channel_dropout``) and the column-to-electrode map
it needs (:func:`ctxnet.features.column_channels`)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.pipeline import FeatureUnion

from ctxnet.features import (
    DWTFeatures,
    RawWindow,
    TDPSDFeatures,
    TimeDomainFeatures,
    column_channels,
)
from ctxnet.models.lightning import CtxNetModule
from ctxnet.models.network import build_network
from tests.test_ctxnet_inputs import same_weights
from tests.test_ctxnet_training_data import subject, tiny  # noqa: F401 (fixture)


class MixedFeatures(TransformerMixin, BaseEstimator):
    """Per channel the MAV, then one column of channels 0 and 1 together and a constant."""

    def fit(self, X, y=None):
        return self

    def transform(self, X):
        mav = np.abs(X).mean(axis=1)
        return np.column_stack([mav, mav[:, 0] * mav[:, 1], np.ones(len(X))])


def named_channels(extractor, n_channels: int) -> np.ndarray:
    """What the fitted extractor's column names say: column j is computed from channel c."""
    names = extractor.get_feature_names_out()
    return np.array([[f"ch{c + 1}_" in name for name in names] for c in range(n_channels)])


@pytest.mark.parametrize("extractor", [
    TimeDomainFeatures(), DWTFeatures(), TDPSDFeatures(),
    FeatureUnion([("dwt", DWTFeatures()), ("td", TimeDomainFeatures())]),
    FeatureUnion([("td", TimeDomainFeatures()), ("raw", RawWindow())])])
def test_every_column_depends_on_the_channel_its_name_gives(extractor):
    X = np.random.default_rng(3).standard_normal((10, 256, 5))
    assert np.array_equal(column_channels(extractor.fit(X), X), named_channels(extractor, 5))


def test_a_column_of_several_channels_depends_on_each_and_a_constant_on_none():
    X = np.random.default_rng(4).standard_normal((8, 100, 3))
    depends = column_channels(MixedFeatures(), X)
    assert depends.astype(int).tolist() == [[1, 0, 0, 1, 0], [0, 1, 0, 1, 0], [0, 0, 1, 0, 0]]
    with pytest.raises(ValueError, match=r"windows \(n, T, C\), got shape \(8, 300\)"):
        column_channels(MixedFeatures(), X.reshape(8, 300))


def module(shape, p, channels=None):
    encoder = "mlp" if len(shape) == 1 else "cnn1d"
    network = build_network(encoder, None, shape, "per_box", torch.ones(1, 6, dtype=torch.bool))
    return CtxNetModule(network, torch.ones(1), channel_dropout=p, channels=channels)


@settings(deadline=None, max_examples=25)
@given(st.integers(0, 2**31 - 1), st.floats(0.05, 0.95), st.integers(2, 6))
def test_dropped_electrodes_zero_exactly_their_columns(seed, p, n_channels):
    rng = np.random.default_rng(seed)
    owner = rng.integers(0, n_channels, size=3 * n_channels)
    channels = np.arange(n_channels)[:, None] == owner[None, :]
    x = torch.as_tensor(rng.standard_normal((64, owner.size)) + 5.0, dtype=torch.float32)
    torch.manual_seed(seed)
    out = module((owner.size,), p, channels)._drop_channels(x)
    zeroed = (out == 0).numpy()
    assert np.array_equal(out.numpy()[~zeroed], x.numpy()[~zeroed])
    for c in range(n_channels):  # a channel's columns go together
        cols = zeroed[:, owner == c]
        assert (cols.all(axis=1) | ~cols.any(axis=1)).all()


def test_windows_lose_whole_channels_at_about_the_rate_asked():
    torch.manual_seed(0)
    x = torch.randn(4000, 50, 4) + 3.0
    out = module((50, 4), 0.25)._drop_channels(x)
    with pytest.raises(ValueError, match="needs the channels of their columns"):
        module((12,), 0.25)
    dropped = (out == 0).all(dim=1)
    assert ((out == 0) == dropped[:, None, :]).all()
    assert abs(dropped.float().mean().item() - 0.25) < 0.02


def test_feature_columns_lose_whole_electrodes_at_about_the_rate_asked():
    """The column path (features with a channel map) drops each electrode with probability
    p, as the window path does; a column of two electrodes goes with either."""
    torch.manual_seed(0)
    owner = np.repeat(np.arange(4), 3)  # 4 electrodes, 3 columns each
    channels = np.arange(4)[:, None] == owner[None, :]
    channels = np.concatenate([channels, [[True], [True], [False], [False]]], axis=1)
    x = torch.randn(4000, channels.shape[1]) + 3.0
    out = module((channels.shape[1],), 0.25, channels)._drop_channels(x)
    dropped = (out[:, :12] == 0).reshape(4000, 4, 3).all(dim=2)
    assert abs(dropped.float().mean().item() - 0.25) < 0.02
    both = (out[:, 12] == 0).numpy()
    assert np.array_equal(both, (dropped[:, 0] | dropped[:, 1]).numpy())


def test_channel_dropout_is_seeded_and_off_at_prediction(subject, monkeypatch):  # noqa: F811
    calls = []
    original = CtxNetModule._drop_channels
    monkeypatch.setattr(CtxNetModule, "_drop_channels",
                        lambda self, x: calls.append(len(x)) or original(self, x))
    fit = tiny(features=TimeDomainFeatures(), channel_dropout=0.3).fit(subject.X, subject.y)
    again = tiny(features=TimeDomainFeatures(), channel_dropout=0.3).fit(subject.X, subject.y)
    plain = tiny(features=TimeDomainFeatures()).fit(subject.X, subject.y)
    assert calls and same_weights(fit, again) and not same_weights(fit, plain)
    calls.clear()
    first = fit.box_proba(subject.X)
    assert calls == [] and np.array_equal(first, fit.box_proba(subject.X))


def test_feature_vectors_given_as_x_are_refused_before_training(subject):  # noqa: F811
    features = TimeDomainFeatures().fit(subject.X).transform(subject.X)
    with pytest.raises(ValueError, match=r"^model.channel_dropout needs the electrode of every "
                                         r"input column: give CtxNet raw windows"):
        tiny(channel_dropout=0.2).fit(features, subject.y)
    with pytest.raises(ValueError, match=r"model.channel_dropout=1.0: must be in \[0, 1\)"):
        tiny(features=TimeDomainFeatures(), channel_dropout=1.0).fit(subject.X, subject.y)


def test_the_jobs_refuse_it_on_features_computed_outside_before_reading_data():
    from ctxnet.jobs.factory import check_network_methods

    with pytest.raises(ValueError, match=r"^networks.ctxnet: model.channel_dropout needs the "
                                         r"electrode of every input column"):
        check_network_methods({"ctxnet": {"channel_dropout": 0.2}}, ["octx"])
    inside = {"ctxnet": {"channel_dropout": 0.2, "features": TimeDomainFeatures()}}
    assert check_network_methods(inside, ["octx"])["ctxnet"].channel_dropout == 0.2


def test_a_dead_electrode_keeps_its_columns_thresholded_statistics_included():
    X = np.random.default_rng(5).standard_normal((12, 200, 3))
    X[:, :, 1] = 0.0  # no contact: its zero crossings and slope changes stay at 0
    extractor = TimeDomainFeatures(threshold=0.05).fit(X)
    assert np.array_equal(column_channels(extractor, X), named_channels(extractor, 3))


def test_a_candidates_channel_dropout_trains_and_its_wrong_kinds_are_refused(subject):  # noqa: F811
    candidate = {"features": TimeDomainFeatures(), "channel_dropout": 0.3}
    fit = tiny(features={"td": candidate}).fit(subject.X, subject.y)
    alone = tiny(features=TimeDomainFeatures(), channel_dropout=0.3).fit(subject.X, subject.y)
    assert same_weights(fit, alone)
    for key, value, must in (("smooth_val_loss", "false", "a bool"), ("max_epochs", 2.5, "an int")):
        with pytest.raises(ValueError, match=rf"^features.td.{key}={value!r}: must be {must}$"):
            tiny(features={"td": {**candidate, key: value}}).fit(subject.X, subject.y)


def test_loso_pretraining_leaves_the_electrodes_alone(subject):  # noqa: F811
    from ctxnet.models.pretrain import loso_pretrain

    subjects = np.where(np.arange(len(subject.y)) % 2 == 0, "A1", "A2")
    params = {"encoder_params": {"hidden": [8]}, "max_epochs": 2,
              "features": TimeDomainFeatures()}
    plain = loso_pretrain(subject.X, subject.y, subjects, "A1", **params)
    dropped = loso_pretrain(subject.X, subject.y, subjects, "A1", **params, channel_dropout=0.3)
    assert all(torch.equal(v, dropped.encoder_state[k]) for k, v in plain.encoder_state.items())

"""The channel-wise encoder: :mod:`ctxnet.models.channelwise` and ``model=ctxnet_channelwise``."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torch
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.pipeline import FeatureUnion

from ctxnet.features import DWTFeatures, TDPSDFeatures, TimeDomainFeatures, column_channels
from ctxnet.models import ChannelwiseEncoder, CtxNetClassifier
from ctxnet.models.channelwise import electrode_columns
from ctxnet.models.encoders import MLPEncoder, build_encoder
from tests.conftest import CONF
from tests.test_ctxnet_channel_dropout import MixedFeatures
from tests.test_ctxnet_training_data import composed_ctxnet, subject, tiny  # noqa: F401

TINY = {"channel_hidden": [4], "hidden": [16], "dropout": 0.0, "input_dropout": 0.0}


class SwappedFeatures(TransformerMixin, BaseEstimator):
    """MAV and RMS of every electrode, electrode-major, the two swapped from electrode 2 on."""

    def fit(self, X, y=None):
        self.n_channels_ = X.shape[2]
        return self

    def transform(self, X):
        mav, rms = np.abs(X).mean(axis=1), np.sqrt((X ** 2).mean(axis=1))
        pairs = [(mav[:, c], rms[:, c]) if c == 0 else (rms[:, c], mav[:, c])
                 for c in range(X.shape[2])]
        return np.column_stack([column for pair in pairs for column in pair])

    def get_feature_names_out(self, input_features=None):
        return np.array([name for c in range(self.n_channels_) for name in
                         ((f"ch{c + 1}_mav", f"ch{c + 1}_rms") if c == 0
                          else (f"ch{c + 1}_rms", f"ch{c + 1}_mav"))])


def tiny_channelwise(features=None):
    """The tests' tiny CtxNet with the channel-wise encoder on the time-domain set."""
    return tiny().set_params(encoder="channelwise", encoder_params=TINY,
                             features=TimeDomainFeatures() if features is None else features)


@settings(max_examples=60, deadline=None)
@given(n_electrodes=st.integers(1, 6), per_electrode=st.integers(1, 5), seed=st.integers(0, 99))
def test_each_electrodes_columns_are_gathered_in_their_order(n_electrodes, per_electrode, seed):
    rng = np.random.default_rng(seed)
    owner = rng.permutation(np.repeat(np.arange(n_electrodes), per_electrode))
    depends = np.arange(n_electrodes)[:, None] == owner[None, :]
    index = electrode_columns(depends, owner.size)
    assert index.shape == (n_electrodes, per_electrode)
    for c in range(n_electrodes):  # exactly electrode c's columns, ascending
        assert index[c].tolist() == np.flatnonzero(owner == c).tolist()


@pytest.mark.parametrize("extractor", [
    TimeDomainFeatures(), TDPSDFeatures(),
    FeatureUnion([("dwt", DWTFeatures()), ("td", TimeDomainFeatures())])])
def test_every_electrode_gets_the_same_statistics_in_the_same_order(extractor):
    X = np.random.default_rng(1).standard_normal((10, 256, 4))
    depends = column_channels(extractor.fit(X), X)
    index = electrode_columns(depends, depends.shape[1])
    names = extractor.get_feature_names_out()
    statistics = [[re.sub(r"ch\d+_", "", names[j]) for j in row] for row in index]
    assert all(row == statistics[0] for row in statistics)
    assert all(f"ch{c + 1}_" in names[j] for c, row in enumerate(index) for j in row)


def test_electrodes_share_the_per_electrode_weights():
    depends = np.arange(3)[:, None] == np.arange(12)[None, :] // 4
    encoder = build_encoder("channelwise", (12,), TINY, column_channels=depends).eval()
    x = torch.randn(5, 12)
    x[:, 8:12] = x[:, 0:4]  # electrode 3 reads what electrode 1 reads
    embedded = encoder.electrode(x[:, encoder.index])
    assert torch.equal(embedded[:, 0], embedded[:, 2])
    assert not torch.allclose(embedded[:, 0], embedded[:, 1])
    wider = build_encoder("channelwise", (24,), TINY,
                          column_channels=np.arange(6)[:, None] == np.arange(24)[None, :] // 4)
    count = [sum(p.numel() for p in e.electrode.parameters()) for e in (encoder, wider)]
    assert count[0] == count[1]  # the shared part does not grow with the electrodes
    assert encoder(x).shape == (5, 16)


def test_the_output_follows_the_map_not_the_column_positions():
    rng = np.random.default_rng(5)
    owner = rng.permutation(np.repeat(np.arange(3), 4))  # scattered, as dwt_td's columns are
    depends = np.arange(3)[:, None] == owner[None, :]
    torch.manual_seed(0)
    encoder = build_encoder("channelwise", (12,), TINY, column_channels=depends).eval()
    # The same columns elsewhere, each electrode's in their order, the map moved with them.
    elsewhere, order = rng.permutation(owner), np.empty(12, dtype=int)
    for c in range(3):
        order[elsewhere == c] = np.flatnonzero(owner == c)
    moved = build_encoder("channelwise", (12,), TINY, column_channels=depends[:, order]).eval()
    moved.load_state_dict(encoder.state_dict())
    x = torch.randn(6, 12)
    assert torch.allclose(moved(x[:, order]), encoder(x), atol=1e-6)
    contiguous = build_encoder("channelwise", (12,), TINY,
                               column_channels=np.sort(owner)[None, :] == np.arange(3)[:, None])
    contiguous.load_state_dict(encoder.state_dict())
    assert not torch.allclose(contiguous.eval()(x), encoder(x), atol=1e-3)


def test_columns_it_cannot_group_are_refused():
    with pytest.raises(ValueError, match="give CtxNet raw windows"):
        build_encoder("channelwise", (8,), TINY)
    mixed = column_channels(MixedFeatures(), np.random.default_rng(0).standard_normal((8, 50, 3)))
    with pytest.raises(ValueError, match=r"column\(s\) \[3\] are computed from several"):
        electrode_columns(mixed, 5)
    with pytest.raises(ValueError, match=r"column\(s\) \[3\] do not change with any electrode"):
        electrode_columns(mixed[:, [0, 1, 2, 4]], 4)
    uneven = np.array([[1, 1, 0], [0, 0, 1]], dtype=bool)
    with pytest.raises(ValueError, match=r"have \[2, 1\] feature columns each"):
        electrode_columns(uneven, 3)
    with pytest.raises(ValueError, match="does not map the 4 input columns"):
        electrode_columns(uneven, 4)


def test_unusable_inputs_are_refused_before_any_training(subject, monkeypatch):  # noqa: F811
    import ctxnet.models.stages as stages

    monkeypatch.setattr(stages, "train_network", lambda *a, **k: pytest.fail("trained"))
    vectors = TimeDomainFeatures().fit_transform(subject.X)
    with pytest.raises(ValueError, match="^encoder channelwise groups feature columns"):
        tiny_channelwise().set_params(features=None).fit(vectors, subject.y)
    candidates = {"td": TimeDomainFeatures(), "mixed": MixedFeatures()}  # the 2nd one refused
    with pytest.raises(ValueError, match=r"^model\.features\.mixed: encoder channelwise: feature "
                       r"column\(s\) \[\d+\] are computed from several electrodes"):
        tiny_channelwise(candidates).fit(subject.X, subject.y)
    with pytest.raises(ValueError, match=r"^model\.features: encoder channelwise: the columns of "
                       "electrode 2 are not electrode 1's statistics in the same order"):
        tiny_channelwise(SwappedFeatures()).fit(subject.X, subject.y)


def test_a_channelwise_fit_trains_predicts_and_reloads_identically(subject, tmp_path):  # noqa: F811
    clf = tiny_channelwise().fit(subject.X, subject.y)
    C = subject.X.shape[2]
    assert clf.input_shape_ == (4 * C,)
    assert np.array_equal(clf.column_channels_,
                          column_channels(TimeDomainFeatures().fit(subject.X), subject.X))
    for member in clf.network_.members:
        assert member.encoder.index.tolist() == [[4 * c + k for k in range(4)] for c in range(C)]
    proba = clf.box_proba(subject.X)
    reloaded = CtxNetClassifier.load(clf.save(tmp_path / "channelwise.ckpt"))
    assert np.array_equal(reloaded.column_channels_, clf.column_channels_)
    assert np.array_equal(reloaded.box_proba(subject.X), proba)
    again = tiny_channelwise().fit(subject.X, subject.y)
    assert np.array_equal(again.box_proba(subject.X), proba)  # same seed, same network


def test_candidates_joined_in_one_ensemble_keep_their_maps_through_a_reload(
        subject, tmp_path):  # noqa: F811
    dwt_td = FeatureUnion([("dwt", DWTFeatures()), ("td", TimeDomainFeatures())])
    clf = tiny_channelwise({"dwt_td": dwt_td, "td": TimeDomainFeatures()}).set_params(
        ensemble_inputs=True).fit(subject.X, subject.y)
    assert clf.member_columns_ is not None and len(clf.member_columns_) > 1
    parts = [clf.input_choice_.name, *(n for n in ("dwt_td", "td") if n != clf.input_choice_.name)]
    extractors = {"dwt_td": dwt_td, "td": TimeDomainFeatures()}
    expected = np.hstack([column_channels(clone(extractors[n]).fit(subject.X), subject.X)
                          for n in parts])
    assert np.array_equal(clf.column_channels_, expected)
    for member, (start, stop) in zip(clf.network_.members, clf.member_columns_, strict=True):
        index = member.network.encoder.index.numpy()
        assert np.array_equal(index, electrode_columns(expected[:, start:stop], stop - start))
    proba = clf.box_proba(subject.X)
    reloaded = CtxNetClassifier.load(clf.save(tmp_path / "joint.ckpt"))
    assert np.array_equal(reloaded.box_proba(subject.X), proba)


def test_loso_pretraining_is_refused_with_the_channelwise_encoder():
    from ctxnet.jobs.pretraining import check_pretrainable

    with pytest.raises(ValueError, match="needs the electrode of every column; use pretrain=none"):
        check_pretrainable({"model": {"encoder": "channelwise"}}, group="", candidates_too=False)


def test_the_channelwise_option_is_ctxnet_auto_with_the_channelwise_encoder():
    auto, auto_clf = composed_ctxnet("ctxnet_auto")
    node, clf = composed_ctxnet("ctxnet_channelwise")
    assert node == auto  # the encoder is the global group's
    assert clf.encoder.func is ChannelwiseEncoder and auto_clf.encoder.func is MLPEncoder
    assert clf.get_params(deep=False).keys() == auto_clf.get_params(deep=False).keys()
    differ = {k for k, v in clf.get_params(deep=False).items()
              if repr(v) != repr(auto_clf.get_params(deep=False)[k])}
    assert differ == {"encoder"}


def test_the_channelwise_config_keeps_the_mlp_configs_values_across_electrodes():
    def values(name):
        node = yaml.safe_load((CONF / "encoder" / f"{name}.yaml").read_text())
        return {k: v for k, v in node.items() if not k.startswith("_")}

    channelwise, mlp = values("channelwise"), values("mlp")
    assert channelwise.pop("channel_hidden") == [32]
    assert channelwise == {k: mlp[k] for k in ("hidden", "dropout", "input_dropout")}

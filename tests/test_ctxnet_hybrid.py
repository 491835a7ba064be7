"""The learned raw-window branch beside the features: :class:`ctxnet.features.RawWindow`,
:class:`ctxnet.models.hybrid.HybridEncoder` and ``model=ctxnet_hybrid``."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
import torch
import yaml
from sklearn.pipeline import FeatureUnion

from ctxnet.features import RawWindow, TimeDomainFeatures, column_channels
from ctxnet.models import CtxNetClassifier
from ctxnet.models.encoders import (
    CNN1DEncoder,
    MLPEncoder,
    build_encoder,
    merged_encoder_params,
)
from ctxnet.models.hybrid import HybridEncoder
from tests.conftest import CONF
from tests.test_ctxnet_channel_dropout import named_channels
from tests.test_ctxnet_training_data import composed_ctxnet, subject, tiny  # noqa: F401

HYBRID = {"features": {"hidden": [16], "dropout": 0.0, "input_dropout": 0.0},
          "window": {"channels": [4, 8], "out_dim": 8, "dropout": 0.0}}


def with_raw(extractor):
    return FeatureUnion([("features", extractor), ("raw", RawWindow())])


def tiny_hybrid(**encoder_params):
    """The tests' tiny CtxNet with the hybrid encoder on the time-domain set and the window."""
    return tiny().set_params(encoder="hybrid", encoder_params={**HYBRID, **encoder_params},
                             features=with_raw(TimeDomainFeatures()))


def test_the_raw_window_is_every_sample_time_major_less_its_channel_mean():
    X = np.arange(24.0).reshape(2, 4, 3) + 50.0  # a DC offset: every sample positive
    raw = RawWindow().fit(X)
    # Window 1 holds 62..73: channel c at 62 + c + 3 t (t = 0..3), mean 62 + c + 4.5.
    assert raw.transform(X)[1].tolist() == [-4.5] * 3 + [-1.5] * 3 + [1.5] * 3 + [4.5] * 3
    assert raw.get_feature_names_out()[:4].tolist() == ["t1_ch1_x", "t1_ch2_x", "t1_ch3_x",
                                                         "t2_ch1_x"]
    out = raw.transform(X)
    out[0, 0] = -1.0  # a copy: the windows are not changed through it
    assert X[0, 0, 0] == 50.0


def test_no_sample_column_is_log_scaled_even_with_a_dc_offset():
    from ctxnet.models.datamodule import Standardizer

    X = 100.0 + np.random.default_rng(2).lognormal(size=(40, 20, 2))  # positive, skewed
    union = with_raw(TimeDomainFeatures()).fit(X)
    floor = Standardizer.fit(union.transform(X), log_scale=True).log_floor
    assert floor[:8].any() and not floor[8:].any()  # the MAV may be logged, no sample is


def test_each_raw_column_depends_on_its_own_electrode_beside_the_features():
    X = np.random.default_rng(0).standard_normal((8, 50, 3))
    union = with_raw(TimeDomainFeatures()).fit(X)
    assert union.transform(X).shape == (8, 12 + 150)
    assert np.array_equal(column_channels(union, X), named_channels(union, 3))


def test_the_hybrid_encoder_reads_the_features_with_the_mlp_and_the_window_with_the_cnn():
    torch.manual_seed(0)
    window = torch.randn(5, 30, 2)
    features = torch.randn(5, 7)
    encoder = build_encoder("hybrid", (7 + 60,), HYBRID, window_shape=(30, 2)).eval()
    assert isinstance(encoder.features, MLPEncoder) and isinstance(encoder.window, CNN1DEncoder)
    out = encoder(torch.cat([features, window.reshape(5, 60)], dim=1))
    assert out.shape == (5, encoder.out_dim) and encoder.out_dim == 16 + 8
    expected = torch.cat([encoder.features(features), encoder.window(window)], dim=1)
    assert torch.equal(out, expected)


def test_the_hybrid_encoder_refuses_inputs_without_features_or_without_the_window():
    with pytest.raises(ValueError, match=r"60 input columns hold no features before a "
                                         r"\(30, 2\) window's samples; put .*RawWindow last"):
        HybridEncoder((60,), (30, 2))
    with pytest.raises(ValueError, match="needs raw windows as X"):
        HybridEncoder((60,), (60,))
    X, y = np.random.default_rng(1).standard_normal((8, 30, 2)), np.arange(8) % 2
    calls = []
    counted = type("Counted", (TimeDomainFeatures,), {
        "fit": lambda self, X, y=None: calls.append(1) or TimeDomainFeatures.fit(self, X)})
    # A second candidate without the window is refused before the first one trains.
    with pytest.raises(ValueError, match=r"^model.encoder hybrid takes the last columns as the "
                                         r"raw window, but model.features.td does not end"):
        tiny_hybrid().set_params(features={"both": with_raw(counted()),
                                           "td": counted()}).fit(X, y)
    assert calls == []
    with pytest.raises(ValueError, match=r"^model.encoder hybrid takes .* but model.features "
                                         r"does not end with it"):
        tiny_hybrid().set_params(features=FeatureUnion([("raw", RawWindow()),
                                                         ("td", TimeDomainFeatures())])).fit(X, y)
    with pytest.raises(ValueError, match=r"takes no argument\(s\) \['window_shape'\]"):
        tiny_hybrid(window_shape=[30, 2]).fit(np.zeros((8, 30, 2)), np.arange(8) % 2)


def test_the_arguments_of_each_part_are_checked_before_training():
    from ctxnet.models.encoders import check_encoder

    with pytest.raises(ValueError, match=r"^encoder_params.window: encoder 'cnn1d' takes no "
                                         r"argument\(s\) \['hiden'\]"):
        check_encoder("hybrid", {"window": {"hiden": 3}})
    node = partial(HybridEncoder, features={"hidden": [8]}, window={"hiden": 3})
    with pytest.raises(ValueError, match=r"^encoder.window: encoder 'cnn1d' takes no "):
        check_encoder(node, None)  # a config's keys (encoder.window.hiden=3)
    with pytest.raises(ValueError, match=r"^encoder_params.features must be a mapping of 'mlp' "
                                         r"arguments, not 3"):
        check_encoder("hybrid", {"features": 3})
    check_encoder("hybrid", HYBRID)  # the tests' own small parts are fine


def test_a_parts_arguments_merge_key_by_key_over_the_configs():
    """``encoder_params`` (and a candidate's) over a config's part change only the keys they
    name: the rest of the part keeps the config's values, not the class defaults."""
    node = partial(HybridEncoder, features={"hidden": [32], "input_dropout": 0.3},
                   window=HYBRID["window"])
    built = build_encoder(node, (10 + 60,), {"features": {"hidden": [8]}}, window_shape=(30, 2))
    assert [m.p for m in built.features.net if isinstance(m, torch.nn.Dropout)][0] == 0.3
    assert built.features.out_dim == 8
    merged = merged_encoder_params({"features": {"hidden": [8], "dropout": 0.5}},
                                   {"features": {"hidden": []}})
    assert merged == {"features": {"hidden": [], "dropout": 0.5}}


def test_a_saved_hybrid_keeps_the_configs_part_arguments_beside_its_own(subject, tmp_path):  # noqa: F811
    """The checkpoint records the parts as trained: the config's window channels with the
    estimator's own kernel, so the reloaded network has the same shape and outputs."""
    node = partial(HybridEncoder, features=HYBRID["features"], window=HYBRID["window"])
    clf = tiny_hybrid().set_params(encoder=node, encoder_params={"window": {"kernel": 5}})
    clf.fit(subject.X, subject.y)
    assert {m.encoder.window.front.stem[0].kernel_size for m in clf.network_.members} == {(5,)}
    reloaded = CtxNetClassifier.load(clf.save(tmp_path / "parts.ckpt"))
    assert np.array_equal(reloaded.box_proba(subject.X), clf.box_proba(subject.X))


def test_loso_pretraining_of_the_hybrid_is_refused_before_data_is_read():
    from ctxnet.jobs.pretraining import check_pretrainable

    with pytest.raises(ValueError, match=r"^pretrain=loso pretrains the encoder on the other "
                                         r"subjects' feature vectors, but model.encoder hybrid "
                                         r"reads the raw window"):
        check_pretrainable({"model": {"encoder": "hybrid"}}, group="", candidates_too=False)


def test_feature_vectors_as_x_are_refused_before_any_data_is_read():
    from ctxnet.jobs.factory import check_network_methods

    with pytest.raises(ValueError, match=r"model.encoder hybrid reads the raw window beside the "
                                         r"features: give CtxNet raw windows .*RawWindow last"):
        CtxNetClassifier(encoder="hybrid").check_settings()
    with pytest.raises(ValueError, match=r"^networks.ctxnet: model.encoder hybrid reads"):
        check_network_methods({"ctxnet": {"encoder": "hybrid"}}, ["octx"])
    inside = {"ctxnet": {"encoder": "hybrid", "features": with_raw(TimeDomainFeatures())}}
    assert check_network_methods(inside, ["octx"])["ctxnet"].max_epochs == 150


def test_a_hybrid_fit_trains_predicts_and_reloads_identically(subject, tmp_path):  # noqa: F811
    clf = tiny_hybrid().fit(subject.X, subject.y)
    T, C = subject.X.shape[1:]
    assert clf.input_shape_ == (4 * C + T * C,)
    assert {m.encoder.window_shape for m in clf.network_.members} == {(T, C)}
    proba = clf.box_proba(subject.X)
    reloaded = CtxNetClassifier.load(clf.save(tmp_path / "hybrid.ckpt"))
    assert np.array_equal(reloaded.box_proba(subject.X), proba)
    again = tiny_hybrid().fit(subject.X, subject.y)
    assert np.array_equal(again.box_proba(subject.X), proba)  # same seed, same network


def test_the_hybrid_option_is_ctxnet_auto_with_the_raw_window_after_each_candidate():
    auto, auto_clf = composed_ctxnet("ctxnet_auto")
    node, clf = composed_ctxnet("ctxnet_hybrid")
    assert {k for k in node if node[k] != auto[k]} == {"features"}
    assert clf.encoder.func is HybridEncoder and auto_clf.encoder.func is MLPEncoder
    assert list(clf.features) == list(auto_clf.features) == ["dwt_td", "td"]
    for name, union in clf.features.items():
        parts = [step for _, step in union.transformer_list]
        alone = auto_clf.features[name]
        expected = [p for _, p in getattr(alone, "transformer_list", [(name, alone)])]
        assert [type(p) for p in parts[:-1]] == [type(p) for p in expected]
        assert repr(parts[:-1]) == repr(expected)
        assert isinstance(parts[-1], RawWindow)


def test_the_hybrid_encoder_config_holds_the_mlp_and_cnn1d_configs_values():
    def values(name):
        node = yaml.safe_load((CONF / "encoder" / f"{name}.yaml").read_text())
        return {k: v for k, v in node.items() if not k.startswith("_")}

    hybrid = values("hybrid")
    assert hybrid == {"features": values("mlp"), "window": values("cnn1d")}

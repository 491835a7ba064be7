"""CtxNet: encoder shapes, the scikit-learn wrapper, OCtx by masking, determinism,
checkpoints and LOSO pretraining (tiny synthetic data, 1-3 epochs)."""

from __future__ import annotations

import pickle
from functools import partial

import lightning as L
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.pipeline import FeatureUnion
from torch import nn

from ctxnet.boxes import BoxStructure
from ctxnet.criteria import inner_draws
from ctxnet.criteria.scoring import SequenceDraws, score_binding
from ctxnet.criteria.sequences import movement_sequences
from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures, RawWindow, TimeDomainFeatures
from ctxnet.jobs import RecognizerFactory, ctxnet_recognizer
from ctxnet.models import ENCODERS, CtxNetClassifier, box_masks, build_encoder, build_network
from ctxnet.models.datamodule import Standardizer, WindowDataModule
from ctxnet.models.encoders import COLUMN_CHANNELS, WINDOW_SHAPE, MLPEncoder, data_arguments
from ctxnet.models.heads import mask_logits, masked_argmax
from ctxnet.models.layers import Dropout
from ctxnet.models.lightning import CtxNetModule
from ctxnet.models.network import InputScaler, remask
from ctxnet.models.octx import best_reachable, choose_binding_masked, inner_splits
from ctxnet.models.pretrain import loso_pretrain
from ctxnet.protocol import ProtocolConfig, evaluate_subject
from tests.conftest import CONF

SMALL = {"mlp": {"hidden": [32], "dropout": 0.1, "input_dropout": 0.0},
         "cnn1d": {"channels": [8, 8], "kernel": 5, "out_dim": 16},
         "tcn": {"width": 8, "levels": 2, "out_dim": 16}}
SMALL["hybrid"] = {"features": SMALL["mlp"], "window": SMALL["cnn1d"]}
SMALL["channelwise"] = {"channel_hidden": [4], "hidden": [32], "dropout": 0.1}


@pytest.fixture(scope="module")
def structure():
    return BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")


@pytest.fixture(scope="module")
def data():
    windows = SyntheticEMG(n_subjects=2, n_trials=2, trial_seconds=2).windows()
    features = np.concatenate([DWTFeatures().fit_transform(windows.for_subject(s).X)
                               for s in windows.subjects])
    return {"features": features, "windows": windows.X, "y": windows.y,
            "subject": windows.subject.astype(str)}


def one_subject(data, subject="A1"):
    rows = data["subject"] == subject
    return {k: v[rows] for k, v in data.items()}


def small(encoder="mlp", **params):
    return CtxNetClassifier(encoder=encoder, encoder_params=SMALL[encoder], max_epochs=2,
                            batch_size=16, **params)


@pytest.mark.parametrize("name", sorted(ENCODERS))
@pytest.mark.parametrize("length", [250, 1000, 333])
def test_every_encoder_maps_its_input_to_an_embedding(name, length):
    kind = ENCODERS[name].input_kind
    shape = (192,) if kind == "features" else (length, 8)
    window = channels = None
    if WINDOW_SHAPE in data_arguments(name):  # the features, then the raw window's samples
        shape, window = (192 + length * 8,), (length, 8)
    if COLUMN_CHANNELS in data_arguments(name):  # 24 columns per electrode, electrode-major
        channels = np.arange(8)[:, None] == np.arange(192)[None, :] // 24
    encoder = build_encoder(name, shape, SMALL[name], window, channels)
    out = encoder.eval()(torch.randn(5, *shape))
    assert out.shape == (5, encoder.out_dim)
    assert CtxNetClassifier(encoder=name).input_kind == kind
    # Default sizes too (the configs of conf/encoder/).
    default = build_encoder(name, shape, None, window, channels)
    assert default.eval()(torch.randn(2, *shape)).shape[0] == 2
    # Every dropout layer is the project's (ctxnet.models.layers.Dropout, faster on CPU).
    dropouts = [m for m in default.modules() if isinstance(m, nn.Dropout)]
    assert dropouts, f"{name} has no dropout layer"
    assert all(type(m) is Dropout for m in dropouts)


@pytest.mark.parametrize("head", ["per_box", "shared"])
def test_network_gives_masked_logits_per_box(structure, head):
    masks = box_masks(structure.bind(structure.sample_bindings(1, seed=0)[0]).box_classes, 6)
    net = build_network("tcn", SMALL["tcn"], (400, 8), head, masks).eval()
    out = net(torch.randn(3, 400, 8))
    assert out.shape == (3, 6, 6)
    assert torch.isinf(out[:, ~masks]).all() and torch.isfinite(out[:, masks]).all()


def test_wrong_inputs_are_refused(data):
    with pytest.raises(ValueError, match="unknown encoder"):
        build_encoder("lstm", (192,))
    with pytest.raises(ValueError, match=r"takes \(n, T, C\) windows"):
        small("cnn1d", binding="plain").fit(data["features"], data["y"])
    with pytest.raises(ValueError, match="binding must be one of"):
        small(binding="best").fit(data["features"], data["y"])


@pytest.mark.parametrize("encoder", sorted(SMALL))
def test_wrapper_decodes_with_the_context_state_machine(structure, data, encoder):
    part = one_subject(data)
    X, inside = part[ENCODERS[encoder].input_kind], {}
    if WINDOW_SHAPE in data_arguments(encoder):  # features computed inside, the raw window after
        X, inside = part["windows"], {"features": FeatureUnion([
            ("td", TimeDomainFeatures()), ("raw", RawWindow())])}
    if COLUMN_CHANNELS in data_arguments(encoder):  # the electrodes found from the extractor
        X, inside = part["windows"], {"features": TimeDomainFeatures()}
    clf = small(encoder, structure=structure, binding="random", **inside).fit(X, part["y"])
    assert clf.binding_ == structure.sample_bindings(1, seed=0)[0] and clf.choice_ is None
    boxes = clf.box_predictions(X)
    for b, classes in enumerate(clf.bound_.box_classes):
        assert set(boxes[b].tolist()) <= set(classes)
    # decode == deciding one object at a time from the initial box; predict is stateless.
    clf.reset()
    one_by_one = [clf.decide(x).predicted_class for x in X]
    assert [d.predicted_class for d in clf.decode(X)] == one_by_one
    np.testing.assert_array_equal(clf.predict(X), boxes[0])
    proba = clf.predict_proba(X)
    assert proba.shape == (len(X), 6)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, rtol=1e-5)
    assert clf.history_ and {"train_loss", "val_loss"} <= set(clf.history_[-1])


def test_plain_is_one_head_over_all_classes(data):
    part = one_subject(data)
    clf = small(binding="plain").fit(part["features"], part["y"])
    assert clf.binding_ is None and clf.network_.masks.shape == (1, 6)
    np.testing.assert_array_equal(clf.predict(part["features"]),
                                  clf.predict_proba(part["features"]).argmax(1))
    with pytest.raises(ValueError, match="no boxes"):
        clf.decide(part["features"][0])


def test_same_seed_same_results_and_clone(structure, data):
    part = one_subject(data)
    X, y = part["windows"], part["y"]
    make = lambda seed: small("cnn1d", structure=structure, binding="random",  # noqa: E731
                              random_state=seed, noise=0.05, gain=0.05, mixup=0.4)
    first, second = make(3).fit(X, y), make(3).fit(X, y)
    assert torch.equal(first.box_logits(X), second.box_logits(X))
    for key, value in first.network_.state_dict().items():
        assert torch.equal(value, second.network_.state_dict()[key])
    assert torch.equal(clone(first).fit(X, y).box_logits(X), first.box_logits(X))
    other = make(4).fit(X, y)
    assert not torch.equal(other.box_logits(X), first.box_logits(X))
    # No global side effect: the caller's (legacy, global) random streams are untouched.
    np.random.seed(0)  # noqa: NPY002
    expected = np.random.rand()  # noqa: NPY002
    np.random.seed(0)  # noqa: NPY002
    make(3).fit(X, y)
    assert np.random.rand() == expected  # noqa: NPY002
    assert not torch.are_deterministic_algorithms_enabled()


@pytest.mark.parametrize("encoder, binding", [("mlp", "optimised"), ("tcn", "plain")])
def test_reloaded_checkpoint_predicts_identically(structure, data, tmp_path, encoder, binding):
    part = one_subject(data)
    X = part[ENCODERS[encoder].input_kind]
    # OCtx: an ensemble of 2 final networks and the 2 re-masked selection networks.
    extra = {} if binding == "plain" else {"n_members": 2, "reuse_selection": True,
                                            "inner_folds": 2}
    clf = small(encoder, structure=structure, binding=binding, **extra).fit(X, part["y"])
    if extra:
        assert clf.member_heads_ == ["per_box", "per_box", "shared", "shared"]
    again = CtxNetClassifier.load(clf.save(tmp_path / "model.ckpt"))
    assert torch.equal(again.box_logits(X), clf.box_logits(X))
    np.testing.assert_array_equal(again.predict(X), clf.predict(X))
    assert again.binding_ == clf.binding_ and again.encoder_name == encoder
    if binding == "optimised":
        assert again.choice_ == clf.choice_


def test_scaling_is_fitted_on_the_training_split_only_and_lives_in_the_network(data):
    X, y = data["features"], data["y"]
    module = WindowDataModule(X, y, val_fraction=0.25, seed=1)
    spoiled = X.copy()
    spoiled[module.val_index] = 1e9  # validation objects must not move the statistics
    again = WindowDataModule(spoiled, y, val_fraction=0.25, seed=1)
    np.testing.assert_array_equal(module.scaler.mean, again.scaler.mean)
    expected = Standardizer.fit(X[module.train_index], log_scale=True)
    scaler = InputScaler(X.shape[1:]).set(expected)
    torch.testing.assert_close(scaler(torch.from_numpy(X.astype(np.float32))),
                               torch.from_numpy(expected.transform(X)), rtol=1e-4, atol=1e-4)
    assert (expected.log_floor > 0).any()  # the DWT MAV columns are log-scaled


def test_a_shared_head_is_remasked_without_retraining(structure):
    all_classes = box_masks([range(6)], 6)
    net = build_network("mlp", SMALL["mlp"], (12,), "shared", all_classes).eval()
    masks = box_masks(structure.bind(structure.sample_bindings(1, seed=2)[0]).box_classes, 6)
    x = torch.randn(7, 12)
    expected = mask_logits(net.raw(x).expand(-1, len(masks), -1), masks)
    assert torch.equal(remask(net, masks)(x), expected)
    with pytest.raises(ValueError, match="shared head"):
        remask(build_network("mlp", SMALL["mlp"], (12,), "per_box", all_classes), masks)


def test_octx_searches_every_binding_with_one_training_per_inner_fold(structure, data):
    part = one_subject(data)
    clf = small(structure=structure, binding="optimised", inner_folds=2)
    clf.fit(part["features"], part["y"])
    assert clf.choice_.n_evaluations == structure.n_feasible() == 160
    assert clf.choice_.n_fits == 2 and structure.is_feasible(clf.binding_)


def test_masked_selection_finds_the_best_binding(structure):
    # A fake network that always mistakes class 0 for class 1 when 1 is allowed.
    y = np.repeat(np.arange(6), 12)
    X = np.arange(len(y), dtype=float)[:, None]  # an object is its index

    def train_logits(train, val, fold):
        y_val = y[X[val, 0].astype(int)]
        logits = np.eye(6)[y_val]
        logits[y_val == 0, 1] = 2.0
        return logits

    choice = choose_binding_masked(structure, y, train_logits, inner_folds=3, n_repeats=5)
    draws = [SequenceDraws(movement_sequences(structure), 5, seed=[0, k]) for k in range(3)]

    def brute(binding):  # the same objective, computed without the lookup tables
        scores = []
        for k, (train, val) in enumerate(inner_splits(y, 3, 0.2, 0)):
            logits = train_logits(train, val, k)
            box_classes = structure.box_classes(binding)

            def predict_box(b, logits=logits, box_classes=box_classes):
                keep = np.isin(np.arange(6), box_classes[b])
                return np.where(keep, logits, -np.inf).argmax(1)
            scores.append(score_binding(structure, binding, draws[k], y[val], predict_box)[1])
        return np.mean(scores)

    best = max(brute(b) for b in structure.feasible_bindings())
    assert choice.score == pytest.approx(best) == pytest.approx(brute(choice.binding))
    assert best < 1.0  # the confusion matters for some bindings


def fake_fold_logits(y, quality):
    """``train_logits`` of a fake network: on fold k it mistakes class 0 for class 1
    (when 1 is allowed) on a share ``1 - quality[k]`` of class 0's validation objects."""
    def train_logits(train, val, fold):
        logits = np.eye(6)[y[val]]
        zeros = np.flatnonzero(y[val] == 0)
        wrong = zeros[:int(round((1 - quality[fold]) * len(zeros)))]
        logits[wrong, 1] = 2.0
        return logits
    return train_logits


@given(quality=st.lists(st.sampled_from([0.0, 0.5, 1.0]), min_size=3, max_size=3))
@settings(max_examples=15, deadline=None)
def test_best_reachable_bounds_the_final_score_and_stopping_is_exact(quality):
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    y = np.repeat(np.arange(6), 12)
    logits = fake_fold_logits(y, quality)
    full = choose_binding_masked(structure, y, logits, inner_folds=3, n_repeats=5)
    calls = []

    def counted(train, val, fold):
        calls.append(fold)
        return logits(train, val, fold)

    # stop_below: every score just under, at and just over the full score.
    for to_beat in (full.score - 1e-6, full.score, full.score + 1e-6):
        calls.clear()
        stopped = choose_binding_masked(structure, y, counted, inner_folds=3, n_repeats=5,
                                        stop_below=to_beat)
        if to_beat < full.score:  # it could win: never stopped, the same choice
            assert stopped == full and calls == [0, 1, 2]
        else:  # it cannot win: stopped before a fold, or every fold run and the same choice
            assert (stopped is None and len(calls) < 3) or (stopped == full
                                                            and calls == [0, 1, 2])
    # The bound after k folds is never below the final score, and exact when the rest
    # are perfect.
    draws = inner_draws(structure, 5, 0, 3)
    splits = inner_splits(y, 3, 0.2, 0)
    class_sets = sorted(structure.class_sets())
    masks = box_masks(class_sets, 6)
    lookups, y_val = [], []
    for k, (train, val) in enumerate(splits):
        reach = best_reachable(structure, lookups, y_val, draws[:k], 3)
        assert reach >= full.score
        if all(q == 1.0 for q in quality[k:]):
            assert reach == pytest.approx(full.score, abs=1e-8)
        preds = masked_argmax(torch.as_tensor(logits(train, val, k))[:, None, :], masks).numpy()
        lookups.append({c: preds[:, i] for i, c in enumerate(class_sets)}.__getitem__)
        y_val.append(y[val])


def test_a_candidate_that_cannot_win_stops_after_the_fold_that_shows_it(structure):
    y = np.repeat(np.arange(6), 12)
    calls = []

    def counted(train, val, fold):
        calls.append(fold)
        return fake_fold_logits(y, [0.0, 0.0, 1.0])(train, val, fold)

    def select(**kw):
        calls.clear()
        return choose_binding_masked(structure, y, counted, inner_folds=3, n_repeats=5, **kw)

    full = select()
    assert full.score < 1.0 and calls == [0, 1, 2]
    assert select(stop_below=1.0) is None and calls == []  # nothing beats a perfect score
    fold0 = select(n_folds=1).score
    to_beat = (fold0 + 2) / 3 + 1e-3  # more than fold 0 leaves reachable
    assert full.score < to_beat  # so it would have lost
    assert select(stop_below=to_beat) is None and calls == [0]  # one training, not three
    assert select(stop_below=full.score - 1e-3) == full and calls == [0, 1, 2]


def test_protocol_factory_covers_the_three_methods(structure, data):
    part = one_subject(data)
    cfg = ProtocolConfig(n_folds=2, n_repeats=3, inner_folds=2)
    factory = RecognizerFactory({"ctxnet": {"encoder": "mlp", "encoder_params": SMALL["mlp"],
                                            "max_epochs": 1}})
    pickle.loads(pickle.dumps(factory))  # parallel folds need a picklable factory
    rctx = structure.sample_bindings(1, seed=0)[0]
    assert ctxnet_recognizer("rctx", structure, cfg, rctx).binding == rctx
    assert ctxnet_recognizer("octx", structure, cfg, rctx).inner_folds == 2
    cells = [(c, m, 0) for c in ("ctxnet", "nb") for m in ("plain", "rctx", "octx")]
    rows = evaluate_subject(structure, {"features": part["features"], "windows": part["windows"]},
                            part["y"], cells, cfg, factory)
    assert len(rows) == 6 and all(0 <= r["sqcov"] <= 1 for r in rows)
    by = {(r["classifier"], r["method"]): r for r in rows}
    assert by["ctxnet", "plain"]["binding"] == by["ctxnet", "rctx"]["binding"]
    assert by["ctxnet", "octx"]["n_evaluations"] == 160


def test_loso_pretraining_never_sees_the_target(data):
    params = {"encoder": "mlp", "encoder_params": SMALL["mlp"], "max_epochs": 2}
    X, y, subjects = data["features"], data["y"], data["subject"]
    spoiled = X.copy()
    spoiled[subjects == "A1"] = np.nan  # any use of the target would show
    with_target = loso_pretrain(spoiled, y, subjects, "A1", **params)
    others = subjects != "A1"
    without = loso_pretrain(X[others], y[others], subjects[others], "A1", **params)
    assert with_target.subjects == without.subjects == ["A2"]
    for key, value in with_target.encoder_state.items():
        assert torch.isfinite(value.float()).all()
        assert torch.equal(value, without.encoder_state[key])
    # Fine-tuning starts from the pretrained encoder (0 epochs: nothing changes it).
    part = one_subject(data)
    tuned = CtxNetClassifier(binding="plain", encoder_params=SMALL["mlp"], max_epochs=0,
                             pretrained_encoder=with_target.encoder_state)
    tuned.fit(part["features"], part["y"])
    for key, value in tuned.network_.encoder.state_dict().items():
        assert torch.equal(value, with_target.encoder_state[key])
    with pytest.raises(ValueError, match="no other subject"):
        loso_pretrain(X[~others], y[~others], subjects[~others], "A1", **params)


def test_a_gentler_fine_tune_moves_the_encoder_less_and_zero_freezes_it(data):
    """encoder_lr_scale: the encoder's own parameter group; 0 keeps the pretrained weights
    exactly while the heads learn, 1 is the single group of before (same weights)."""
    part = one_subject(data)
    params = {"binding": "plain", "encoder_params": SMALL["mlp"], "max_epochs": 3,
              "patience": None, "batch_size": 16}
    start = CtxNetClassifier(**{**params, "max_epochs": 0}).fit(part["features"], part["y"])
    state = {k: v.clone() for k, v in start.network_.encoder.state_dict().items()}
    moved = {}
    for scale in (0.0, 0.1, 1.0):
        clf = CtxNetClassifier(**params, pretrained_encoder=state, encoder_lr_scale=scale)
        clf.fit(part["features"], part["y"])
        encoder = clf.network_.encoder.state_dict()
        moved[scale] = sum(float((encoder[k] - v).abs().sum()) for k, v in state.items())
        head = clf.network_.head.state_dict()
        assert any(not torch.equal(head[k], v)
                   for k, v in start.network_.head.state_dict().items())
    assert moved[0.0] == 0.0 < moved[0.1] < moved[1.0]
    network = clf.network_
    for scale, rates in ((0.25, [0.002 * 0.25, 0.002]), (1.0, [0.002])):
        module = CtxNetModule(network, torch.ones(len(network.masks)), lr=0.002,
                              encoder_lr_scale=scale)
        groups = module.configure_optimizers()["optimizer"].param_groups
        assert [g["lr"] for g in groups] == pytest.approx(rates)
        ids = [id(p) for g in groups for p in g["params"]]
        assert sorted(ids) == sorted(id(p) for p in module.parameters())  # each once
        assert {id(p) for p in groups[0]["params"]} >= {id(p) for p in network.encoder.parameters()}
    with pytest.raises(ValueError, match=r"model.encoder_lr_scale=-0.5: must be finite and >= 0"):
        CtxNetClassifier(**params, encoder_lr_scale=-0.5).fit(part["features"], part["y"])


def test_pretraining_ignores_the_fine_tunes_rate(data):
    params = {"encoder": "mlp", "encoder_params": SMALL["mlp"], "max_epochs": 2}
    X, y, subjects = data["features"], data["y"], data["subject"]
    plain = loso_pretrain(X, y, subjects, "A1", **params)
    gentle = loso_pretrain(X, y, subjects, "A1", **params, encoder_lr_scale=0.0)
    for key, value in plain.encoder_state.items():
        assert torch.equal(value, gentle.encoder_state[key])


@pytest.mark.parametrize("monitor", ["val_loss", "val_acc"])
def test_the_kept_epoch_is_the_best_by_the_monitor(data, monitor):
    part = one_subject(data)
    clf = CtxNetClassifier(encoder="mlp", encoder_params=SMALL["mlp"], max_epochs=6,
                           batch_size=16, patience=None, binding="plain", monitor=monitor)
    clf.fit(part["features"], part["y"])
    values = np.array([row[monitor] for row in clf.history_])
    sign = 1 if monitor == "val_loss" else -1
    best = np.flatnonzero(sign * values == (sign * values).min())
    # Ties in accuracy go to the later (longer trained) epoch, in loss to the earlier.
    assert clf.best_epoch_ == clf.history_[best[-1] if monitor == "val_acc" else best[0]]["epoch"]


def test_the_auto_monitor_watches_accuracy_only_on_a_repetition_wise_split(data, capsys):
    part = one_subject(data)
    X, y = part["features"], part["y"]
    groups = np.arange(len(y)) % 2  # two "repetitions": the split holds out whole groups

    def fit(monitor, groups=None):
        clf = CtxNetClassifier(encoder="mlp", encoder_params=SMALL["mlp"], max_epochs=20,
                               batch_size=16, patience=None, binding="plain", lr=0.02,
                               monitor=monitor, verbose=True)
        return clf.fit(X, y, groups=groups)

    def weights(clf):
        return clf.network_.state_dict()

    for groups_, watched in ((None, "val_loss"), (groups, "val_acc")):
        auto, fixed = fit("auto", groups_), fit(watched, groups_)
        assert all(torch.equal(w, weights(fixed)[k]) for k, w in weights(auto).items())
        assert auto.best_epoch_ == fixed.best_epoch_ and auto.monitor == "auto"
        assert f"(best {watched} " in capsys.readouterr().out.splitlines()[0]
    other = fit("val_loss", groups)  # so the test can tell the two monitors apart
    assert not all(torch.equal(w, weights(other)[k]) for k, w in weights(auto).items())


def test_unknown_monitor_is_refused(data):
    part = one_subject(data)
    with pytest.raises(ValueError, match="model.monitor='val_f1': must be one of"):
        small(binding="plain", monitor="val_f1").fit(part["features"], part["y"])


class CountEpochs(L.Callback):
    """A user callback: counts the epochs of every training it is given to."""

    epochs = 0

    def on_train_epoch_end(self, trainer, pl_module):
        CountEpochs.epochs += 1


def test_encoder_optimizer_scheduler_and_callbacks_as_config(structure, data, tmp_path):
    """What Hydra's _target_/_partial_ nodes give: classes and partials, used as given."""
    part = one_subject(data)
    seen_lr = []

    class RecordLR(L.Callback):
        def on_train_epoch_start(self, trainer, pl_module):
            seen_lr.append(trainer.optimizers[0].param_groups[0]["lr"])

    CountEpochs.epochs = 0
    clf = CtxNetClassifier(
        structure, encoder=partial(MLPEncoder, hidden=[16]), binding="random", max_epochs=3,
        patience=None, lr=0.01, optimizer=partial(torch.optim.SGD, momentum=0.5),
        scheduler=partial(torch.optim.lr_scheduler.StepLR, step_size=1, gamma=0.5),
        callbacks=[CountEpochs, RecordLR]).fit(part["features"], part["y"])
    assert CountEpochs.epochs == 3 and seen_lr == pytest.approx([0.01, 0.005, 0.0025])
    assert clf.encoder_name == "mlp" and clf.input_kind == "features"
    assert clf.network_.encoder.out_dim == 16
    again = CtxNetClassifier.load(clf.save(tmp_path / "m.ckpt"))  # the partial survives a file
    assert torch.equal(again.box_logits(part["features"]), clf.box_logits(part["features"]))
    assert again.encoder.func is MLPEncoder and again.encoder.keywords == {"hidden": [16]}


def test_the_wide_and_deep_mlp_hands_the_features_to_the_heads(structure, data):
    x = torch.randn(5, 12)
    wide = MLPEncoder((12,), hidden=[8], skip=True).eval()
    out = wide(x)
    assert wide.out_dim == out.shape[1] == 8 + 12
    torch.testing.assert_close(out[:, 8:], x)  # the features as they came
    torch.testing.assert_close(out[:, :8], wide.net(x))
    assert MLPEncoder((12,), hidden=[], skip=True).out_dim == 12  # linear already: no copy
    part = one_subject(data)
    clf = CtxNetClassifier(structure, encoder_params={"hidden": [16], "skip": True},
                           binding="random", max_epochs=2, batch_size=16)
    clf.fit(part["features"], part["y"])
    assert clf.network_.encoder.out_dim == 16 + part["features"].shape[1]
    assert clf.predict(part["features"]).shape == part["y"].shape


def test_the_default_fused_adamw_gives_the_weights_of_the_per_parameter_loop_to_rounding(
        structure, data):
    """DEFAULT_OPTIMIZER (fused) is a speed-up only: AdamW's per-parameter loop to float32
    rounding, and the same weights again for the same seed."""
    from ctxnet.models.lightning import DEFAULT_OPTIMIZER

    part = one_subject(data)
    assert DEFAULT_OPTIMIZER.func is torch.optim.AdamW
    assert DEFAULT_OPTIMIZER.keywords == {"fused": True}
    assert CtxNetClassifier().optimizer is DEFAULT_OPTIMIZER
    fits = [small(structure=structure, binding="random", patience=None,
                  optimizer=optimizer).fit(part["features"], part["y"])
            for optimizer in (DEFAULT_OPTIMIZER, partial(torch.optim.AdamW, foreach=False),
                              DEFAULT_OPTIMIZER)]
    states = [fit.network_.state_dict() for fit in fits]
    assert states[0].keys() == states[1].keys()
    assert all(torch.equal(states[0][k], states[2][k]) for k in states[0])
    assert all(torch.allclose(states[0][k], states[1][k], atol=1e-4) for k in states[0])
    other = small(structure=structure, binding="random", patience=None, lr=0.01).fit(
        part["features"], part["y"]).network_.state_dict()
    assert not torch.allclose(other["encoder.net.1.weight"], states[0]["encoder.net.1.weight"],
                              atol=1e-4)


def test_the_validation_split_is_scored_with_the_epochs_weights_in_eval_mode(structure, data):
    """CtxNetModule.validate (no Lightning validation loop): the kept epoch's val_loss and
    val_acc are those of the restored weights on the early-stopping split, in eval mode."""
    from ctxnet.models.heads import joint_loss
    from ctxnet.models.settings import TrainSettings
    from ctxnet.models.training import reproducible, train_network

    part = one_subject(data)
    X, y = part["features"].astype(np.float32), part["y"]
    masks = box_masks([range(6), [0, 1, 2]], 6)
    fixed = TrainSettings(max_epochs=6, batch_size=16, patience=None, seed=2)
    with reproducible(2):
        network = build_network("mlp", SMALL["mlp"], X.shape[1:], "per_box", masks)
        result = train_network(network, X, y, torch.ones(2), True, fixed)
    assert len(result.history) == 6 and all("val_loss" in row for row in result.history)
    val = WindowDataModule(X, y, fixed.val_fraction, 16, fixed.seed).val_index
    with torch.no_grad():
        masked = network.eval()(torch.from_numpy(X[val]))
        loss = joint_loss(masked, torch.from_numpy(y[val]), masks, torch.ones(2), True)
    kept = result.history[result.best_epoch]
    assert float(loss) == pytest.approx(kept["val_loss"], rel=1e-6)
    assert kept["val_loss"] == min(row["val_loss"] for row in result.history)


def test_an_encoder_class_needs_an_input_kind():
    class Bare(torch.nn.Module):
        def __init__(self, input_shape):
            super().__init__()

    with pytest.raises(ValueError, match="input_kind"):
        _ = CtxNetClassifier(encoder=Bare).input_kind

"""CtxNet's training data: dense windows, signal augmentation, the fixed final schedule,
features inside the wrapper, the Optuna search config and cuBLAS determinism."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import lightning as L
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.pipeline import FeatureUnion

from ctxnet.data import (
    SignalAugment,
    SyntheticEMG,
    check_disjoint,
    dense_windows,
    window_recordings,
)
from ctxnet.data.recording import Recording
from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.models import CtxNetClassifier
from ctxnet.models.datamodule import WindowDataModule
from ctxnet.models.expansion import TrainingSet
from ctxnet.models.network import build_network
from ctxnet.models.settings import TrainSettings
from ctxnet.models.training import cuda_determinism, train_network
from ctxnet.protocol import fit_params
from tests.conftest import CONF, REPO

STRUCTURE = str(CONF / "structure" / "signalset3.yaml")


def numbered_windows(lengths, window, step):
    """Windows of recordings whose samples hold their own global sample number."""
    recordings, offset = [], 0
    for k, n in enumerate(lengths):
        signal = (offset + np.arange(n, dtype=float))[:, None].repeat(2, axis=1)
        recordings.append(Recording(signal, 1000.0, k % 6, f"c{k % 6}", "S1", trial=str(k)))
        offset += n
    return window_recordings(recordings, [k % 6 for k in range(len(lengths))],
                             [f"c{i}" for i in range(6)], window, step)


@settings(max_examples=60, deadline=None)
@given(lengths=st.lists(st.integers(8, 60), min_size=1, max_size=4),
       window=st.integers(2, 8), overlap=st.booleans(), dense=st.integers(1, 9),
       seed=st.integers(0, 10_000))
def test_dense_windows_never_contain_a_sample_outside_the_kept_windows(lengths, window, overlap,
                                                                        dense, seed):
    step = max(1, window // 2) if overlap else window
    w = numbered_windows(lengths, window, step)
    recordings = w.positions()[:, 0]
    if overlap and len(np.unique(recordings)) < len(w):  # two windows of one recording overlap:
        # a test window may overlap two touching kept ones; refused for the whole subject
        first = int(np.flatnonzero(np.bincount(recordings) > 1)[0])
        with pytest.raises(ValueError, match=rf"dense_step: windows overlap \(recording {first}, "
                                             rf"starts 0 and {step}, {window} samples each\)"):
            check_disjoint(w.positions(), window)
        return
    keep = np.random.default_rng(seed).random(len(w)) < 0.6
    kept, rest = w.X[keep][:, :, 0], w.X[~keep][:, :, 0]
    D, source = dense_windows(w.X[keep], w.positions()[keep], dense)
    allowed = set(kept.ravel().tolist())
    only_left_out = set(rest.ravel().tolist()) - allowed
    samples = D[:, :, 0]
    assert set(samples.ravel().tolist()) <= allowed
    assert not set(samples.ravel().tolist()) & only_left_out
    # contiguous signal pieces of one recording, labelled by their run's recording
    assert (np.diff(samples, axis=1) == 1).all()
    assert len(D) == len(source)
    # each dense window's samples lie in the recording of its source window, whose labels it
    # takes (sample numbers are global: the recording follows from the lengths)
    recording_of = np.searchsorted(np.cumsum(lengths), samples[:, 0], side="right")
    assert (w.positions()[keep][source, 0] == recording_of).all()
    assert (w.y[keep][source] == recording_of % 6).all()
    if window % dense == 0:  # the kept windows themselves are among them
        assert {tuple(r) for r in kept.tolist()} <= {tuple(r) for r in samples.tolist()}


def test_dense_windows_refuse_overlapping_windows_before_training():
    w = numbered_windows([40, 40], 8, 4)  # windows every 4 samples, 8 long: they overlap
    with pytest.raises(ValueError, match="windows overlap .* use non-overlapping windows"):
        dense_windows(w.X, w.positions(), 2)
    with pytest.raises(ValueError, match="windows overlap"):  # at the start of a fit
        TrainingSet(w.X, w.y, positions=w.positions(), dense_step=2, augment=None, n_copies=0)
    clf = CtxNetClassifier(dense_step=2, features=DWTFeatures())
    inputs = {"windows": w.X, "positions": w.positions()}
    with pytest.raises(ValueError, match="windows overlap"):  # the subject's, test part too
        fit_params(clf, inputs, np.arange(0, len(w.X), 2))
    touching = numbered_windows([40, 40], 8, 8)
    assert set(fit_params(clf, {"windows": touching.X, "positions": touching.positions()},
                          np.arange(3))) == {"positions"}


def test_expanded_training_objects_exclude_the_validation_windows():
    w = numbered_windows([400, 400, 400, 400, 400, 400], 20, 20)
    index = np.arange(0, len(w), 1)[np.arange(len(w)) % 5 != 0]  # the caller's training part
    data = TrainingSet(w.X, w.y, positions=w.positions(), dense_step=5,
                       augment=None, n_copies=0)
    module = WindowDataModule(data.objects[index], w.y[index], 0.25, seed=3,
                              expand=data.expander(index, seed=3))
    val_samples = set(w.X[index[module.val_index], :, 0].ravel().tolist())
    outside = set(w.X[np.setdiff1d(np.arange(len(w)), index), :, 0].ravel().tolist())
    train_samples = set(np.asarray(module.train_X)[:, :, 0].ravel().tolist())
    assert len(module.train_X) > 2 * len(module.train_index)  # dense: many more windows
    assert not train_samples & (val_samples | outside)


def test_augmentation_is_seeded_and_keeps_the_originals():
    X = np.random.default_rng(0).normal(size=(5, 50, 4))
    aug = SignalAugment(scale=0.4, channel_gain=0.1, noise=0.05, rotate=1)
    a, b = aug.copies(X, 2, seed=[1, 5]), aug.copies(X, 2, seed=[1, 5])
    assert a.shape == (15, 50, 4) and np.array_equal(a, b) and np.array_equal(a[:5], X)
    assert not np.allclose(a[5:10], X)
    with pytest.raises(ValueError, match="scale"):
        SignalAugment(scale=-1)


@pytest.fixture(scope="module")
def subject():
    w = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2).windows()
    return w.subset(w.y < 6)


def tiny(**params):
    params = {"binding": "optimised", **params}
    return CtxNetClassifier(structure=STRUCTURE, inner_folds=2,
                            encoder_params={"hidden": [16], "dropout": 0.0, "input_dropout": 0.0},
                            max_epochs=3, batch_size=32, n_repeats=3, **params)


def test_augmentation_is_off_at_prediction(subject, monkeypatch, tmp_path):
    calls = []
    original = SignalAugment.__call__
    monkeypatch.setattr(SignalAugment, "__call__",
                        lambda self, X, rng: calls.append(len(X)) or original(self, X, rng))
    clf = tiny(features=DWTFeatures(), augment={"scale": 0.3, "channel_gain": 0.1}, n_copies=2,
               dense_step=250).fit(subject.X, subject.y, positions=subject.positions())
    assert len(calls) == 2 * 3  # 2 copies in each of 2 selection trainings and the final one
    calls.clear()
    first = clf.box_proba(subject.X)
    assert calls == [] and np.array_equal(first, clf.box_proba(subject.X))
    reloaded = CtxNetClassifier.load(clf.save(tmp_path / "m.ckpt"))
    assert np.array_equal(reloaded.box_proba(subject.X), first) and calls == []


def test_training_batches_are_those_of_a_shuffled_dataloader():
    X, y = np.arange(90 * 3, dtype=np.float32).reshape(90, 3), np.arange(90) % 3
    module = WindowDataModule(X, y, 0.2, batch_size=16, seed=4)
    train = torch.utils.data.TensorDataset(torch.from_numpy(module.train_X),
                                           torch.from_numpy(module.train_y))
    reference = torch.utils.data.DataLoader(train, batch_size=16, shuffle=True, drop_last=True,
                                            generator=torch.Generator().manual_seed(4))
    ours = module.train_dataloader()
    for _ in range(2):  # two epochs: the generator's state carries over the same way
        pairs = list(zip(ours, reference, strict=True))
        assert len(pairs) == len(module.train_y) // 16
        assert all(torch.equal(a[0], b[0]) and torch.equal(a[1], b[1]) for a, b in pairs)


class BatchLosses(L.Callback):
    """Each training batch's loss and size, by epoch."""

    def __init__(self):
        self.epochs: list[list[tuple[float, int]]] = []

    def on_train_epoch_start(self, trainer, pl_module):
        self.epochs.append([])

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        self.epochs[-1].append((float(outputs["loss"]), len(batch[1])))


def test_epoch_metrics_are_batch_weighted_means_logged_once_per_epoch():
    rng = np.random.default_rng(0)
    y = np.arange(100) % 4
    X = rng.normal(size=(100, 6)) + y[:, None]
    masks = torch.tensor([[1, 1, 1, 1], [1, 1, 0, 0]], dtype=torch.bool)
    network = build_network("mlp", {"hidden": [8]}, (6,), "per_box", masks)
    recorder = BatchLosses()
    settings = TrainSettings(max_epochs=3, batch_size=16, patience=None,
                             callbacks=[lambda: recorder])
    result = train_network(network, X, y, torch.ones(2), True, settings)
    assert len(result.history) == len(recorder.epochs) == 3
    for row, batches in zip(result.history, recorder.epochs, strict=True):
        expected = sum(loss * n for loss, n in batches) / sum(n for _, n in batches)
        assert row["train_loss"] == pytest.approx(expected, rel=1e-5)
        assert {"train_acc", "val_loss", "val_acc"} <= set(row) and 0 <= row["val_acc"] <= 1


def noisy_training(settings, seed=0):
    """A small network on labels without signal: the validation loss soon stops falling."""
    rng = np.random.default_rng(seed)
    X, y = rng.normal(size=(120, 6)), np.arange(120) % 4
    masks = torch.tensor([[1, 1, 1, 1], [1, 1, 0, 0]], dtype=torch.bool)
    torch.manual_seed(seed)
    network = build_network("mlp", {"hidden": [16]}, (6,), "per_box", masks)
    return train_network(network, X, y, torch.ones(2), True, settings)


@pytest.mark.parametrize("monitor, mode", [("val_loss", "min"), ("val_acc", "max")])
def test_own_early_stopping_stops_where_lightnings_early_stopping_does(monitor, mode):
    from lightning.pytorch.callbacks import EarlyStopping

    ours = noisy_training(TrainSettings(max_epochs=40, batch_size=16, patience=3, lr=0.02,
                                        monitor=monitor))
    lightning = noisy_training(TrainSettings(
        max_epochs=40, batch_size=16, patience=None, lr=0.02, monitor=monitor,
        callbacks=[lambda: EarlyStopping(monitor, patience=3, mode=mode,
                                         check_on_train_epoch_end=True)]))
    assert 4 <= len(ours.history) < 40
    assert ours.history == lightning.history and ours.best_epoch == lightning.best_epoch


def test_metrics_reach_lightnings_logging_only_when_something_listens(monkeypatch):
    from ctxnet.models.lightning import CtxNetModule

    calls = []
    log = CtxNetModule.log
    monkeypatch.setattr(CtxNetModule, "log", lambda self, *a, **k: (calls.append(a[0]),
                                                                     log(self, *a, **k)))
    alone = noisy_training(TrainSettings(max_epochs=4, batch_size=16, patience=2))
    assert calls == [] and {"train_loss", "val_loss", "val_acc"} <= set(alone.history[-1])
    listener = BatchLosses()  # a user's callback may read trainer.callback_metrics
    heard = noisy_training(TrainSettings(max_epochs=4, batch_size=16, patience=2,
                                         callbacks=[lambda: listener]))
    assert calls.count("val_loss") == len(heard.history) == len(listener.epochs)
    assert heard.history == alone.history and heard.best_epoch == alone.best_epoch
    a, b = alone.network.state_dict(), heard.network.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_fixed_schedule_final_training_is_reproducible(subject):
    F = DWTFeatures().fit_transform(subject.X)
    fits = [tiny(final_epochs="selected", random_state=s).fit(F, subject.y) for s in (0, 0, 1)]
    states = [f.network_.state_dict() for f in fits]
    assert all(torch.equal(states[0][k], states[1][k]) for k in states[0])
    assert any(not torch.equal(states[0][k], states[2][k]) for k in states[0])
    first = fits[0]
    assert 1 <= first.final_epochs_ <= 3 and len(first.history_) == first.final_epochs_
    assert not any("val_loss" in row for row in first.history_)  # all windows trained on
    assert set(first.stage_histories_) == {"select0", "select1", "final"}
    fixed = tiny(final_epochs=2, binding="random").fit(F, subject.y)
    assert fixed.final_epochs_ == 2 and len(fixed.history_) == 2


def test_features_inside_the_wrapper_equal_features_outside(subject):
    union = FeatureUnion([("dwt", DWTFeatures()), ("td", TimeDomainFeatures())])
    inside = tiny(features=union).fit(subject.X, subject.y)
    outside = tiny().fit(union.fit_transform(subject.X), subject.y)
    assert inside.input_kind == "windows" and inside.input_shape_ == (224,)
    assert np.array_equal(inside.box_proba(subject.X),
                          outside.box_proba(union.transform(subject.X)))


def test_dense_windows_need_positions_and_raw_windows(subject):
    with pytest.raises(ValueError, match="positions"):
        tiny(features=DWTFeatures(), dense_step=100).fit(subject.X, subject.y)
    with pytest.raises(ValueError, match="raw windows"):
        tiny(dense_step=100).fit(DWTFeatures().fit_transform(subject.X), subject.y)
    with pytest.raises(ValueError, match="positions"):
        fit_params(tiny(features=DWTFeatures(), dense_step=100), {"windows": subject.X},
                   np.arange(3))


def test_cublas_workspace_is_set_for_gpu_trainers_only(monkeypatch):
    monkeypatch.delenv("CUBLAS_WORKSPACE_CONFIG", raising=False)
    cuda_determinism({"accelerator": "cpu"})
    assert "CUBLAS_WORKSPACE_CONFIG" not in os.environ
    cuda_determinism({"accelerator": "gpu"})
    assert os.environ["CUBLAS_WORKSPACE_CONFIG"] == ":4096:8"


def test_every_training_sets_the_cublas_workspace_before_its_trainer_is_built(monkeypatch):
    """Not only the function: a training with a GPU trainer (stubbed, no GPU here) finds
    the variable set when its Trainer is constructed."""
    import ctxnet.models.training as training

    seen = []

    class Built(Exception):
        pass

    def trainer(**kwargs):
        seen.append((kwargs["accelerator"], os.environ.get("CUBLAS_WORKSPACE_CONFIG")))
        raise Built

    monkeypatch.delenv("CUBLAS_WORKSPACE_CONFIG", raising=False)
    monkeypatch.setattr(training.L, "Trainer", trainer)
    y = np.repeat(np.arange(6), 8)
    X = np.random.default_rng(0).standard_normal((48, 5)).astype(np.float32)
    net = build_network("mlp", {"hidden": [4]}, (5,), "per_box", torch.ones(1, 6, dtype=torch.bool))
    for accelerator, expected in (("cpu", None), ("gpu", ":4096:8")):
        settings = training.TrainSettings(max_epochs=1, val_fraction=0.0, patience=None,
                                          trainer_params={"accelerator": accelerator})
        with pytest.raises(Built):
            training.train_network(net, X, y, torch.ones(1), False, settings)
        assert seen[-1] == (accelerator, expected)


needs_optuna = pytest.mark.skipif(
    importlib.util.find_spec("hydra_plugins.hydra_optuna_sweeper") is None,
    reason="hydra-optuna-sweeper not installed (pip install ctxnet[optuna])")


@needs_optuna
def test_optuna_search_config_composes():
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train", ["hparams_search=ctxnet_optuna"], return_hydra_config=True)
    sweeper = cfg.hydra.sweeper
    assert "optuna" in sweeper._target_.lower() and sweeper.direction == "maximize"
    assert {"model.lr", "encoder.dropout", "trainer.max_epochs"} <= set(sweeper.params)


@needs_optuna
def test_a_two_trial_optuna_sweep_runs(tmp_path):
    run = subprocess.run(
        [sys.executable, "train.py", "-m", "hparams_search=ctxnet_optuna", "subjects=[A1]",
         "data.n_trials=2", "data.trial_seconds=2", "hydra.sweeper.n_trials=2",
         "hydra.sweeper.n_jobs=1", "trainer.max_epochs=1", "trainer.enable_progress_bar=false",
         "protocol.n_repeats=2", f"hydra.sweep.dir={tmp_path}"],
        cwd=REPO, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    result = (tmp_path / "optimization_results.yaml").read_text()
    assert "best_value" in result and (tmp_path / "1" / "metrics.csv").exists()


def composed_ctxnet(option: str):
    """``evaluate.py``'s CtxNet node for ``model@networks.ctxnet=option`` and its classifier."""
    from hydra import compose, initialize_config_dir

    from ctxnet.jobs import network_params

    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("evaluate", [f"model@networks.ctxnet={option}"])
    clf = CtxNetClassifier(**network_params(cfg.networks.ctxnet, cfg.encoder, cfg.trainer))
    return cfg.networks.ctxnet, clf


def test_the_dense_model_option_builds_ctxnet_on_raw_windows():
    _, clf = composed_ctxnet("ctxnet_dense")
    assert clf.dense_step == 100 and clf.uses_positions and clf.input_kind == "windows"
    assert [name for name, _ in clf.features.transformer_list] == ["dwt", "td"]


def test_the_auto_option_is_ctxnet_inputs_watching_accuracy_on_repetition_splits():
    inputs, _ = composed_ctxnet("ctxnet_inputs")
    node, clf = composed_ctxnet("ctxnet_auto")
    assert {k for k in inputs if inputs[k] != node[k]} == {"monitor"} and clf.monitor == "auto"


def test_the_ensemble_model_option_is_ctxnet_dense_with_fixed_schedule_members():
    dense, _ = composed_ctxnet("ctxnet_dense")
    node, clf = composed_ctxnet("ctxnet_ensemble")
    assert clf.final_epochs == "selected" and clf.n_members == 3 and clf.dense_step == 100
    differing = {k for k in dense if dense[k] != node[k]}
    assert differing == {"final_epochs", "n_members"}

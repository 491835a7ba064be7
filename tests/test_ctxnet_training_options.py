"""Two training options. The moving average of the weights (``ema_epochs``,
ctxnet.models.lightning.WeightAverage): its arithmetic, that it is what a training validates,
keeps and returns, and that it is reproducible. Label smoothing inside every box
(``label_smoothing``): its loss, and that validation stays plain."""

from __future__ import annotations

import math
from dataclasses import replace

import lightning as L
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from ctxnet.boxes import BoxStructure
from ctxnet.models.datamodule import WindowDataModule
from ctxnet.models.heads import joint_loss
from ctxnet.models.lightning import WeightAverage
from ctxnet.models.network import build_network
from ctxnet.models.settings import TrainSettings
from ctxnet.models.training import reproducible, train_network
from tests.conftest import CONF

MASKS = torch.tensor([[1, 1, 1, 1], [1, 1, 0, 0]], dtype=torch.bool)


@settings(deadline=None, max_examples=40)
@given(st.lists(st.floats(-10, 10), min_size=1, max_size=30), st.floats(0.5, 20))
def test_the_average_is_a_running_mean_then_an_exponential_one(values, steps):
    network = torch.nn.Linear(1, 1, bias=False)
    average = WeightAverage(network, steps)
    decay, expected = math.exp(-1.0 / steps), None
    for t, value in enumerate(values, start=1):
        with torch.no_grad():
            network.weight.fill_(value)  # the weights after optimiser step t
        average.update()
        share = max(1.0 - decay, 1.0 / t)
        expected = value if expected is None else expected + share * (value - expected)
    assert average.average[0].item() == pytest.approx(expected, rel=1e-5, abs=1e-5)
    live = network.weight.item()
    average.swap()
    assert network.weight.item() == pytest.approx(expected, rel=1e-5, abs=1e-5)
    assert average.swapped and average.average[0].item() == live
    average.swap()
    assert not average.swapped and network.weight.item() == live


def test_integer_buffers_are_not_averaged():
    network = torch.nn.BatchNorm1d(3)
    average = WeightAverage(network, 4)
    assert len(average.live) == 4  # weight, bias, running mean and variance; not the count


def training(settings: TrainSettings, seed: int = 0):
    rng = np.random.default_rng(seed)
    y = np.arange(160) % 4
    X = (rng.normal(size=(160, 6)) + 0.8 * y[:, None]).astype(np.float32)
    with reproducible(seed):
        network = build_network("mlp", {"hidden": [16]}, (6,), "per_box", MASKS)
        result = train_network(network, X, y, torch.ones(2), True, settings)
    return result, X, y


def validation_loss(result, X, y, settings) -> float:
    val = WindowDataModule(X, y, settings.val_fraction, settings.batch_size,
                           settings.seed).val_index
    with torch.no_grad():
        masked = result.network.eval()(torch.from_numpy(X[val]))
        return float(joint_loss(masked, torch.from_numpy(y[val]), MASKS, torch.ones(2), True))


def test_the_averaged_weights_are_validated_kept_and_returned():
    plain = TrainSettings(max_epochs=12, batch_size=16, patience=None, lr=0.02)
    averaged = TrainSettings(max_epochs=12, batch_size=16, patience=None, lr=0.02,
                             ema_epochs=2.0)
    results = {name: training(s) for name, s in (("plain", plain), ("ema", averaged))}
    ema, X, y = results["ema"]
    kept = ema.history[ema.best_epoch]
    # The kept epoch's recorded val_loss is that of the weights returned: the average.
    assert validation_loss(ema, X, y, averaged) == pytest.approx(kept["val_loss"], rel=1e-5)
    other = results["plain"][0]
    assert [row["train_loss"] for row in ema.history] == [
        row["train_loss"] for row in other.history]  # the optimiser ran on the live weights
    assert [row["val_loss"] for row in ema.history] != [
        row["val_loss"] for row in other.history]


class LiveWeights(L.Callback):
    """The live weights after every optimiser step (callbacks run before the module's hook)."""

    def __init__(self):
        self.steps = []

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        self.steps.append({k: v.clone() for k, v in pl_module.network.state_dict().items()
                           if v.is_floating_point()})


def assert_returns_the_average(settings: TrainSettings, steps_per_epoch: int):
    """The returned network is an EMA (running mean first) of the recorded live weights."""
    recorder = LiveWeights()
    result = training(replace(settings, callbacks=[lambda: recorder]))[0]
    decay, expected = math.exp(-1.0 / (settings.ema_epochs * steps_per_epoch)), None
    for t, state in enumerate(recorder.steps, start=1):
        share = max(1.0 - decay, 1.0 / t)
        expected = state if expected is None else {
            k: v + share * (state[k] - v) for k, v in expected.items()}
    returned = result.network.state_dict()
    for k, v in expected.items():
        assert torch.allclose(returned[k], v, atol=1e-6), k
    return result, recorder.steps


def test_a_fixed_schedule_training_returns_the_average_and_is_reproducible():
    fixed = TrainSettings(max_epochs=5, batch_size=16, patience=None, val_fraction=0.0,
                          ema_epochs=1.5, seed=3)
    first, steps = assert_returns_the_average(fixed, 10)  # 160 windows, batches of 16
    assert len(steps) == 50
    # A training stopped inside an epoch (max_steps) returns the average as well.
    _, steps = assert_returns_the_average(replace(fixed, trainer_params={"max_steps": 23}), 10)
    assert len(steps) == 23
    again = training(fixed)[0]
    states = first.network.state_dict(), again.network.state_dict()
    assert all(torch.equal(states[0][k], states[1][k]) for k in states[0])
    live = training(TrainSettings(max_epochs=5, batch_size=16, patience=None,
                                  val_fraction=0.0, seed=3))[0].network.state_dict()
    weights = [k for k in live if k.startswith("encoder.") and k.endswith(".weight")]
    assert weights and not any(torch.equal(live[k], states[0][k]) for k in weights)


@pytest.mark.parametrize("key, value, must", [
    ("ema_epochs", -1.0, "finite and >= 0"), ("ema_epochs", math.inf, "finite and >= 0"),
    ("ema_epochs", math.nan, "finite and >= 0"), ("label_smoothing", 1.0, r"in \[0, 1\)"),
    ("label_smoothing", -0.1, r"in \[0, 1\)"), ("label_smoothing", math.nan, r"in \[0, 1\)"),
    ("smooth_val_loss", True, "false where label_smoothing is 0")])
def test_a_bad_value_is_refused_naming_the_key(key, value, must):
    from ctxnet.models import CtxNetClassifier

    with pytest.raises(ValueError, match=rf"model\.{key}=.*: must be {must}"):
        CtxNetClassifier(**{key: value}).check_settings()


@pytest.mark.parametrize("key, value, must", [
    ("max_epochs", 2.5, "an int"), ("patience", 2.5, "an int"), ("batch_size", True, "an int"),
    ("smooth_val_loss", "false", "a bool"), ("lr", "0.1", "a float"),
    ("val_split", 1, "a str")])
def test_a_value_of_the_wrong_kind_is_refused_not_converted(key, value, must):
    from ctxnet.models import CtxNetClassifier

    with pytest.raises(ValueError, match=rf"^(model|trainer)\.{key}=.*: must be {must}$"):
        CtxNetClassifier(**{key: value}).check_settings()


def test_numpy_and_integral_values_are_read_as_the_fields_want_them(tmp_path):
    from ctxnet.models import CtxNetClassifier

    read = CtxNetClassifier(max_epochs=np.int64(7), lr=np.float32(0.5), patience=4.0,
                            smooth_val_loss=np.bool_(False), log_scale=1,
                            trainer_params=None).check_settings()
    assert (read.max_epochs, read.lr, read.patience, read.smooth_val_loss, read.log_scale,
            read.trainer_params) == (7, 0.5, 4, False, True, {})
    assert [type(v) for v in (read.max_epochs, read.lr, read.patience, read.log_scale)] == [
        int, float, int, bool]
    assert CtxNetClassifier(log_dir=tmp_path).check_settings().log_dir == tmp_path  # a path


def test_every_estimator_parameter_of_a_setting_reaches_the_training_module():
    """A new TrainSettings field is read from the estimator and, where the Lightning module
    takes it, passed on: none stays at the module's own default."""
    import inspect
    from dataclasses import fields

    from ctxnet.models import CtxNetClassifier
    from ctxnet.models.lightning import CtxNetModule
    from ctxnet.models.training import MODULE_SETTINGS

    taken = set(inspect.signature(CtxNetModule).parameters) - {
        "network", "box_weights", "per_box_mean", "validation", "publish_metrics", "channels"}
    assert set(MODULE_SETTINGS) == taken
    names = [f.name for f in fields(TrainSettings) if f.name != "seed"]
    assert set(names) <= set(inspect.signature(CtxNetClassifier).parameters)
    changed = {"max_epochs": 3, "lr": 0.5, "noise": 0.25, "mixup": 0.5, "ema_epochs": 2.0,
               "label_smoothing": 0.2, "encoder_lr_scale": 0.5, "val_split": "windows"}
    read = CtxNetClassifier(**changed).check_settings()
    assert {k: getattr(read, k) for k in changed} == changed


@settings(deadline=None, max_examples=30)
@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.9), st.booleans(), st.booleans())
def test_label_smoothing_spreads_the_target_over_the_box_classes_only(seed, eps, per_box, mix):
    generator = torch.Generator().manual_seed(seed)
    masks = torch.tensor([[1, 1, 1, 1, 1, 1], [1, 1, 1, 0, 0, 0], [0, 0, 0, 1, 1, 0]],
                         dtype=torch.bool)
    logits = torch.randn(7, 3, 6, generator=generator)
    masked = logits.masked_fill(~masks[None], float("-inf"))
    y = torch.randint(0, 6, (7,), generator=generator)
    partner = torch.randint(0, 6, (7,), generator=generator)
    share = torch.rand(7, generator=generator)
    terms = [(y, torch.ones(7))] if not mix else [(y, share), (partner, 1 - share)]
    weights = torch.tensor([1.0, 0.5, 2.0])
    smoothed = joint_loss(masked, y, masks, weights, per_box,
                          (partner, share) if mix else None, smoothing=eps)
    # By hand: each (window, box) pair's cross-entropy against its smoothed (blended)
    # target, the classes outside the box left out.
    logp = torch.log_softmax(masked, dim=-1)
    loss, weight = torch.zeros(7, 3), torch.zeros(7, 3)
    for i in range(7):
        for b in range(3):
            spread = -logp[i, b][masks[b]].mean()
            for classes, shares in terms:
                if masks[b, classes[i]]:
                    ce = -(1 - eps) * logp[i, b, classes[i]] + eps * spread
                    loss[i, b] += shares[i] * ce
                    weight[i, b] += shares[i]
    if per_box:
        present = weight.sum(0) > 0
        per = loss.sum(0) / weight.sum(0).clamp_min(1e-12)
        expected = (per * weights * present).sum() / (weights * present).sum()
    else:
        expected = (loss * weights).sum() / (weight * weights).sum()
    assert float(smoothed) == pytest.approx(float(expected), rel=1e-5)


def test_label_smoothing_changes_the_training_not_the_validation_loss():
    plain = TrainSettings(max_epochs=6, batch_size=16, patience=None, lr=0.02)
    smoothed = replace(plain, label_smoothing=0.2)
    results = {s.label_smoothing: training(s) for s in (plain, smoothed)}
    result, X, y = results[0.2]
    kept = result.history[result.best_epoch]
    # The recorded validation loss is the plain one of the kept weights.
    assert validation_loss(result, X, y, smoothed) == pytest.approx(kept["val_loss"], rel=1e-5)
    assert result.history[0]["train_loss"] != results[0.0][0].history[0]["train_loss"]
    # smooth_val_loss: the recorded validation loss is the smoothed one, the accuracy the same.
    also = training(replace(smoothed, smooth_val_loss=True))[0]
    first = [row["val_loss"] for row in result.history]
    assert also.history[0]["val_acc"] == result.history[0]["val_acc"]
    assert also.history[0]["val_loss"] > first[0]  # a one-hot target is cheaper to fit


@pytest.mark.parametrize("value", [0, 2.7, "Selected", True])
def test_a_final_epochs_that_would_train_otherwise_is_refused_before_training(value):
    from ctxnet.models import CtxNetClassifier

    with pytest.raises(ValueError, match=r"model.final_epochs=.*: use null \(early stopping\)"):
        CtxNetClassifier(final_epochs=value).check_settings()
    for fine in (None, "selected", 3):
        CtxNetClassifier(final_epochs=fine).check_settings()


@pytest.mark.parametrize("key, value, message", [
    ("head", "perbox", r"model.head='perbox' is unknown; choose from per_box, shared"),
    ("loss_weighting", "boxes", r"model.loss_weighting='boxes' is unknown; choose from box"),
    ("loss_weighting", [1.0, -1.0], r"model.loss_weighting=\[1.0, -1.0\]: use one of"),
    ("loss_weighting", [0, 0], r"not all 0"), ("loss_weighting", [1, math.nan], "finite"),
    ("n_members", 0, r"model.n_members=0: must be a whole number >= 1"),
    ("n_members", 2.5, r"model.n_members=2.5"), ("n_members", True, r"model.n_members=True"),
    ("augment", {"scal": 0.3}, r"model.augment.scal is not a SignalAugment setting; choose "
                               r"from scale, channel_gain, noise, rotate"),
    ("augment", {"scale": -1}, r"SignalAugment: scale must be a finite number >= 0"),
    # one without the other changed nothing, without a word (session 29)
    ("augment", {"scale": 0.3}, r"model.augment is set but model.n_copies=0, so no "
                                r"augmented copy is made"),
    ("n_copies", 2, r"model.n_copies=2 without an active model.augment would add identical "
                    r"copies")])
def test_a_model_option_that_a_fit_would_refuse_is_refused_before_it(key, value, message):
    """check_settings (what the jobs call before any data is read) refuses them: they used
    to fail after the selection trainings (head, loss_weighting, n_members=0: a bare
    IndexError) or at the fit's start with a bare TypeError (a misspelt augment key)."""
    from ctxnet.features import DWTFeatures
    from ctxnet.models import CtxNetClassifier

    with pytest.raises(ValueError, match=message):
        CtxNetClassifier(**{key: value, "features": DWTFeatures()}).check_settings()
    for fine in ({"head": "shared"}, {"loss_weighting": "steps"}, {"loss_weighting": [1, 0.5]},
                 {"n_members": np.int64(2)},
                 {"augment": {"scale": 0.2}, "n_copies": 2, "features": DWTFeatures()}):
        CtxNetClassifier(**fine).check_settings()


def test_box_weights_of_the_wrong_length_are_refused_before_any_training(monkeypatch):
    import ctxnet.models.stages as stages
    from ctxnet.models import CtxNetClassifier

    def never(*args, **kwargs):
        raise AssertionError("a training ran before the box weights were checked")

    monkeypatch.setattr(stages, "train_network", never)
    X, y = np.random.default_rng(0).normal(size=(60, 4)), np.arange(60) % 6
    structure = str(CONF / "structure" / "signalset3.yaml")
    n_boxes = len(BoxStructure.from_yaml(structure).boxes)
    with pytest.raises(ValueError, match=rf"expected {n_boxes} box weights, one per box"):
        CtxNetClassifier(structure=structure, binding="optimised",
                         loss_weighting=[1.0, 2.0]).fit(X, y)


def test_a_trainer_epoch_count_beside_the_settings_is_refused():
    from ctxnet.models import CtxNetClassifier

    with pytest.raises(ValueError, match=r"trainer_params.*without \['max_epochs'\] \(set model"):
        CtxNetClassifier(trainer_params={"max_epochs": 5}).check_settings()
    CtxNetClassifier(trainer_params={"accelerator": "cpu"}).check_settings()


def test_the_random_states_kept_around_a_candidate_include_the_gpus_where_there_are_any():
    import torch

    from ctxnet.models.training import rng_states, set_rng_states

    states = rng_states()
    assert len(states) == 4 and (states[3] is None) == (not torch.cuda.is_available())
    first = torch.rand(3)
    set_rng_states(states)
    assert torch.equal(torch.rand(3), first)


def test_the_validation_metrics_are_those_of_the_whole_split_with_several_boxes():
    import numpy as np
    import torch

    from ctxnet.models.datamodule import WindowDataModule
    from ctxnet.models.heads import box_masks, joint_loss

    rng = np.random.default_rng(0)
    X, y = rng.standard_normal((2000, 6)).astype(np.float32), np.sort(rng.integers(0, 4, 2000))
    data = WindowDataModule(X, y, val_fraction=0.3, batch_size=16, seed=0)
    batches = list(data.val_dataloader())
    assert len(batches) == 1 and len(batches[0][1]) == len(data.val_index) > 256
    masks = box_masks([range(4), (0, 1), (2, 3), (1, 2)], 4)
    logits = torch.randn(len(data.val_index), 4, 4).masked_fill(~masks[None], float("-inf"))
    whole = joint_loss(logits, batches[0][1].long(), masks, torch.ones(4))
    halves = [joint_loss(logits[s], batches[0][1][s].long(), masks, torch.ones(4))
              for s in (slice(0, 300), slice(300, None))]
    assert not torch.isclose(whole, (300 * halves[0] + (len(logits) - 300) * halves[1])
                             / len(logits))  # why one batch: per-box means do not pool


def test_a_fit_trains_on_one_thread_and_leaves_no_global_state(monkeypatch):
    """One intra-op thread inside (the weights would otherwise depend on the core count);
    the thread count and both of Lightning's seed variables are put back (PL_SEED_WORKERS
    stayed set after every fit)."""
    import os

    monkeypatch.delenv("PL_SEED_WORKERS", raising=False)
    monkeypatch.setenv("PL_GLOBAL_SEED", "11")
    original = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        with reproducible(3):
            assert torch.get_num_threads() == 1
            assert os.environ["PL_GLOBAL_SEED"] == "3" and os.environ["PL_SEED_WORKERS"] == "1"
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(original)
    assert os.environ["PL_GLOBAL_SEED"] == "11" and "PL_SEED_WORKERS" not in os.environ

"""train.py: configs compose (models, encoders, sweeps, SLURM), a shrunken end-to-end run
whose reloaded checkpoint reproduces its metrics, classical models and LOSO pretraining."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG, stratified_split
from ctxnet.features import DWTFeatures
from ctxnet.jobs import network_params
from ctxnet.jobs.train import ModelSpec, held_out_scores, train_subjects
from ctxnet.models import ENCODERS as REGISTRY
from ctxnet.models import CtxNetClassifier
from ctxnet.protocol import ProtocolConfig
from ctxnet.recognizers import ContextRecognizer
from tests.conftest import CONF, REPO

TINY = ["data.n_subjects=2", "data.n_trials=2", "data.trial_seconds=2"]
MODELS = sorted(p.stem for p in (CONF / "model").glob("*.yaml"))
ENCODERS = sorted(p.stem for p in (CONF / "encoder").glob("*.yaml"))


def composed(config_name="train", overrides=(), hydra_config=False):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name=config_name, overrides=list(overrides),
                       return_hydra_config=hydra_config)


@pytest.mark.parametrize("model", MODELS)
def test_model_configs_instantiate(model):
    cfg = composed(overrides=[f"model={model}"])
    estimator = instantiate(cfg.model)
    assert isinstance(estimator,
                      CtxNetClassifier if model.startswith("ctxnet") else ContextRecognizer)


@pytest.mark.parametrize("encoder", ENCODERS)
@pytest.mark.parametrize("config_name", ["train", "evaluate"])
def test_encoder_and_trainer_configs_reach_the_network(encoder, config_name):
    cfg = composed(config_name, [f"encoder={encoder}", "trainer.max_epochs=7", "trainer=gpu"]
                   if config_name == "train" else [f"encoder={encoder}", "trainer.max_epochs=7"])
    model = cfg.model if config_name == "train" else cfg.networks.ctxnet
    params = network_params(model, cfg.encoder, cfg.trainer)
    clf = CtxNetClassifier(**params)
    # A variant of a registered encoder (mlp_compact: the MLP, narrower) keeps its name.
    registered = next(name for name, spec in REGISTRY.items()
                      if cfg.encoder._target_.endswith(spec.build.__name__))
    assert encoder == registered or encoder.startswith(f"{registered}_")
    assert clf.encoder_name == registered and clf.max_epochs == 7
    # The encoder is the _target_ class with the config's keyword arguments.
    keywords = {k: v for k, v in cfg.encoder.items() if not k.startswith("_")}
    assert clf.encoder.keywords == keywords and clf.encoder_params is None
    assert clf.input_kind == REGISTRY[registered].input_kind
    if config_name == "train":
        assert params["trainer_params"]["accelerator"] == "gpu"


@pytest.mark.parametrize("override, message", [
    ("+model.max_epochs=5", r"^model.max_epochs is set by trainer.max_epochs: set it there"),
    ("+model.encoder=cnn1d", r"^model.encoder is set by the encoder group \(encoder=<name>"),
    ("+model.encoder_params={hidden:[8]}", r"^model.encoder_params is set by the encoder "),
    ("+model.trainer_params={max_epochs:5}", r"^model.trainer_params is set by the trainer "),
    ("+model.n_repeats=5", r"^model.n_repeats is set by protocol.n_repeats"),
    ("+model.random_state=3", r"^model.random_state is set by the protocol's seed"),
    ("+model.structure=signalset1", r"^model.structure is set by the structure group"),
])
def test_a_model_key_another_group_sets_is_refused(override, message):
    """Such keys used to be overridden without a word (max_epochs, encoder: the network
    got the trainer's 150 epochs and the MLP) or to collide in a bare TypeError
    (n_repeats, random_state: the cell passes its own)."""
    cfg = composed(overrides=[override])
    with pytest.raises(ValueError, match=message):
        network_params(cfg.model, cfg.encoder, cfg.trainer)
    evaluate = composed("evaluate", [override.replace("model.", "networks.ctxnet.")])
    with pytest.raises(ValueError, match=message.replace("model", "networks.ctxnet", 1)):
        network_params(evaluate.networks.ctxnet, evaluate.encoder, evaluate.trainer,
                       "networks.ctxnet.")
    # Without the groups (the Python API: a plain mapping), epochs and encoder are the
    # model's own keys.
    assert network_params({"max_epochs": 5, "encoder": "cnn1d"}) == {"max_epochs": 5,
                                                                      "encoder": "cnn1d"}


def test_sweep_composes_with_the_joblib_launcher():
    for encoder in ("mlp", "cnn1d", "tcn"):
        cfg = composed(overrides=[f"encoder={encoder}"], hydra_config=True)
        assert cfg.hydra.launcher._target_.endswith("JoblibLauncher")
        assert cfg.encoder._target_.endswith(REGISTRY[encoder].build.__name__)


def test_submitit_slurm_launcher_composes():
    cfg = composed(overrides=["hydra/launcher=submitit_slurm", "hydra.launcher.partition=gpu",
                              "pretrain=loso"], hydra_config=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_ == ("hydra_plugins.hydra_submitit_launcher.submitit_launcher."
                                 "SlurmLauncher")
    assert launcher.partition == "gpu" and launcher.timeout_min > 0
    assert cfg.pretrain.name == "loso"


def test_train_py_end_to_end_and_reloaded_checkpoint_reproduces_its_metrics(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "train.py", *TINY, "subjects=[A1]", "trainer.max_epochs=1",
         "encoder.hidden=[16]", "model.inner_folds=1", f"out_dir={out}"],
        cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    # One line per subject and training stage; no Lightning banner, bar or source line.
    lines = proc.stdout.splitlines()
    assert lines[0] == "A1: training ctxnet (octx) on 38 windows"
    assert lines[1].startswith("A1 selection 1/1: 1 epoch(s) (best val_loss ")
    assert lines[2].startswith("A1 final: 1 epoch(s)") and lines[3].startswith("A1: SqCov ")
    for noise in ("GPU available", "TPU available", "Tip:", "Trainer.fit", "Epoch 0"):
        assert noise not in proc.stdout + proc.stderr, noise
    assert all(line.startswith("warning: ") for line in proc.stderr.splitlines()), proc.stderr
    folder = out / "A1"
    for name in ("model.ckpt", "metrics.json", "metrics.csv", "curve.png",
                 "logs/final/metrics.csv", "logs/final/best.ckpt"):
        assert (folder / name).stat().st_size > 0, name
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["method"] == "octx" and metrics["n_evaluations"] == 160
    assert pd.read_csv(out / "metrics.csv").subject.tolist() == ["A1"]
    # The saved model, reloaded, scores the held-out split exactly as during training.
    clf = CtxNetClassifier.load(folder / "model.ckpt")
    source = SyntheticEMG(n_subjects=2, n_trials=2, trial_seconds=2, subjects=["A1"])
    windows = source.windows()
    X = DWTFeatures().fit_transform(windows.X)
    _, test = stratified_split(windows.y, 0.2, 0)
    structure = clf.structure_
    scores = held_out_scores(structure, clf, "octx", structure.sample_bindings(1, seed=0)[0],
                             X[test], windows.y[test], 20, 0)
    assert scores["sqcov"] == metrics["sqcov"] and scores["zo"] == metrics["zo"]
    # OCtx: the final network and the re-masked selection network, averaged.
    assert clf.member_heads_ == ["per_box", "shared"]
    # The Lightning checkpoint of the best epoch holds the same final network.
    lightning = torch.load(folder / "logs/final/best.ckpt", weights_only=False)["state_dict"]
    for key, value in clf.network_.members[0].state_dict().items():
        assert torch.equal(lightning[f"network.{key}"], value)


@pytest.fixture(scope="module")
def tiny():
    source = SyntheticEMG(n_subjects=2, n_trials=2, trial_seconds=2)
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    return source, structure


def test_classical_models_train_through_the_same_entry(tiny, tmp_path):
    source, structure = tiny
    frame = train_subjects(source, structure, DWTFeatures(), ModelSpec("nb"), "octx",
                           ProtocolConfig(n_repeats=5), tmp_path)
    assert frame.subject.tolist() == ["A1", "A2"] and (frame.n_evaluations == 160).all()
    assert (tmp_path / "A2" / "model.joblib").stat().st_size > 0
    assert frame.sqcov.between(0, 1).all()


def test_loso_pretraining_in_train_runs(tiny, tmp_path):
    source, structure = tiny
    target = SyntheticEMG(n_subjects=2, n_trials=2, trial_seconds=2, subjects=["A2"])
    spec = ModelSpec("ctxnet", {"encoder": "mlp", "encoder_params": {"hidden": [16]},
                                "max_epochs": 1}, {"max_epochs": 1})
    frame = train_subjects(target, structure, DWTFeatures(), spec, "rctx",
                           ProtocolConfig(n_repeats=5), tmp_path, pool_source=source)
    assert frame.pretrain.tolist() == ["loso"] and np.isfinite(frame.sqcov).all()
    assert (tmp_path / "A2" / "logs" / "pretrain" / "final" / "metrics.csv").exists()


@pytest.mark.slow
def test_local_sweep_runs_with_joblib(tmp_path):
    proc = subprocess.run(
        [sys.executable, "train.py", "-m", "encoder=mlp,tcn", *TINY, "subjects=[A1]",
         "trainer.max_epochs=1", "method=rctx", f"hydra.sweep.dir={tmp_path}",
         "hydra.launcher.n_jobs=1"],  # the joblib launcher, without worker start-up costs
        cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for job, encoder in enumerate(("mlp", "tcn")):
        metrics = json.loads((tmp_path / str(job) / "A1" / "metrics.json").read_text())
        assert metrics["encoder"] == encoder
        # Lines of parallel jobs say which job they come from.
        assert f"[job {job}] A1: training ctxnet (rctx)" in proc.stdout
        assert f"[job {job}] A1 final: 1 epoch(s)" in proc.stdout


def test_train_py_reads_signalset3_files(tmp_path):
    # `python train.py model=ctxnet data=signalset3 data.root=...` on files in that layout.
    root = tmp_path / "signalset3"
    SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2, force_levels=["low"]) \
        .write_signalset3(root)
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "train.py", "model=ctxnet", "data=signalset3", f"data.root={root}",
         "trainer.max_epochs=1", "encoder.hidden=[16]", "method=rctx", f"out_dir={out}"],
        cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    frame = pd.read_csv(out / "metrics.csv")
    assert frame.subject.tolist() == ["A1"] and frame.sqcov.between(0, 1).all()
    assert CtxNetClassifier.load(out / "A1" / "model.ckpt").binding_ is not None


@pytest.mark.parametrize("model", ["svl", "ctxnet"])
@pytest.mark.parametrize("method", ["foo", "RCtx"])
def test_an_unknown_method_is_refused_before_any_data_is_read(model, method, tmp_path):
    from ctxnet.jobs.train import run_training

    cfg = composed(overrides=[f"model={model}", f"method={method}", "data=contraction_intensity",
                              f"data.root={tmp_path / 'absent'}"])
    with pytest.raises(ValueError, match=rf"unknown method '{method}'; choose from plain, "
                                         r"rctx, octx \(lower case\)"):
        run_training(cfg, tmp_path / "out", model)
    assert not (tmp_path / "out").exists()


def test_recognizer_factories_check_the_method():
    from ctxnet.jobs.factory import ctxnet_recognizer, sklearn_recognizer

    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    for build in (lambda m: sklearn_recognizer("svl", m, structure, ProtocolConfig(), None),
                  lambda m: ctxnet_recognizer(m, structure, ProtocolConfig(), None)):
        with pytest.raises(ValueError, match="unknown method 'RCtx'"):
            build("RCtx")


@pytest.mark.parametrize("override, key", [("trainer.max_epochs=0", "trainer.max_epochs=0"),
                                           ("model.lr=0", "model.lr=0.0"),
                                           ("model.batch_size=0", "model.batch_size=0"),
                                           ("model.mixup=-1", "model.mixup=-1.0")])
def test_a_training_that_cannot_train_is_refused_before_any_work(override, key, tmp_path):
    from ctxnet.jobs.train import run_training

    cfg = composed(overrides=["model=ctxnet", override, "data=contraction_intensity",
                              f"data.root={tmp_path / 'absent'}"])
    with pytest.raises(ValueError, match=rf"^{key}: must be"):
        run_training(cfg, tmp_path / "out", "ctxnet")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("fraction", [0, 1.5, -0.2, "abc"])
def test_test_fraction_outside_zero_one_is_refused_before_any_work(fraction, tmp_path):
    from ctxnet.jobs.train import run_training

    cfg = composed(overrides=["model=svl", f"test_fraction={fraction}",
                              "data=contraction_intensity", f"data.root={tmp_path / 'absent'}"])
    shown = repr(fraction) if isinstance(fraction, str) else fraction  # "abc": a TypeError
    with pytest.raises(ValueError, match=rf"test_fraction={shown}: must be in \(0, 1\)"):
        run_training(cfg, tmp_path / "out", "svl")


@pytest.mark.parametrize("override, message", [
    ("protocol.n_repeats=0", "protocol.n_repeats=0: must be"),
    ("data.step_ms=0", "step_ms"),
    ("subjects=[A7]", "unknown subject 'A7'"),
    ("subjects=[A1,A1]", "subject 'A1' selected twice"),
])
def test_a_refused_training_leaves_no_run_record(override, message, tmp_path):
    """The record was written before the data and protocol settings were checked, so a
    refused run left run.json behind (and its corrected rerun had to pass it)."""
    from hydra.errors import InstantiationException  # the data source's refusal, wrapped

    from ctxnet.jobs.train import run_training

    cfg = composed(overrides=["model=nb", "data.n_subjects=2", "data.n_trials=2",
                              "data.trial_seconds=2", override])
    with pytest.raises((ValueError, InstantiationException), match=message):
        run_training(cfg, tmp_path / "out", "nb")
    assert not (tmp_path / "out" / "run.json").exists()


def test_dense_windows_over_overlapping_windows_are_refused_before_any_data(tmp_path):
    """evaluate.py refused it up front; train.py read the data, wrote run.json and failed
    at the first fit."""
    from ctxnet.jobs.train import run_training

    cfg = composed(overrides=["model=ctxnet_dense", "data.step_ms=250",
                              "data=contraction_intensity", f"data.root={tmp_path / 'absent'}"])
    with pytest.raises(ValueError, match=r"data.step_ms=250 is below data.window_ms=.* and "
                                         r"model.dense_step would cut dense windows"):
        run_training(cfg, tmp_path / "out", "ctxnet_dense")
    assert not (tmp_path / "out").exists()


def test_a_tiny_test_part_is_said(tiny, tmp_path):
    source, structure = tiny
    with pytest.warns(UserWarning, match=r"subject A1: test_fraction=0.01 leaves 1 held-out "
                                         r"window\(s\) of class"):
        train_subjects(source, structure, DWTFeatures(), ModelSpec("nb"), "rctx",
                       ProtocolConfig(n_repeats=2), tmp_path, test_fraction=0.01)


def test_a_missing_launcher_plugin_names_the_extra_to_install():
    import importlib.util

    if importlib.util.find_spec("hydra_plugins.hydra_submitit_launcher") is not None:
        pytest.skip("hydra-submitit-launcher is installed here")
    proc = subprocess.run([sys.executable, "train.py", "-m", "hydra/launcher=submitit_slurm"],
                          cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "pip install 'ctxnet[slurm]'" in proc.stderr


def test_a_class_missing_from_the_held_out_part_is_named(tmp_path):
    from ctxnet.jobs.train import train_subject
    from ctxnet.protocol import subject_inputs

    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    part = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=2).windows()
    protocol = ProtocolConfig(cv="repetitions", n_repeats=2)
    _, held = stratified_split(part.y, 0.2, protocol.seed, part.repetition)
    keep = ~(np.isin(part.repetition, np.unique(part.repetition[held])) & (part.y == 5))
    part = part.subset(keep)
    with pytest.raises(ValueError, match=rf"subject A1: the held-out part has no window of "
                                         rf"class '{part.class_names[5]}'"):
        train_subject(structure, subject_inputs(DWTFeatures(), part.X), part.y, "A1",
                      ModelSpec("nb"), "rctx", protocol, tmp_path, groups=part.repetition,
                      class_names=part.class_names)


def test_an_out_dir_of_another_training_is_refused_before_any_work(tmp_path):
    from ctxnet.jobs.train import run_training

    out = tmp_path / "out"
    small = ["model=nb", *TINY, "protocol.n_repeats=2"]
    run_training(composed(overrides=[*small, "subjects=[A1]"]), out, "nb")
    record = json.loads((out / "run.json").read_text())
    assert record["method"] == "octx" and "subjects" not in record["data"]
    run_training(composed(overrides=[*small, "subjects=[A2]"]), out, "nb")  # same settings
    assert (out / "A2" / "model.joblib").exists()
    assert list(pd.read_csv(out / "metrics.csv").subject) == ["A1", "A2"]  # both runs'
    before = (out / "A1" / "metrics.json").read_bytes()
    with pytest.raises(ValueError, match=r"run\.json: this out_dir holds results of other "
                                         r"settings \(method: 'octx' -> 'rctx'\)"):
        run_training(composed(overrides=[*small, "method=rctx"]), out, "nb")
    assert (out / "A1" / "metrics.json").read_bytes() == before
    (out / "run.json").unlink()
    with pytest.raises(ValueError, match=r"holds a metrics\.csv but no run\.json"):
        run_training(composed(overrides=small), out, "nb")


def test_a_run_that_failed_before_any_result_does_not_block_the_corrected_one(tmp_path):
    from ctxnet.jobs.train import run_training

    out = tmp_path / "out"
    small = ["model=nb", *TINY, "protocol.n_repeats=2", "subjects=[A1]"]
    with pytest.raises(ValueError, match="nope"):
        run_training(composed(overrides=[*small, "data.classes=[nope]"]), out, "nb")
    assert not (out / "run.json").exists()  # refused before the record (session 29)
    # a record beside no result (a run that failed after it) yields too
    run_training(composed(overrides=[*small, "protocol.n_repeats=3"]), out, "nb")
    (out / "A1" / "metrics.json").unlink()
    run_training(composed(overrides=small), out, "nb")  # other settings: accepted
    assert (out / "A1" / "metrics.json").exists()
    assert json.loads((out / "run.json").read_text())["protocol"]["n_repeats"] == 2


def test_pretraining_a_classical_model_is_refused(tmp_path):
    from ctxnet.jobs.train import run_training

    cfg = composed(overrides=["model=svl", "pretrain=loso", "data.n_subjects=2"])
    with pytest.raises(ValueError, match=r"^pretrain=loso pretrains a network's encoder; "
                                         r"model=svl has none"):
        run_training(cfg, tmp_path / "out", model_choice="svl")
    assert not (tmp_path / "out").exists()


def test_a_scikit_learn_model_refuses_model_keys_it_does_not_read(tmp_path):
    """train.py model=nb +model.inner_folds=7 trained and read nothing of it."""
    from ctxnet.jobs.train import run_training

    cfg = composed(overrides=["model=nb", "+model.inner_folds=7", "data=contraction_intensity",
                              f"data.root={tmp_path / 'absent'}"])
    with pytest.raises(ValueError, match=r"model.inner_folds is not a setting of model=nb .*"
                                         r"protocol.inner_folds\); drop it"):
        run_training(cfg, tmp_path / "out", "nb")

"""Every config composes and instantiates (configs mirror code)."""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

from ctxnet.boxes import BoxStructure
from ctxnet.data import Source
from ctxnet.jobs.summary import format_summary, summarise
from tests.conftest import CONF

DATA = sorted(p.stem for p in (CONF / "data").glob("*.yaml"))
STRUCTURES = sorted(p.stem for p in (CONF / "structure").glob("*.yaml"))
CLASSIFIERS = sorted(p.stem for p in (CONF / "classifier").glob("*.yaml"))
FEATURES = sorted(p.stem for p in (CONF / "features").glob("*.yaml"))


def composed(config_name="evaluate", overrides=()):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name=config_name, overrides=list(overrides))


@pytest.mark.parametrize("name", DATA)
def test_data_configs_instantiate(name):
    cfg = composed(overrides=[f"data={name}", "data.root=/somewhere"] if "synthetic" not in name
                   else [f"data={name}"])
    source = instantiate(cfg.data)
    assert isinstance(source, Source)
    assert source.subjects is None  # the top-level `subjects` default


def test_top_level_subjects_reach_the_data_source():
    cfg = composed(overrides=["subjects=[A2,A3]"])
    assert instantiate(cfg.data).subjects == ["A2", "A3"]


@pytest.mark.parametrize("name", STRUCTURES)
def test_structure_configs_build(name):
    cfg = composed(overrides=[f"structure={name}"])
    structure = BoxStructure.from_dict(cfg.structure)
    assert structure.n_feasible() > 0


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_classifier_configs_instantiate(name):
    with initialize_config_dir(config_dir=str(CONF / "classifier"), version_base="1.3"):
        model = instantiate(compose(config_name=name))
    assert hasattr(model, "fit") and hasattr(model, "predict")


@pytest.mark.parametrize("name", FEATURES)
def test_feature_configs_instantiate(name):
    cfg = composed(overrides=[f"features={name}"])
    assert hasattr(instantiate(cfg.features), "transform")


def test_protocol_config_instantiates():
    cfg = composed()
    protocol = instantiate(cfg.protocol)
    assert protocol.n_folds == 10 and protocol.n_repeats == 20 and protocol.inner_folds == 3


def test_summary_main_job():
    cfg = composed("summary", ["data.n_subjects=2", "data.n_trials=2", "data.trial_seconds=2"])
    source = instantiate(cfg.data)
    rows = summarise(source, instantiate(cfg.features))
    assert [r["subject"] for r in rows] == ["A1", "A2"]
    assert rows[0]["feature_shape"] == (6 * 2 * 4, 192)
    text = format_summary(source.name, source.fs, list(rows[0]["counts"]), rows)
    assert "| A2 | 8 | 8 | 8 | 8 | 8 | 8 | 48 x 1000 x 8 | 48 x 192 |" in text


# -- one set of defaults: the configs hold the code's own defaults ----------------------------
def test_ctxnet_model_config_equals_the_wrapper_defaults():
    from ctxnet.jobs import network_params
    from ctxnet.models import CtxNetClassifier

    node = composed("train").model
    defaults = CtxNetClassifier().get_params()
    params = network_params(node)
    assert params, "conf/model/ctxnet.yaml sets no parameter"
    for key, value in params.items():
        assert key in defaults, f"conf/model/ctxnet.yaml: {key} is no CtxNetClassifier parameter"
        if key == "optimizer":  # a Hydra partial of the default partial's class and keywords
            assert value.func is defaults[key].func and not value.args
            assert value.keywords == defaults[key].keywords
        else:
            assert value == defaults[key], f"conf/model/ctxnet.yaml: {key}={value!r}, " \
                                           f"the wrapper's default is {defaults[key]!r}"


def test_trainer_config_equals_the_training_defaults():
    from ctxnet.models import TrainSettings
    from ctxnet.models.training import TRAINER_DEFAULTS

    trainer = dict(composed("train", ["trainer=default"]).trainer)
    trainer.pop("enable_progress_bar")  # a Trainer argument, not a training default
    expected = {k: v for k, v in TRAINER_DEFAULTS.items() if k != "enable_progress_bar"}
    assert trainer == {"max_epochs": TrainSettings.max_epochs, **expected}
    with initialize_config_dir(config_dir=str(CONF / "trainer"), version_base="1.3"):
        assert dict(compose(config_name="default")) == {
            "max_epochs": TrainSettings.max_epochs, **TRAINER_DEFAULTS}


def test_protocol_and_detector_configs_equal_their_dataclasses():
    from dataclasses import asdict

    from ctxnet.online import DetectorConfig
    from ctxnet.protocol import ProtocolConfig

    protocol = instantiate(composed().protocol, search_params={})
    assert protocol == ProtocolConfig()
    detector = composed("replay").online.detector
    assert dict(detector) == asdict(DetectorConfig())


@pytest.mark.parametrize("override, key", [("protocol.n_folds=ten", "n_folds"),
                                           ("protocol.reuse=maybe", "reuse"),
                                           ("protocol.n_fold=3", "n_fold")])
def test_a_wrong_protocol_setting_fails_at_composition_naming_the_key(override, key):
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException, match=key):
        composed(overrides=[override])


def test_a_wrong_online_setting_fails_at_composition_naming_the_key():
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException, match="on_ratio"):
        composed("replay", ["online.detector.on_ratio=high"])
    with pytest.raises(ConfigCompositionException, match="reject_below"):
        composed("replay", ["online.controller.reject_below=often"])


def test_every_data_config_shares_the_selection_defaults():
    shared = {"subjects", "classes", "n_channels", "step_ms", "nonfinite"}
    for name in DATA:
        text = (CONF / "data" / f"{name}.yaml").read_text()
        assert "/data_selection@_here_: default" in text
        assert not any(f"\n{key}:" in text for key in shared - {"n_channels"}), name
        cfg = composed(overrides=[f"data={name}", "data.root=/x"] if "synthetic" not in name
                       else [f"data={name}"])
        assert shared <= set(cfg.data), name


# -- --help: what the entry point does, its main options and only the groups it uses -------
HELP = {"train": ["train.py"], "evaluate": ["evaluate.py"],
        "replay": ["-m", "ctxnet.jobs.replay"], "summary": ["-m", "ctxnet.jobs.summary"]}


@pytest.mark.parametrize("name", sorted(HELP))
def test_help_says_what_it_does_and_lists_only_the_groups_it_uses(name):
    import subprocess
    import sys

    import yaml

    from tests.conftest import REPO

    proc = subprocess.run([sys.executable, *HELP[name], "--help"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    text = proc.stdout
    command = HELP[name][0] if len(HELP[name]) == 1 else f"python -m {HELP[name][1]}"
    assert text.splitlines()[0].startswith(f"{command}: "), text[:200]
    assert "== Main options ==" in text and "powered by Hydra" not in text
    section = text.split("== Config groups it uses (group=option) ==")[1].split("\n\n")[0]
    listed = dict(line.split(": ", 1) for line in section.strip().splitlines())
    defaults = yaml.safe_load((CONF / f"{name}.yaml").read_text())["defaults"]
    used = {next(iter(d)).split("@")[0] for d in defaults if isinstance(d, dict)
            and not next(iter(d)).startswith(("override", "hydra"))}
    used.discard("replay_data")  # chosen by data=..., not by the user
    assert {group.split("@")[0] for group in listed} == used
    for group, options in listed.items():
        files = {p.stem for p in (CONF / group.split("@")[0]).glob("*.yaml")} - {"schema"}
        assert set(options.split(", ")) <= files, group
        if "@" not in group and not (name == "replay" and group == "data"):
            assert set(options.split(", ")) == files, f"{name} --help: {group} is incomplete"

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

"""LOSO pretraining in the jobs (ctxnet.jobs.pretraining): evaluate.py pretrain=loso, its
per-subject factories, what it never sees and what it refuses."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import torch
from hydra import compose, initialize_config_dir

from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG
from ctxnet.features import TimeDomainFeatures
from ctxnet.jobs import RecognizerFactory
from ctxnet.jobs.evaluate import run_evaluation
from ctxnet.jobs.pretraining import LosoFactories, pretrain_settings
from ctxnet.protocol import ProtocolConfig
from tests.conftest import CONF

NET = {"encoder": "mlp", "encoder_params": {"hidden": [8]}, "max_epochs": 1, "patience": None}
PRETRAIN = {"max_epochs": 2, "patience": None, "batch_size": 32}
SOURCE = {"n_subjects": 3, "n_trials": 2, "trial_seconds": 2}


def composed(*overrides):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose("evaluate", list(overrides))


def test_the_pretraining_never_sees_the_target_subject():
    """A1's encoder is the same whether A1 is in the pool or not: its windows are dropped
    before anything (features, standardisation, training) happens."""
    states = []
    for subjects in (None, ["A2", "A3"]):
        factories = LosoFactories(RecognizerFactory({"ctxnet": NET}), PRETRAIN,
                                  SyntheticEMG(**SOURCE, subjects=subjects), TimeDomainFeatures(),
                                  seed=3, verbose=False)
        states.append(factories("A1").networks["ctxnet"]["pretrained_encoder"])
    assert states[0].keys() == states[1].keys()
    assert all(torch.equal(states[0][k], states[1][k]) for k in states[0])
    # Another target gets another encoder (it is trained on other subjects).
    other = factories("A2").networks["ctxnet"]["pretrained_encoder"]
    assert not all(torch.equal(states[0][k], other[k]) for k in other)


def test_the_scikit_learn_models_are_left_as_they_are():
    factory = RecognizerFactory({"ctxnet": NET})
    loso = LosoFactories(factory, PRETRAIN, SyntheticEMG(**SOURCE), TimeDomainFeatures(),
                         verbose=False)
    made = loso("A3")
    assert "pretrained_encoder" not in factory.networks["ctxnet"]  # the template is kept
    assert {k: v for k, v in made.networks["ctxnet"].items() if k != "pretrained_encoder"} == NET
    protocol = ProtocolConfig()
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    for method in ("plain", "octx"):
        ours, theirs = (f("svl", method, structure, protocol, (0, 1, 2, 3, 4, 5))
                        for f in (made, factory))
        assert type(ours) is type(theirs) and ours.get_params() == theirs.get_params()
    # Asked for scikit-learn cells only (a resume), nothing is pretrained.
    assert "pretrained_encoder" not in loso("A3", ["svl"]).networks["ctxnet"]


@pytest.mark.parametrize("node, expected", [
    ({"name": "none"}, None), ({"name": "loso", "max_epochs": 5}, {"max_epochs": 5})])
def test_the_pretrain_group_becomes_settings(node, expected):
    from omegaconf import OmegaConf

    assert pretrain_settings(OmegaConf.create(node)) == expected


@pytest.mark.parametrize("overrides, message", [
    (["pretrain.name=lopo"], "pretrain='lopo' is unknown; choose pretrain=none or pretrain=loso"),
    (["classifiers=[nb]"], "pretrain=loso pretrains networks, but classifiers=['nb'] names none"),
    (["classifiers=[ctxnet]", "model@networks.ctxnet=ctxnet_inputs"],
     "pretrain=loso pretrains one encoder per input set, but networks.ctxnet.features has "
     "candidate sets ['dwt_td', 'td'] and none asks for it"),
    # The pretraining's own settings, named as the pretrain key that set them (a candidate
    # network's pretraining too), not as the network's model key.
    (["classifiers=[ctxnet]", "pretrain.lr=-1"], "pretrain.lr=-1.0: must be > 0"),
    (["classifiers=[ctxnet]", "model@networks.ctxnet=ctxnet_loso", "pretrain.patience=0"],
     "pretrain.patience=0: must be null or >= 1"),
    (["classifiers=[ctxnet]", "+pretrain.lrate=0.1"], "pretrain.lrate is not a CtxNet setting"),
])
def test_settings_it_cannot_use_are_refused_before_any_work(tmp_path, overrides, message):
    cfg = composed("data.n_subjects=2", "pretrain=loso", "methods=[octx]",
                   f"out_dir={tmp_path / 'out'}", *overrides)
    with pytest.raises(ValueError, match="^" + message.replace("[", r"\[").replace("(", r"\(")):
        run_evaluation(cfg)
    assert not (tmp_path / "out").exists()


def test_evaluate_pretrains_each_subject_once_records_it_and_resumes(tmp_path, monkeypatch):
    import ctxnet.protocol.experiment as experiment

    calls, given, seen = [], [], []
    original, pool = LosoFactories.encoder_state, experiment.evaluate_subjects

    def counted(self, params, subject):
        calls.append(subject)
        given.append(original(self, params, subject))
        return given[-1]

    def evaluated(parts, *args, **kwargs):  # what encoder the cells of each subject get
        seen.extend(p.make_recognizer.networks.get("ctxnet", {}).get("pretrained_encoder")
                    for p in parts)
        return pool(parts, *args, **kwargs)

    monkeypatch.setattr(LosoFactories, "encoder_state", counted)
    monkeypatch.setattr(experiment, "evaluate_subjects", evaluated)
    out = tmp_path / "run"
    overrides = ["data.n_subjects=3", "data.n_trials=3", "data.trial_seconds=4",
                 "subjects=[A1,A2]", "classifiers=[ctxnet]", "methods=[plain,rctx]",
                 "model@networks.ctxnet=ctxnet_td", "networks.ctxnet.n_members=1",
                 "networks.ctxnet.dense_step=null", "networks.ctxnet.final_epochs=2",
                 "encoder.hidden=[8]", "trainer.max_epochs=2", "pretrain=loso",
                 "pretrain.max_epochs=2", "protocol.n_folds=3", "protocol.n_repeats=5",
                 "n_jobs=2", f"out_dir={out}"]  # the encoders go to worker processes
    results = run_evaluation(composed(*overrides))
    assert calls == ["A1", "A2"]  # once per subject, not per fold or method
    assert all(a is b for a, b in zip(seen, given, strict=True))  # the cells start from them
    assert len(results) == 2 * 2 * 3 and results.sqcov.between(0, 1).all()
    recorded = json.loads((out / "run.json").read_text())
    assert recorded["networks"]["ctxnet"]["pretrain"]["max_epochs"] == 2
    again = run_evaluation(composed(*overrides))  # every cell done: nothing pretrained again
    assert calls == ["A1", "A2"]
    pd.testing.assert_frame_equal(again.drop(columns="fit_seconds"),
                                  results.drop(columns="fit_seconds"))
    # The same network without pretraining is another setting; scikit-learn cells join.
    plain = [o for o in overrides if not o.startswith("pretrain")]
    with pytest.raises(ValueError, match="networks.ctxnet.pretrain"):
        run_evaluation(composed(*plain))
    run_evaluation(composed(*plain, "classifiers=[nb]"))
    assert calls == ["A1", "A2"] and seen[2:] == [None, None]


def test_train_py_refuses_pretraining_a_network_with_candidate_sets(tmp_path):
    from ctxnet.jobs.train import run_training

    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train", ["model=ctxnet_inputs", "pretrain=loso", "data.n_subjects=2"])
    with pytest.raises(ValueError, match=r"^pretrain=loso in train.py pretrains one input set, "
                                         r"but model.features has candidate sets"):
        run_training(cfg, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_only_the_candidates_that_ask_for_it_get_a_pretrained_encoder():
    td = TimeDomainFeatures()
    net = {**NET, "features": {"td": td, "td_loso": {"features": td, "mixup": 0.2,
                                                     "pretrained_encoder": "loso"}}}
    made = LosoFactories(RecognizerFactory({"ctxnet": net}), PRETRAIN, SyntheticEMG(**SOURCE),
                         td, verbose=False)("A1").networks["ctxnet"]
    assert made["features"]["td"] is td and "pretrained_encoder" not in made
    loso = made["features"]["td_loso"]
    assert loso["mixup"] == 0.2 and loso["features"] is td
    assert all(isinstance(v, torch.Tensor) for v in loso["pretrained_encoder"].values())


def test_a_loso_candidate_without_pretraining_is_refused_before_any_work(tmp_path):
    cfg = composed("data.n_subjects=2", "classifiers=[ctxnet]", "methods=[octx]",
                   "model@networks.ctxnet=ctxnet_loso", f"out_dir={tmp_path / 'out'}")
    with pytest.raises(ValueError, match=r"^networks.ctxnet: features.td_loso: "
                                         r"pretrained_encoder='loso' is filled in by LOSO"):
        run_evaluation(cfg)
    assert not (tmp_path / "out").exists()


def test_settings_of_the_choice_stay_out_of_the_pretraining():
    """input_folds (compare the candidates on k selection folds) belongs to the fit's input
    choice: the one-network pretraining must not be refused for it."""
    td = TimeDomainFeatures()
    net = {**NET, "input_folds": 1,
           "features": {"td": td, "td_loso": {"features": td, "pretrained_encoder": "loso"}}}
    made = LosoFactories(RecognizerFactory({"ctxnet": net}), PRETRAIN, SyntheticEMG(**SOURCE),
                         td, verbose=False)("A1").networks["ctxnet"]
    assert made["input_folds"] == 1
    assert isinstance(made["features"]["td_loso"]["pretrained_encoder"], dict)


TD = {"_target_": "ctxnet.features.TimeDomainFeatures"}
LOSO_CANDIDATES = {"td": TD,  # the repetition-wise loso candidate, and one entered anywhere
                   "td_rep": {"features": TD, "pretrained_encoder": "loso",
                              "validation": "repetitions"},
                   "td_any": {"features": TD, "pretrained_encoder": "loso"}}


def test_a_candidate_the_runs_validation_leaves_out_is_not_pretrained(monkeypatch):
    """Under window CV a loso candidate entered under repetition-wise validation only is
    never fitted: pretraining it would cost a training per subject for nothing, and the
    fit, which leaves it out, does not ask for its weights."""
    from hydra.utils import instantiate

    from ctxnet.models import CtxNetClassifier

    pretrained, original = [], LosoFactories.encoder_state

    def counted(self, params, subject):
        pretrained.append(params["features"])
        return original(self, params, subject)

    monkeypatch.setattr(LosoFactories, "encoder_state", counted)
    net = {**NET, "features": instantiate(LOSO_CANDIDATES), "binding": "optimised",
           "structure": str(CONF / "structure" / "signalset3.yaml"), "inner_folds": 2}
    factory = RecognizerFactory({"ctxnet": net})
    source = SyntheticEMG(**SOURCE)
    for cv, expected in (("windows", ["td_any"]), ("repetitions", ["td_rep", "td_any"])):
        pretrained.clear()
        made = LosoFactories(factory, PRETRAIN, source, TimeDomainFeatures(), verbose=False,
                             cv=cv)("A1")
        assert len(pretrained) == len(expected)
        features = made.networks["ctxnet"]["features"]
        filled = [n for n in features if isinstance(
            features[n], dict) and not isinstance(features[n].get("pretrained_encoder"), str)]
        assert filled == expected
    windows = source.windows().for_subject("A1")
    made = LosoFactories(factory, PRETRAIN, source, TimeDomainFeatures(), verbose=False,
                         cv="windows")("A1")
    fitted = CtxNetClassifier(**made.networks["ctxnet"]).fit(windows.X, windows.y)
    assert fitted.input_choice_.name in ("td", "td_any")  # td_rep was left out
    only = {"td": TD, "td_rep": LOSO_CANDIDATES["td_rep"]}
    with pytest.raises(ValueError, match=r"and none entered under protocol.cv=windows asks"):
        LosoFactories(RecognizerFactory({"ctxnet": {**net, "features": instantiate(only)}}),
                      PRETRAIN, source, TimeDomainFeatures(), verbose=False, cv="windows")


def test_a_candidate_network_with_the_joint_ensemble_pretrains():
    """ensemble_inputs joins the candidates' networks in the fine-tune's ensemble: the
    one-network pretraining (one input set, no candidates) leaves it out, as it leaves
    out the other fine-tune-only settings."""
    from ctxnet.models.pretrain import FINE_TUNE_ONLY, pretraining_classifier

    td = TimeDomainFeatures()
    for joint in (True, "inner"):
        net = {**NET, "ensemble_inputs": joint,
               "features": {"td": td, "td_loso": {"features": td, "pretrained_encoder": "loso"}}}
        made = LosoFactories(RecognizerFactory({"ctxnet": net}), PRETRAIN,
                             SyntheticEMG(**SOURCE), td, verbose=False)("A1").networks["ctxnet"]
        assert made["ensemble_inputs"] == joint
        assert isinstance(made["features"]["td_loso"]["pretrained_encoder"], dict)
    pool = pretraining_classifier({**NET, **dict.fromkeys(FINE_TUNE_ONLY, "x"), "features": td})
    assert pool.get_params()["ensemble_inputs"] is False and pool.features is None
    assert pool.binding == "plain" and pool.log_scale is False

"""CtxNet's input feature set chosen by OCtx's inner validation (ctxnet.models.inputs)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures, TDPSDFeatures, TimeDomainFeatures
from ctxnet.jobs import RecognizerFactory
from ctxnet.models import CtxNetClassifier, selection, stages
from ctxnet.models.inputs import InputChoice, choose_inputs
from ctxnet.models.network import batched_logits, remask
from ctxnet.models.octx import choose_binding_masked
from ctxnet.protocol import ProtocolConfig, evaluate_subject, outer_folds, subject_inputs
from ctxnet.protocol.cells import choice_columns
from tests.conftest import CONF
from tests.test_ctxnet_training_data import STRUCTURE, composed_ctxnet, tiny


@pytest.fixture(scope="module")
def windows():
    w = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2, seed=3).windows()
    return w.subset(w.y < 6)


def same_weights(a: CtxNetClassifier, b: CtxNetClassifier) -> bool:
    first, second = a.network_.state_dict(), b.network_.state_dict()
    return first.keys() == second.keys() and all(torch.equal(first[k], second[k]) for k in first)


def test_the_candidate_with_the_best_inner_sqcov_wins_and_fits_as_if_alone(windows, tmp_path):
    alone = {name: tiny(features=extractor).fit(windows.X, windows.y)
             for name, extractor in (("dwt", DWTFeatures()), ("td", TimeDomainFeatures()))}
    both = tiny(features={"dwt": DWTFeatures(), "td": TimeDomainFeatures()})
    both.fit(windows.X, windows.y)
    scores = {name: clf.choice_.score for name, clf in alone.items()}
    winner = max(scores, key=lambda name: (scores[name], name == "dwt"))  # ties: the first
    choice = both.input_choice_
    assert choice.name == winner and set(choice.scores) == set(scores)
    for name, score in choice.scores.items():  # a stopped candidate: the score it lost to
        assert score == scores[name] if name not in choice.stopped else scores[name] <= score
    assert type(both.features_) is type(alone[winner].features_)
    assert both.binding_ == alone[winner].binding_ and same_weights(both, alone[winner])
    reloaded = CtxNetClassifier.load(both.save(tmp_path / "inputs.ckpt"))
    assert type(reloaded.features) is type(alone[winner].features)  # the chosen set loads
    assert np.array_equal(reloaded.box_proba(windows.X), both.box_proba(windows.X))


def test_ensemble_inputs_adds_the_other_candidates_selection_networks(windows, tmp_path):
    extractors = {"dwt": DWTFeatures(), "td": TimeDomainFeatures()}
    alone = {name: tiny(features=e).fit(windows.X, windows.y) for name, e in extractors.items()}
    joint = tiny(features=dict(extractors), ensemble_inputs=True).fit(windows.X, windows.y)
    winner = joint.input_choice_.name
    loser = next(name for name in extractors if name != winner)
    won, lost = alone[winner], alone[loser]
    n_won = len(won.member_heads_)
    n_lost = len(joint.member_heads_) - n_won  # all selection folds, or those before a stop
    assert joint.binding_ == won.binding_ and joint.member_heads_[:n_won] == won.member_heads_
    assert 1 <= n_lost <= 2 and joint.member_heads_[n_won:] == ["shared"] * n_lost
    width = {name: clf.input_shape_[0] for name, clf in alone.items()}
    assert joint.member_columns_ == ([(0, width[winner])] * n_won
                                     + [(width[winner], sum(width.values()))] * n_lost)
    # the mean in probability of the winner's members and the loser's selection networks
    # (those of its fit alone: every candidate starts from the same seed), re-masked
    masks = joint.network_.masks
    members = zip(lost.network_.members, lost.member_heads_, strict=True)
    selection = [remask(m, masks) for m, head in members if head == "shared"][:n_lost]
    objects = lost.features_.transform(windows.X).astype(np.float32)
    lost_sum = sum(torch.softmax(batched_logits(net, objects), dim=-1) for net in selection)
    expected = (won.box_proba(windows.X) * n_won + lost_sum.numpy()) / (n_won + n_lost)
    proba = joint.box_proba(windows.X)
    assert np.allclose(proba, expected, atol=1e-6)
    assert not np.allclose(proba, won.box_proba(windows.X), atol=1e-3)
    reloaded = CtxNetClassifier.load(joint.save(tmp_path / "joint.ckpt"))
    assert reloaded.member_columns_ == joint.member_columns_ and not reloaded.ensemble_inputs
    assert np.array_equal(reloaded.box_proba(windows.X), proba)


def selection_logits(clf: CtxNetClassifier, X):
    """``train_logits`` of a fit's selection networks (its shared members), all classes."""
    members = zip(clf.network_.members, clf.member_heads_, strict=True)
    networks = [m for m, head in members if head == "shared"]
    objects = clf.features_.transform(X).astype(np.float32)
    return lambda train, val, fold: torch.softmax(
        batched_logits(networks[fold], objects[val], masked=False)[:, 0, :], dim=-1)


def test_ensemble_inputs_inner_scores_the_joint_ensemble_on_the_inner_folds(windows):
    extractors = {"dwt": DWTFeatures(), "td": TimeDomainFeatures()}
    alone = {name: tiny(features=e).fit(windows.X, windows.y) for name, e in extractors.items()}
    without = tiny(features=dict(extractors)).fit(windows.X, windows.y)
    inner = tiny(features=dict(extractors), ensemble_inputs="inner").fit(windows.X, windows.y)
    choice = inner.input_choice_
    assert choice.joint == (choice.name, *(n for n in extractors if n != choice.name))
    probs = [selection_logits(alone[name], windows.X) for name in choice.joint]
    expected = choose_binding_masked(
        inner.structure_, windows.y,
        lambda *split: torch.log((probs[0](*split) + probs[1](*split)) / 2),
        inner_folds=2, n_repeats=3, random_state=0)
    assert choice.joint_score == pytest.approx(expected.score, abs=1e-12)
    assert choice.joined == (expected.score > without.choice_.score)
    if not choice.joined:  # the fit without the option, exactly
        assert same_weights(inner, without) and inner.choice_ == without.choice_
        assert choice_columns(inner)["inputs"] == choice.name
    assert choice_columns(inner)["input_scores"].endswith(f"{'+'.join(choice.joint)}="
                                                          f"{choice.joint_score:.6f}")


def test_a_joint_ensemble_that_scores_higher_joins_with_its_binding(windows, monkeypatch):
    search = selection.choose_binding_masked

    def favour_the_joint(structure, y, train_logits, **kw):
        found = search(structure, y, train_logits, **kw)
        if train_logits.__name__ == "joint_logits":  # another feasible binding, perfect
            other = next(b for b in structure.sample_bindings(10, seed=1) if b != found.binding)
            chosen.append(other)
            return replace(found, binding=other, score=1.0)
        return found

    chosen = []

    monkeypatch.setattr(selection, "choose_binding_masked", favour_the_joint)
    clf = tiny(features={"dwt": DWTFeatures(), "td": TimeDomainFeatures()},
               ensemble_inputs="inner").fit(windows.X, windows.y)
    assert clf.input_choice_.joined and clf.choice_.score == 1.0
    assert clf.binding_ == clf.choice_.binding == chosen[0] and clf.member_columns_ is not None
    assert choice_columns(clf)["inputs"] == "+".join(clf.input_choice_.joint)


def test_a_later_candidate_is_told_the_score_to_beat_and_may_stop():
    seen = []

    def select(name, extractor, to_beat):
        seen.append((name, to_beat))
        return {"a": (0.9, "state a"), "b": None, "c": (0.95, "state c")}[name]

    choice, state = choose_inputs({"a": 1, "b": 2, "c": 3}, select, seed=0)
    assert seen == [("a", None), ("b", 0.9), ("c", 0.9)]
    assert choice == InputChoice("c", {"a": 0.9, "b": 0.9, "c": 0.95}, ("b",))
    assert state == "state c"
    tie, _ = choose_inputs({"a": 1, "c": 3}, lambda n, e, t: (0.9, n), seed=0)
    assert tie.name == "a" and tie.stopped == ()  # ties keep the first


def test_one_candidate_is_the_same_fit_as_the_extractor_itself(windows):
    one = tiny(features={"td": TimeDomainFeatures()}).fit(windows.X, windows.y)
    plain = tiny(features=TimeDomainFeatures()).fit(windows.X, windows.y)
    assert same_weights(one, plain) and one.input_choice_.name == "td"
    assert plain.input_choice_ is None


def test_input_folds_compares_on_the_first_folds_and_the_winner_fits_as_if_alone(windows,
                                                                              monkeypatch):
    extractors = {"dwt": DWTFeatures(), "td": TimeDomainFeatures()}
    names, train = [], stages.train_network
    monkeypatch.setattr(stages, "train_network",
                        lambda *args, **kw: names.append(args[6]) or train(*args, **kw))
    cheap = tiny(features=dict(extractors), input_folds=1).fit(windows.X, windows.y)
    assert names == ["select0", "select0", "select1", "final"]  # 2 candidates x fold 0, then
    scores = cheap.input_choice_.scores                           # the winner's fold 1
    assert cheap.input_choice_.name == max(scores, key=lambda n: (scores[n], n == "dwt"))
    alone = tiny(features=extractors[cheap.input_choice_.name]).fit(windows.X, windows.y)
    assert cheap.binding_ == alone.binding_ and cheap.choice_.score == alone.choice_.score
    assert same_weights(cheap, alone)
    every = tiny(features=dict(extractors), input_folds=2).fit(windows.X, windows.y)
    full = tiny(features=dict(extractors)).fit(windows.X, windows.y)
    assert every.input_choice_ == full.input_choice_ and same_weights(every, full)


def test_every_candidate_logs_its_selection_in_its_own_folder(windows, tmp_path):
    clf = tiny(features={"dwt": DWTFeatures(), "td": TimeDomainFeatures()}, input_folds=1,
               log_dir=str(tmp_path)).fit(windows.X, windows.y)
    logged = {str(p.parent.relative_to(tmp_path)) for p in tmp_path.rglob("metrics.csv")}
    winner = clf.input_choice_.name
    assert logged == {"dwt/select0", "td/select0", f"{winner}/select1", "final"}


def test_input_folds_1_works_with_one_validation_split(windows):
    clf = tiny(features={"dwt": DWTFeatures(), "td": TimeDomainFeatures()}, input_folds=1)
    clf.set_params(inner_folds=1).fit(windows.X, windows.y)
    assert set(clf.input_choice_.scores) == {"dwt", "td"} and clf.choice_.n_fits == 1


@pytest.mark.parametrize(("params", "message"), [
    ({"binding": "random", "features": {"td": TimeDomainFeatures()}}, "binding='optimised'"),
    ({"features": {}}, "empty mapping"),
    ({"features": {"td": None}}, r"\['td'\] are null"),
    ({"features": TimeDomainFeatures(), "input_folds": 1}, "set input_folds=null"),
    ({"features": {"td": TimeDomainFeatures()}, "input_folds": 3}, "from 1 to OCtx's 2 "),
    ({"features": {"td": TimeDomainFeatures()}, "input_folds": 0}, "not 0"),
    ({"features": {"td": TimeDomainFeatures(), "mix": {"mixup": 0.2}}},
     "features.mix: .*features key is missing"),
    ({"features": {"mix": {"features": TimeDomainFeatures(), "mixpu": 0.2}}},
     r"features.mix: .*unknown setting\(s\) \['mixpu'\]"),
    ({"features": {"mix": {"features": TimeDomainFeatures(), "mixup": -1}}},
     r"features.mix.mixup=-1: must be >= 0"),
    ({"features": TimeDomainFeatures(), "ensemble_inputs": True}, "set ensemble_inputs=false"),
    ({"features": {"td": TimeDomainFeatures()}, "ensemble_inputs": "yes"},
     "true, false or 'inner'"),
    ({"features": {"a__b": TimeDomainFeatures()}, "ensemble_inputs": True}, "features.a__b: "),
    ({"features": {"n_jobs": TimeDomainFeatures()}, "ensemble_inputs": True}, "features.n_jobs"),
    ({"features": {"td": TimeDomainFeatures()}, "ensemble_inputs": "inner", "input_folds": 1},
     "set input_folds=null"),
])
def test_bad_candidates_are_refused_before_training(windows, params, message):
    with pytest.raises(ValueError, match=message):
        tiny(**params).fit(windows.X, windows.y)


def test_a_candidate_trains_with_its_own_settings_and_they_are_what_is_saved(windows,
                                                                             tmp_path):
    mixed = {"features": TimeDomainFeatures(), "mixup": 0.4, "lr": 0.01}
    chosen = tiny(features={"mix": mixed}).fit(windows.X, windows.y)
    alone = tiny(features=TimeDomainFeatures(), mixup=0.4, lr=0.01).fit(windows.X, windows.y)
    assert same_weights(chosen, alone) and chosen.binding_ == alone.binding_
    assert chosen.get_params()["mixup"] == 0.0 and chosen._overrides == {}  # params untouched
    assert not same_weights(chosen, tiny(features=TimeDomainFeatures()).fit(windows.X,
                                                                            windows.y))
    reloaded = CtxNetClassifier.load(chosen.save(tmp_path / "mix.ckpt"))
    assert (reloaded.mixup, reloaded.lr) == (0.4, 0.01)  # the settings that trained it
    assert np.array_equal(reloaded.box_proba(windows.X), chosen.box_proba(windows.X))


def test_the_jobs_refuse_a_bad_training_setting_before_any_data_is_read():
    from ctxnet.jobs.factory import check_network_methods

    mixed = {"features": TimeDomainFeatures(), "mixup": -1}
    with pytest.raises(ValueError, match=r"networks.ctxnet: features.mix.mixup=-1"):
        check_network_methods({"ctxnet": {"features": {"td": TimeDomainFeatures(),
                                                       "mix": mixed}}}, ["octx"])
    with pytest.raises(ValueError, match=r"networks.ctxnet: model.lr=0.0: must be > 0"):
        check_network_methods({"ctxnet": {"lr": 0}}, ["octx"])
    check_network_methods({"ctxnet": {"features": {"mix": {**mixed, "mixup": 0.2}}}}, ["octx"])


def test_the_mixup_option_adds_a_third_candidate_that_trains_with_mixup():
    node, clf = composed_ctxnet("ctxnet_inputs_mixup")
    inputs, _ = composed_ctxnet("ctxnet_inputs")
    assert {k for k in node if node[k] != inputs[k]} == {"features"}
    assert list(clf.features) == ["dwt_td", "td", "td_mixup"] and clf.mixup == 0.0
    assert type(clf.features["td_mixup"]["features"]) is TimeDomainFeatures
    assert clf.features["td_mixup"]["mixup"] == 0.2


def test_the_joint_option_adds_td_tdpsd_and_lets_the_inner_folds_join_the_candidates():
    node, clf = composed_ctxnet("ctxnet_joint")
    inputs, _ = composed_ctxnet("ctxnet_inputs")
    assert {k for k in node if node[k] != inputs[k]} == {"features", "ensemble_inputs"}
    assert list(clf.features) == ["dwt_td", "td", "td_tdpsd"] and clf.ensemble_inputs == "inner"
    assert [type(part) for _, part in clf.features["td_tdpsd"].transformer_list] == [
        TimeDomainFeatures, TDPSDFeatures]


def test_the_inputs_model_option_offers_two_candidate_sets():
    node, clf = composed_ctxnet("ctxnet_inputs")
    assert list(clf.features) == ["dwt_td", "td"] and clf.input_kind == "windows"
    assert type(clf.features["td"]) is TimeDomainFeatures
    ensemble, _ = composed_ctxnet("ctxnet_ensemble")
    assert {k for k in node if node[k] != ensemble[k]} == {"features"}


def test_the_protocol_records_the_chosen_input_set_of_every_cell(windows):
    structure, cfg = BoxStructure.from_yaml(STRUCTURE), ProtocolConfig(n_folds=2, n_repeats=3)
    protocol_keys = ("structure", "binding", "n_repeats", "max_exhaustive", "search_params",
                     "random_state")
    params = {k: v for k, v in tiny().get_params().items() if k not in protocol_keys}
    factory = RecognizerFactory({"ctxnet": {**params, "features": {
        "dwt": DWTFeatures(), "td": TimeDomainFeatures()}}})
    rows = evaluate_subject(structure, subject_inputs(DWTFeatures(), windows.X), windows.y,
                            [("ctxnet", "octx", 0), ("nb", "octx", 0)], cfg, factory)
    train, _ = outer_folds(windows.y, cfg)[0]
    alone = factory("ctxnet", "octx", structure, cfg, None).fit(windows.X[train],
                                                                  windows.y[train])
    assert [r["inputs"] for r in rows] == [alone.input_choice_.name, ""]
    # Every candidate's inner score beside it, and OCtx's estimate of the winner.
    scores = dict(part.split("=") for part in rows[0]["input_scores"].split(";"))
    assert list(scores) == ["dwt", "td"] and rows[1]["input_scores"] == ""
    assert float(scores[alone.input_choice_.name]) == pytest.approx(rows[0]["inner_sqcov"],
                                                                    abs=1e-6)
    assert rows[0]["inner_sqcov"] == alone.choice_.score


def test_the_compact_option_is_ctxnet_inputs_with_a_narrow_mlp_and_batches_of_128():
    """``model=ctxnet_compact`` overrides the sibling encoder group; a named encoder wins."""
    from hydra import compose, initialize_config_dir

    from ctxnet.conf import CONF_DIR
    from ctxnet.jobs import network_params

    inputs, wide = composed_ctxnet("ctxnet_inputs")
    node, clf = composed_ctxnet("ctxnet_compact")
    assert {k for k in node if node[k] != inputs[k]} == {"batch_size"}
    assert clf.batch_size == 128 and wide.batch_size == 64
    assert clf.encoder.keywords["hidden"] == [128, 128]
    assert wide.encoder.keywords["hidden"] == [256, 256]
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        named = compose("evaluate", ["model@networks.ctxnet=ctxnet_compact", "encoder=cnn1d"])
        trained = compose("train", ["model=ctxnet_compact"])
    assert network_params(named.networks.ctxnet, named.encoder)["encoder"].func.__name__ == (
        "CNN1DEncoder")
    assert trained.encoder.hidden == [128, 128] and trained.model.batch_size == 128


def test_a_candidate_starts_from_its_own_encoder_and_fits_as_if_alone(windows, tmp_path):
    """{features: td, pretrained_encoder: state}: that candidate's trainings start from
    ``state``, the other's from random weights; the winner fits exactly as it would alone."""
    donor = tiny(features=TimeDomainFeatures(), binding="plain").fit(windows.X, windows.y)
    state = {k: v.clone() for k, v in donor.network_.encoder.state_dict().items()}
    alone = {"td": tiny(features=TimeDomainFeatures()).fit(windows.X, windows.y),
             "pre": tiny(features=TimeDomainFeatures(),
                         pretrained_encoder=state).fit(windows.X, windows.y)}
    both = tiny(features={"td": TimeDomainFeatures(),
                          "pre": {"features": TimeDomainFeatures(), "pretrained_encoder": state}})
    both.fit(windows.X, windows.y)
    winner, choice = both.input_choice_.name, both.input_choice_
    for name, score in choice.scores.items():  # each from its own start (or stopped)
        assert (score == alone[name].choice_.score if name not in choice.stopped
                else alone[name].choice_.score <= score)
    assert both.binding_ == alone[winner].binding_ and same_weights(both, alone[winner])
    reloaded = CtxNetClassifier.load(both.save(tmp_path / "pre.ckpt"))  # weights in the file
    assert reloaded.pretrained_encoder is None
    assert np.array_equal(reloaded.box_proba(windows.X), both.box_proba(windows.X))
    # Zero epochs: the candidate's network is its encoder as given.
    kept = tiny(features={"pre": {"features": TimeDomainFeatures(), "pretrained_encoder": state}},
                n_members=1, reuse_selection=False).set_params(max_epochs=0)
    kept.fit(windows.X, windows.y)
    encoder = kept.network_.encoder.state_dict()
    assert all(torch.equal(encoder[k], state[k]) for k in state)


def test_a_loso_candidate_outside_the_jobs_is_refused(windows):
    clf = tiny(features={"td": TimeDomainFeatures(),
                         "td_loso": {"features": TimeDomainFeatures(),
                                     "pretrained_encoder": "loso"}})
    with pytest.raises(ValueError, match=r"^features.td_loso: pretrained_encoder='loso' is "
                                         r"filled in by LOSO pretraining"):
        clf.fit(windows.X, windows.y)


def test_an_ensemble_is_scored_per_class_set_as_it_decides():
    import torch

    from ctxnet.models.heads import box_masks
    from ctxnet.models.network import Ensemble
    from ctxnet.models.octx import set_predictions

    probs = torch.tensor([[[0.02, 0.01, 0.97]], [[0.30, 0.50, 0.20]]])  # 2 members, 1 window
    masks = box_masks([(0, 1), (0, 1, 2)], 3)
    assert set_predictions(probs.log(), masks).tolist() == [[0, 2]]  # the pooled rule: 1 in {0, 1}

    class Fixed(torch.nn.Module):
        def __init__(self, logits):
            super().__init__()
            self.logits, self.masks = logits, masks

        def forward(self, x):
            return self.logits.expand(len(x), -1)[:, None, :].masked_fill(~masks, float("-inf"))

    rng = torch.Generator().manual_seed(0)
    logits = torch.randn(3, 50, 3, generator=rng)
    for i in range(50):
        ensemble = Ensemble([Fixed(logits[m, i]) for m in range(3)])
        decided = ensemble(torch.zeros(1, 1)).argmax(dim=-1)[0].tolist()
        assert set_predictions(logits[:, i:i + 1], masks)[0].tolist() == decided


def test_the_inner_joint_ensemble_needs_the_selection_networks_it_scores():
    from ctxnet.models.input_settings import check_ensemble_inputs
    from ctxnet.models.inputs import Candidate

    candidates = {"td": Candidate(object()), "dwt": Candidate(object())}
    with pytest.raises(ValueError, match="reuse_selection=false leaves out of it"):
        check_ensemble_inputs("inner", candidates, None, reuse_selection=False)
    check_ensemble_inputs(True, candidates, None, reuse_selection=False)
    check_ensemble_inputs("inner", candidates, None, reuse_selection=True)


def test_a_candidate_stopped_before_its_first_training_does_not_join_the_ensemble():
    """With the first candidate at an inner SqCov of 1.0 the others cannot beat it and stop
    before training anything; under ensemble_inputs=true they were still wired in as
    "joined" (their features computed at every prediction, input_shape_ no longer the
    width the features give, the ONNX export refusing its own inputs)."""
    rng = np.random.default_rng(0)
    y = np.repeat(np.arange(6), 10)
    X = rng.normal(0, 0.1, (len(y), 100, 6))
    X[np.arange(len(y)), :, y] *= 100  # class c: electrode c loud, trivially separable
    td = TimeDomainFeatures()
    clf = CtxNetClassifier(
        structure=str(CONF / "structure" / "signalset3.yaml"), binding="optimised",
        inner_folds=2, encoder_params={"hidden": [8], "dropout": 0.0, "input_dropout": 0.0},
        max_epochs=30, batch_size=16, n_repeats=2, lr=0.05, patience=None,
        features={"a": td, "b": td, "c": td}, ensemble_inputs=True).fit(X, y)
    choice = clf.input_choice_
    assert choice.name == "a" and choice.scores == {"a": 1.0, "b": 1.0, "c": 1.0}
    assert choice.stopped == ("b", "c") and not choice.joined and choice.joint == ()
    assert clf.member_columns_ is None
    assert clf.input_shape_ == (clf.features_.transform(X[:2]).shape[1],)

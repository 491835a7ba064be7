"""A candidate input set entered under one kind of validation only (ctxnet.models.inputs:
``validation``): the fit without it is exactly the fit of the other candidates alone."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.models.inputs import VALIDATIONS, Candidate, entered_candidates
from tests.test_ctxnet_inputs import same_weights
from tests.test_ctxnet_training_data import composed_ctxnet, tiny


@pytest.fixture(scope="module")
def windows():
    w = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=2, seed=5).windows()
    return w.subset(w.y < 6)


def candidates(validation: str) -> dict:
    return {"dwt": DWTFeatures(),
            "mix": {"features": TimeDomainFeatures(), "mixup": 0.4, "validation": validation}}


def fit(features, windows, groups=None):
    return tiny(features=features).fit(windows.X, windows.y, groups=groups)


@pytest.mark.parametrize("validation, entered_with_groups", [
    ("repetitions", True), ("windows", False)])
def test_a_candidate_left_out_by_its_validation_leaves_the_fit_of_the_others(
        windows, validation, entered_with_groups):
    groups = windows.repetition
    for given_groups in (None, groups):
        entered = (given_groups is not None) == entered_with_groups
        chosen = fit(candidates(validation), windows, given_groups)
        reference = fit(candidates("any") if entered else {"dwt": DWTFeatures()},
                        windows, given_groups)
        assert set(chosen.input_choice_.scores) == ({"dwt", "mix"} if entered else {"dwt"})
        assert chosen.input_choice_ == reference.input_choice_
        assert same_weights(chosen, reference) and chosen.binding_ == reference.binding_


def test_a_bad_validation_and_no_entered_candidate_are_refused_before_training(windows):
    with pytest.raises(ValueError, match=r"features.mix.validation='reps': must be one of "
                                         r"\['any', 'repetitions', 'windows'\]"):
        fit(candidates("reps"), windows)
    only = {"mix": candidates("repetitions")["mix"]}
    with pytest.raises(ValueError, match=r"no candidate is entered under windows validation "
                                         r"\(groups not given\).*'mix': 'repetitions'"):
        fit(only, windows)


def test_the_jobs_refuse_candidates_the_protocols_validation_never_enters():
    from ctxnet.jobs.factory import check_network_methods

    only = {"ctxnet": {"features": {"mix": candidates("repetitions")["mix"]}}}
    with pytest.raises(ValueError, match=r"^networks.ctxnet: features: no candidate is entered "
                                         r"under windows validation"):
        check_network_methods(only, ["octx"], cv="windows")
    check_network_methods(only, ["octx"], cv="repetitions")
    check_network_methods(only, ["octx"])  # no protocol: the fit decides


@settings(deadline=None)
@given(st.lists(st.sampled_from(VALIDATIONS), min_size=1, max_size=6), st.booleans())
def test_entered_candidates_keep_their_order_and_match_the_split(validations, grouped):
    pool = {f"c{i}": Candidate(None, validation=v) for i, v in enumerate(validations)}
    kind = "repetitions" if grouped else "windows"
    expected = [name for name, c in pool.items() if c.validation in ("any", kind)]
    if not expected:
        with pytest.raises(ValueError, match=f"under {kind} validation"):
            entered_candidates(pool, [0] if grouped else None)
        return
    assert list(entered_candidates(pool, [0] if grouped else None)) == expected
    assert entered_candidates(None, None) is None


def test_the_auto_mixup_option_is_the_mixup_option_with_auto_and_mixup_under_repetitions():
    mixup, _ = composed_ctxnet("ctxnet_inputs_mixup")
    node, clf = composed_ctxnet("ctxnet_auto_mixup")
    assert {k for k in node if node[k] != mixup[k]} == {"monitor", "features"}
    assert clf.monitor == "auto" and list(clf.features) == ["dwt_td", "td", "td_mixup"]
    assert {**clf.features["td_mixup"], "features": None} == {
        "features": None, "mixup": 0.2, "validation": "repetitions"}
    assert node.features.dwt_td == mixup.features.dwt_td and node.features.td == mixup.features.td


def test_the_auto_smooth_option_adds_label_smoothing_under_repetitions_only():
    auto, _ = composed_ctxnet("ctxnet_auto")
    node, clf = composed_ctxnet("ctxnet_auto_smooth")
    assert {k for k in node if node[k] != auto[k]} == {"features"}
    assert clf.monitor == "auto" and list(clf.features) == ["dwt_td", "td", "td_smooth"]
    assert {**clf.features["td_smooth"], "features": None} == {
        "features": None, "label_smoothing": 0.1, "validation": "repetitions"}
    assert node.features.dwt_td == auto.features.dwt_td and node.features.td == auto.features.td
    assert node.features.td_smooth.features == auto.features.td


def test_the_auto_linear_option_adds_a_linear_candidate_under_repetitions_only():
    """Session 28's V: the time-domain set through the encoder without hidden layers, so
    that each box head is a logistic regression of the features; under window CV the
    candidate is never entered (ctxnet_auto's fits)."""
    import torch

    from ctxnet.models.encoders import build_encoder
    from ctxnet.models.inputs import feature_candidates

    auto, _ = composed_ctxnet("ctxnet_auto")
    node, clf = composed_ctxnet("ctxnet_auto_linear")
    assert {k for k in node if node[k] != auto[k]} == {"features"}
    assert clf.monitor == "auto" and list(clf.features) == ["dwt_td", "td", "td_linear"]
    assert {**clf.features["td_linear"], "features": None} == {
        "features": None, "encoder_params": {"hidden": []}, "validation": "repetitions"}
    assert node.features.td_linear.features == auto.features.td
    encoder = build_encoder(clf.encoder, (32,), {**(clf.encoder_params or {}), "hidden": []})
    assert not any(isinstance(m, torch.nn.Linear) for m in encoder.modules())  # no hidden layer
    candidates = feature_candidates(clf.features)
    assert list(entered_candidates(candidates, None)) == ["dwt_td", "td"]
    assert list(entered_candidates(candidates, [0])) == ["dwt_td", "td", "td_linear"]


def test_the_auto_pattern_windows_option_adds_td_pattern_under_window_cv_only():
    """Session 30's X: td_pattern (Hudgins' set beside the spatial pattern) as a third
    candidate where the fit's splits are of windows; its repetition-wise fits enter
    ctxnet_auto's two candidates alone, so they are ctxnet_auto's."""
    from sklearn.pipeline import FeatureUnion

    from ctxnet.features import SpatialPattern
    from ctxnet.models.inputs import feature_candidates

    auto, _ = composed_ctxnet("ctxnet_auto")
    node, clf = composed_ctxnet("ctxnet_auto_pattern_windows")
    assert {k for k in node if node[k] != auto[k]} == {"features"}
    assert clf.monitor == "auto" and list(clf.features) == ["dwt_td", "td", "td_pattern"]
    assert clf.features["td_pattern"]["validation"] == "windows"
    pattern = clf.features["td_pattern"]["features"]
    assert isinstance(pattern, FeatureUnion)
    assert isinstance(dict(pattern.transformer_list)["pattern"], SpatialPattern)
    assert node.features.dwt_td == auto.features.dwt_td and node.features.td == auto.features.td
    candidates = feature_candidates(clf.features)
    assert list(entered_candidates(candidates, None)) == ["dwt_td", "td", "td_pattern"]
    assert list(entered_candidates(candidates, [0])) == ["dwt_td", "td"]


def test_the_auto_pattern_td_option_leaves_dwt_td_to_repetition_wise_fits():
    """Session 31's Y: ctxnet_auto_pattern_windows without the DWT + time-domain candidate
    under window CV (a cheaper fit); its repetition-wise fits enter ctxnet_auto's two
    candidates, with ctxnet_auto's settings, so they are ctxnet_auto's."""
    from ctxnet.models.inputs import feature_candidates

    auto, _ = composed_ctxnet("ctxnet_auto")
    windows_option, _ = composed_ctxnet("ctxnet_auto_pattern_windows")
    node, clf = composed_ctxnet("ctxnet_auto_pattern_td")
    assert {k for k in node if node[k] != auto[k]} == {"features"}
    assert node.features.dwt_td.features == auto.features.dwt_td
    assert node.features.td.features == auto.features.td
    assert node.features.td_pattern == windows_option.features.td_pattern
    assert clf.monitor == "auto" and list(clf.features) == ["dwt_td", "td", "td_pattern"]
    candidates = feature_candidates(clf.features)
    assert list(entered_candidates(candidates, None)) == ["td", "td_pattern"]
    by_repetitions = entered_candidates(candidates, [0])
    assert list(by_repetitions) == ["dwt_td", "td"]
    # entered as ctxnet_auto's: the same extractors, no settings of their own
    assert all(c.settings == {} and c.encoder_params == {} and c.prune
               and c.pretrained_encoder is None for c in by_repetitions.values())


def test_the_auto_pattern_only_option_reads_td_pattern_alone_under_window_cv():
    """Session 31's Z: one candidate under window CV (td_pattern), ctxnet_auto's two under
    repetition-wise CV; nothing else differs from ctxnet_auto_pattern_td."""
    from ctxnet.models.inputs import feature_candidates

    lean, _ = composed_ctxnet("ctxnet_auto_pattern_td")
    node, clf = composed_ctxnet("ctxnet_auto_pattern_only")
    assert {k for k in node if node[k] != lean[k]} == {"features"}
    assert {k: v for k, v in node.features.td.items() if k != "validation"} == lean.features.td
    assert node.features.dwt_td == lean.features.dwt_td
    assert node.features.td_pattern == lean.features.td_pattern
    candidates = feature_candidates(clf.features)
    assert list(entered_candidates(candidates, None)) == ["td_pattern"]
    assert list(entered_candidates(candidates, [0])) == ["dwt_td", "td"]


@pytest.mark.parametrize("least, entered", [(1, True), (2, False), (3, False)])
def test_a_candidate_needing_more_repetitions_than_the_inner_folds_train_on_is_left_out(
        windows, least, entered):
    """``min_repetitions``: three repetitions in two inner folds train on one or two each,
    so min_repetitions 2 or 3 leaves the candidate out (the fit of the other alone) and 1 keeps
    it (the fit without the key); splits of windows always enter it."""
    from ctxnet.models.octx import fewest_training_repetitions

    groups = windows.repetition
    assert fewest_training_repetitions(windows.y, groups, 2, 0.2, 0) == 1
    needing = {"dwt": DWTFeatures(),
               "mix": {"features": TimeDomainFeatures(), "mixup": 0.4, "min_repetitions": least}}
    chosen = fit(needing, windows, groups)
    reference = fit(candidates("any") if entered else {"dwt": DWTFeatures()}, windows, groups)
    assert set(chosen.input_choice_.scores) == ({"dwt", "mix"} if entered else {"dwt"})
    assert chosen.input_choice_ == reference.input_choice_
    assert same_weights(chosen, reference) and chosen.binding_ == reference.binding_
    by_windows = fit(needing, windows)
    assert set(by_windows.input_choice_.scores) == {"dwt", "mix"}


def test_a_bad_min_repetitions_and_no_candidate_left_are_refused(windows):
    bad = {"dwt": DWTFeatures(), "mix": {"features": TimeDomainFeatures(), "min_repetitions": 0}}
    with pytest.raises(ValueError, match=r"features.mix.min_repetitions must be null or a "
                                         r"whole number >= 1.*not 0"):
        fit(bad, windows)
    both = {name: {"features": e, "min_repetitions": 2}
            for name, e in (("dwt", DWTFeatures()), ("td", TimeDomainFeatures()))}
    with pytest.raises(ValueError, match=r"an inner fold trains on only 1 repetition\(s\), "
                                         r"fewer than min_repetitions"):
        fit(both, windows, windows.repetition)


def test_the_auto_pattern_min3_option_leaves_dwt_td_to_inner_folds_of_three_repetitions():
    """Session 35's L_auto: ctxnet_auto_pattern_only with dwt_td entered only where every
    inner fold trains on three or more whole repetitions; nothing else differs."""
    from ctxnet.models.inputs import feature_candidates, with_enough_repetitions

    only, _ = composed_ctxnet("ctxnet_auto_pattern_only")
    node, clf = composed_ctxnet("ctxnet_auto_pattern_min3")
    assert {k for k in node if node[k] != only[k]} == {"features"}
    assert {k: v for k, v in node.features.dwt_td.items() if k != "min_repetitions"} == (
        only.features.dwt_td)
    assert node.features.td == only.features.td
    assert node.features.td_pattern == only.features.td_pattern
    candidates = entered_candidates(feature_candidates(clf.features), [0])
    assert list(with_enough_repetitions(candidates, 2)) == ["td"]
    assert list(with_enough_repetitions(candidates, 3)) == ["dwt_td", "td"]
    assert list(with_enough_repetitions(candidates, None)) == ["dwt_td", "td"]

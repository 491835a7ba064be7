"""Repetition-wise validation: no recording on both sides of any split, outer or inner.

A *recording* is one (subject, class, force, repetition) file (``Windows.trial``); with
``protocol.cv=repetitions`` the outer folds, OCtx's inner folds and CtxNet's validation
splits keep every repetition (and so every recording) on one side. The paper's window CV
does split recordings: neighbouring windows of one recording fall on both sides.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ctxnet.models.datamodule as datamodule
import ctxnet.models.octx as models_octx
import ctxnet.recognizers.octx as recognizers_octx
from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG, kfold_splits, stratified_split
from ctxnet.features import DWTFeatures
from ctxnet.jobs import RecognizerFactory
from ctxnet.models import CtxNetClassifier
from ctxnet.protocol import (
    ProtocolConfig,
    SubjectCells,
    evaluate_subject,
    evaluate_subjects,
    outer_folds,
)
from ctxnet.protocol.cells import subject_rctx_binding
from ctxnet.recognizers import ContextRecognizer
from tests.conftest import CONF


@pytest.fixture(scope="module")
def part():
    source = SyntheticEMG(n_subjects=2, n_trials=4, trial_seconds=2.5, forces=["low", "med"])
    return source.windows().for_subject("A1")


@pytest.fixture(scope="module")
def structure():
    return BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")


def split_recordings(part, train, test) -> set:
    return set(part.trial[train]) & set(part.trial[test])


def test_outer_folds_leave_whole_repetitions_out(part):
    reps = ProtocolConfig(cv="repetitions")
    folds = outer_folds(part.y, reps, part.repetition)
    assert len(folds) == 4 == reps.n_outer_folds(part.repetition, part.y)
    for k, (train, test) in enumerate(folds):
        assert set(part.repetition[test]) == {str(k + 1)}  # every class and force of it
        assert not split_recordings(part, train, test)
        assert set(part.y[test]) == set(range(6)) and set(part.force[test]) == {"low", "med"}
    windows = outer_folds(part.y, ProtocolConfig(n_folds=4))
    assert all(split_recordings(part, *fold) for fold in windows)  # the paper's CV does


def test_inner_splits_keep_repetitions_together(part):
    for train, test in kfold_splits(part.y, 3, 0, "inner", part.repetition):
        assert not set(part.repetition[train]) & set(part.repetition[test])
    train, held = stratified_split(part.y, 0.2, 0, part.repetition)
    assert len(held) and not set(part.repetition[train]) & set(part.repetition[held])
    with pytest.raises(ValueError, match="fewer repetitions than the 5 folds"):
        kfold_splits(part.y, 5, 0, "OCtx inner cross-validation", part.repetition)


def spy(monkeypatch, module, name, calls):
    original = getattr(module, name)

    def recorded(*args, **kwargs):
        out = original(*args, **kwargs)
        calls.append((args, kwargs, out))
        return out

    monkeypatch.setattr(module, name, recorded)


def assert_grouped(calls, repetitions):
    """Every recorded split got the windows' repetitions as its groups (not merely some
    groups: one group per window would pass a disjointness check alone) and keeps them apart."""
    counts = Counter(np.asarray(repetitions).tolist())
    assert calls, "the split was not made"
    for args, kwargs, out in calls:
        given = kwargs.get("groups", args[-1] if len(args) >= 4 else None)
        assert given is not None, "a split inside the fit ignored the repetitions"
        g = np.asarray(given)
        # a subset of the subject's windows: repetition labels, each at most as often
        assert all(counts.get(k, 0) >= n for k, n in Counter(g.tolist()).items())
        assert 2 <= len(set(g.tolist())) <= len(counts)
        pairs = out if isinstance(out, list) else [out]
        for train, test in pairs:
            assert not set(g[train]) & set(g[test])


def test_octx_inner_folds_are_repetition_wise(part, structure, monkeypatch):
    X = DWTFeatures().fit_transform(part.X)
    calls = []
    spy(monkeypatch, recognizers_octx, "kfold_splits", calls)
    ContextRecognizer(structure, "nb", binding="optimised", n_repeats=3).fit(
        X, part.y, groups=part.repetition)
    assert_grouped(calls, part.repetition)


def test_ctxnet_selection_and_early_stopping_splits_are_repetition_wise(part, structure,
                                                                        monkeypatch):
    X = DWTFeatures().fit_transform(part.X)
    folds, vals = [], []
    spy(monkeypatch, models_octx, "kfold_splits", folds)
    spy(monkeypatch, datamodule, "stratified_split", vals)
    CtxNetClassifier(structure, encoder_params={"hidden": [8]}, binding="optimised",
                     inner_folds=3, max_epochs=1, n_repeats=3).fit(X, part.y,
                                                                   groups=part.repetition)
    assert_grouped(folds, part.repetition)
    assert len(vals) == 4  # three selection trainings and the final one
    assert_grouped(vals, part.repetition)


def test_the_protocol_passes_repetitions_to_every_fit(part, structure):
    X = DWTFeatures().fit_transform(part.X)
    seen = []

    class Spy(RecognizerFactory):
        def __call__(self, classifier, method, structure, cfg, rctx_binding):
            rec = super().__call__(classifier, method, structure, cfg, rctx_binding)
            fit = rec.fit

            def fit_and_record(X, y, groups=None, **kwargs):
                seen.append(groups)
                return fit(X, y, groups=groups, **kwargs)

            rec.fit = fit_and_record
            return rec

    cfg = ProtocolConfig(cv="repetitions", n_repeats=3)
    rows = evaluate_subject(structure, X, part.y, [("nb", "octx", 0), ("nb", "rctx", 1)], cfg,
                            Spy(), subject="A1", groups=part.repetition)
    assert len(rows) == 2 and all(g is not None for g in seen)
    assert set(seen[0]) == {"2", "3", "4"} and set(seen[1]) == {"1", "3", "4"}


def test_subjects_in_one_pool_give_each_subject_its_own_rows(structure):
    windows = SyntheticEMG(n_subjects=2, n_trials=3, trial_seconds=2).windows()
    cfg = ProtocolConfig(n_folds=3, n_repeats=3)
    parts = []
    for subject in windows.subjects:
        part = windows.for_subject(subject)
        cells = [(c, m, f) for c in ("nb", "nn") for m in ("plain", "octx") for f in range(3)]
        parts.append(SubjectCells(structure, DWTFeatures().fit_transform(part.X), part.y,
                                  cells[: 12 if subject == "A1" else 7], RecognizerFactory(),
                                  subject))
    seen = []
    pooled = evaluate_subjects(parts, cfg, n_jobs=2,
                               on_rows=lambda i, rows: seen.append((i, len(rows))))
    alone = [evaluate_subject(p.structure, p.X, p.y, p.cells, cfg, p.make_recognizer,
                              subject=p.subject) for p in parts]

    def numbers(rows):
        return [{k: v for k, v in r.items() if k != "fit_seconds"} for r in rows]
    assert [numbers(rows) for rows in pooled] == [numbers(rows) for rows in alone]
    assert [len(rows) for rows in pooled] == [12, 7]
    assert sorted(seen) == [(0, 4), (0, 4), (0, 4), (1, 2), (1, 2), (1, 3)]  # fold by fold
    assert [r["fold"] for r in pooled[1]] == sorted(r["fold"] for r in pooled[1])


def test_rctx_is_drawn_per_subject(structure):
    bindings = {s: subject_rctx_binding(structure, 0, s) for s in ("S1", "S2", "S3", "S4")}
    assert len(set(bindings.values())) > 1
    assert bindings["S1"] == subject_rctx_binding(structure, 0, "S1")
    assert subject_rctx_binding(structure, 1, "S1") != bindings["S1"] or \
        subject_rctx_binding(structure, 2, "S1") != bindings["S1"]
    for binding in bindings.values():
        assert binding in set(structure.feasible_bindings())


def test_a_large_held_out_fraction_of_repetitions_leaves_one_to_train_on():
    from ctxnet.data import stratified_split

    train, held = stratified_split(np.array([0, 1, 0, 1]), 0.8, 0, groups=[1, 1, 2, 2])
    assert len(train) == 2 and len(held) == 2 and not set(train) & set(held)


def test_repetition_folds_follow_the_repetitions_natural_order():
    from ctxnet.data import repetition_folds

    groups = np.array(["rep10", "rep2", "rep1"]).repeat(2)
    folds = repetition_folds(groups, np.tile([0, 1], 3))
    assert [groups[test][0] for _, test in folds] == ["rep1", "rep2", "rep10"]


def test_a_signal_shorter_than_a_window_gives_no_window():
    from ctxnet.data.recording import cut_windows

    assert cut_windows(np.zeros((3, 2)), 4, 2).shape == (0, 4, 2)


@settings(max_examples=60, deadline=None)
@given(counts=st.lists(st.integers(2, 60), min_size=2, max_size=6),
       fraction=st.floats(0.05, 0.5), seed=st.integers(0, 2**16))
def test_a_window_split_holds_out_every_class(counts, fraction, seed):
    """The promise of stratified_split: a partition with every class on both sides where
    it holds anything out, even where proportional allocation gives a small class none."""
    y = np.repeat(np.arange(len(counts)), counts)
    train, held = stratified_split(y, fraction, seed)
    assert np.array_equal(np.sort(np.concatenate([train, held])), np.arange(len(y)))
    if len(held):
        assert set(y[held]) == set(y) and set(y[train]) == set(y)
    elif len(y) > 2 * len(counts):
        raise AssertionError("nothing held out although every class could give one")


def test_a_grouped_inner_fold_that_lacks_a_class_is_refused_naming_it():
    """Four repetitions, class 2 missing from the fourth: the grouped folds (seed 0) put it
    alone in a test fold that could not be scored (it used to fail inside a fit, blaming
    the test part); another fold count leaves every test fold scorable."""
    counts = [[2, 5, 2], [3, 4, 3], [1, 1, 5], [4, 5, 0]]  # windows per (repetition, class)
    y = np.concatenate([np.repeat(np.arange(3), row) for row in counts])
    groups = np.concatenate([np.full(sum(row), str(r + 1)) for r, row in enumerate(counts)])
    with pytest.raises(ValueError, match=r"^inner cross-validation: fold \d of 3 \(repetition"
                                         r"\(s\) \['4'\]\) has no window of class\(es\) \[2\]"):
        kfold_splits(y, 3, 0, "inner cross-validation", groups)
    for _, test in kfold_splits(y, 2, 0, "inner cross-validation", groups):
        assert set(y[test]) == {0, 1, 2}

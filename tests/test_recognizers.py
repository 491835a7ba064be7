"""Recognizers: Plain vs scikit-learn, the state machine, OCtx, scoring by lookup."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.feature_selection import SelectKBest, mutual_info_classif
from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from ctxnet.boxes import BoxStructure
from ctxnet.criteria.scoring import SequenceDraws, score_binding, score_plain
from ctxnet.criteria.sequences import movement_sequences, step_classes
from ctxnet.jobs import sklearn_recognizer
from ctxnet.protocol import ProtocolConfig, run_fold
from ctxnet.recognizers import ContextRecognizer, PlainRecognizer
from tests.conftest import CONF


@pytest.fixture(scope="module")
def structure():
    return BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")


def blobs(n_per_class=30, n_classes=6, n_features=10, spread=1.0, seed=0):
    """Gaussian classes in feature space; ``spread`` sets how much they overlap."""
    rng = np.random.default_rng(seed)
    means = rng.normal(0, 2.0, size=(n_classes, n_features))
    X = np.concatenate([rng.normal(m, spread, size=(n_per_class, n_features)) for m in means])
    y = np.repeat(np.arange(n_classes), n_per_class)
    return X, y


def test_plain_equals_the_same_sklearn_pipeline():
    X, y = blobs(spread=2.5)
    train, test = next(StratifiedKFold(5, shuffle=True, random_state=0).split(X, y))
    ours = PlainRecognizer("svl").fit(X[train], y[train]).predict(X[test])
    reference = make_pipeline(
        StandardScaler(),
        SelectKBest(lambda A, b: mutual_info_classif(A, b, random_state=0),
                    k=math.ceil(0.5 * X.shape[1])),
        SVC(kernel="linear", decision_function_shape="ovo"),
    ).fit(X[train], y[train]).predict(X[test])
    np.testing.assert_array_equal(ours, reference)


def test_estimator_api(structure):
    rec = ContextRecognizer(structure, "nb", binding="random", random_state=3)
    params = rec.get_params()
    assert params["binding"] == "random" and params["base_estimator"] == "nb"
    twin = clone(rec)
    X, y = blobs()
    assert twin.fit(X, y).binding_ == rec.fit(X, y).binding_
    assert structure.is_feasible(rec.binding_)


def test_state_machine_hand_traced(structure):
    X, y = blobs(spread=0.3)  # well separated: every prediction right
    binding = structure.feasible_bindings()[0]
    rec = ContextRecognizer(structure, "nn", binding=binding).fit(X, y)
    cls = dict(zip(structure.secondary, binding, strict=True))
    cyl, pronation_box = structure.box_index("cylindrical"), structure.box_index("cyl_pronation")
    one_of = {c: X[y == c][0] for c in range(6)}
    trace = [
        (5, "cylindrical grip", [0, cyl]),
        (cls["supination"], "supination", [0, cyl]),
        (cls["pronation"], "pronation", [0, cyl, pronation_box]),
        (cls["wrist flexion"], "wrist flexion", [0, cyl, pronation_box]),
        (cls["pronation"], "pronation", [0, cyl]),  # same class closes the nested box
        (5, "cylindrical grip", [0]),
        (2, "platform grip", [0]),  # a plain movement of the initial box
    ]
    rec.reset()
    for c, movement, state in trace:
        decision = rec.decide(one_of[c])
        assert (decision.predicted_class, decision.movement, rec.state_) == (c, movement, state)
    rec.reset()
    assert rec.state_ == [0]


def test_box_classifiers_only_know_their_classes(structure):
    X, y = blobs()
    rec = ContextRecognizer(structure, "rf", binding="random").fit(X, y)
    for b, clf in rec.classifiers_.items():
        assert tuple(clf.classes_) == rec.bound_.box_classes[b]
        assert set(np.unique(clf.predict(X))) <= set(rec.bound_.box_classes[b])


def state_machine_scores(rec, structure, draws, X_test, y_test):
    """SqCov and ZO by running the real state machine, object by object."""
    zo, sq = [], []
    for seq, u in zip(draws.sequences, draws.uniforms, strict=True):
        classes = step_classes(structure, seq, rec.binding_)
        objects = draws.objects(classes, u, y_test)
        for r in range(len(objects)):
            rec.reset()
            leading = 0
            for t, c in enumerate(classes):
                if rec.decide(X_test[objects[r, t]]).predicted_class != c:
                    break
                leading += 1
            zo.append(leading == len(classes))
            sq.append(leading / len(classes))
    return float(np.mean(zo)), float(np.mean(sq))


@pytest.mark.parametrize("classifier", ["nb", "svl"])
def test_lookup_scoring_equals_the_state_machine(structure, classifier):
    X, y = blobs(spread=3.0, seed=4)  # overlapping: plenty of errors
    train, test = next(StratifiedKFold(4, shuffle=True, random_state=1).split(X, y))
    rec = ContextRecognizer(structure, classifier, binding="random").fit(X[train], y[train])
    draws = SequenceDraws(movement_sequences(structure), 20, seed=7)
    boxes = rec.box_predictions(X[test])
    lookup = score_binding(structure, rec.binding_, draws, y[test], boxes.__getitem__)
    assert lookup == pytest.approx(state_machine_scores(rec, structure, draws, X[test], y[test]))
    assert 0 < lookup[1] < 1


def test_plain_scoring_counts_class_errors(structure):
    X, y = blobs(spread=3.0, seed=5)
    draws = SequenceDraws(movement_sequences(structure), 5, seed=0)
    binding = structure.feasible_bindings()[3]
    perfect = score_plain(structure, binding, draws, y, y.copy())
    assert perfect == (1.0, 1.0)
    always_zero = score_plain(structure, binding, draws, y, np.zeros_like(y))
    assert always_zero[0] == 0.0 and always_zero[1] < 0.5


class RecordingClassifier(ClassifierMixin, BaseEstimator):
    """Nearest-centroid classifier that remembers every row it was trained on."""

    seen: list = []

    def fit(self, X, y):
        RecordingClassifier.seen.extend(map(tuple, np.asarray(X)))
        self.classes_ = np.unique(y)
        self.centroids_ = np.stack([X[y == c].mean(axis=0) for c in self.classes_])
        return self

    def predict(self, X):
        d = ((np.asarray(X)[:, None, :] - self.centroids_[None]) ** 2).sum(-1)
        return self.classes_[d.argmin(axis=1)]


def test_octx_inner_cv_never_sees_the_outer_test_fold(structure):
    X, y = blobs(n_per_class=20, spread=2.0, seed=2)
    cfg = ProtocolConfig(n_folds=4, n_repeats=3, selection_ratio=1.0, standardize=False)
    train, test = next(StratifiedKFold(4, shuffle=True, random_state=0).split(X, y))

    def make(classifier, method, structure, cfg, rctx_binding):
        rec = sklearn_recognizer("nb", method, structure, cfg, rctx_binding)
        return rec.set_params(base_estimator=RecordingClassifier())

    RecordingClassifier.seen = []
    rows = run_fold(structure, X, y, train, test, 0, [("rec", "octx")], cfg, make,
                    structure.sample_bindings(1, seed=0)[0])
    assert rows[0]["n_evaluations"] == structure.n_feasible()
    seen = set(RecordingClassifier.seen)
    assert seen, "the recording classifier was trained"
    assert not seen & set(map(tuple, X[test]))
    assert seen <= set(map(tuple, X[train]))


def test_octx_reuse_gives_the_same_choice_as_refitting():
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset2.yaml")
    X, y = blobs(n_classes=5, spread=2.5, seed=6)
    common = {"binding": "optimised", "n_repeats": 5, "selection_ratio": 1.0}
    rec = ContextRecognizer(structure, "nb", **common).fit(X, y)
    assert rec.choice_.n_evaluations == 48 and rec.choice_.method == "exhaustive"
    assert rec.binding_ == rec.choice_.binding
    slow = ContextRecognizer(structure, "nb", reuse_fits=False, **common).fit(X, y)
    assert slow.choice_.binding == rec.choice_.binding
    assert slow.choice_.score == rec.choice_.score
    assert slow.choice_.n_fits > 5 * rec.choice_.n_fits


def test_octx_score_is_the_best_of_all_bindings(structure):
    X, y = blobs(spread=2.5, seed=6)
    rec = ContextRecognizer(structure, "nb", binding="optimised", n_repeats=5).fit(X, y)
    assert rec.choice_.n_evaluations == 160
    ea = ContextRecognizer(structure, "nb", binding="optimised", n_repeats=5, max_exhaustive=0,
                           search_params={"generations": 3, "population": 6}).fit(X, y).choice_
    assert ea.method == "evolutionary" and ea.score <= rec.choice_.score


def test_errors(structure):
    X, y = blobs()
    with pytest.raises(ValueError, match="unknown classifier 'svm'"):
        PlainRecognizer("svm").fit(X, y)
    with pytest.raises(ValueError, match="binding must be one of"):
        ContextRecognizer(structure, binding="best").fit(X, y)
    with pytest.raises(ValueError, match="must agree in number"):
        ContextRecognizer(structure).fit(X, y + 1)
    small_y = y.copy()
    small_y[small_y == 2] = 3
    small_y[:2] = 2  # class 2 keeps two windows only
    with pytest.raises(ValueError,
                       match=r"class\(es\) \{2: 2\} have fewer windows than the 3 folds"):
        ContextRecognizer(structure, binding="optimised").fit(X, small_y)


@pytest.mark.parametrize("params, message", [
    ({"selection_ratio": 7}, r"selection_ratio=7: must be in \(0, 1\], the share of features"),
    ({"selection_ratio": 0}, r"selection_ratio=0: must be in \(0, 1\]"),
    ({"random_state": None}, r"random_state=None: give an integer seed"),
    ({"binding": "optimised", "n_repeats": 0}, r"n_repeats=0: must be an integer >= 1"),
    ({"binding": "optimised", "n_repeats": -1}, r"n_repeats=-1: must be an integer >= 1"),
    ({"binding": "random", "random_state": None}, r"random_state=None: give an integer seed")])
def test_settings_the_protocol_refuses_are_refused_by_the_estimators_too(structure, params,
                                                                          message):
    """Used directly (no ProtocolConfig in front), a selection_ratio above 1 dropped the
    selection silently; n_repeats=0 ended in a NaN objective, random_state=None in a bare
    TypeError."""
    X, y = blobs()
    plain = {k: v for k, v in params.items() if k in ("selection_ratio", "random_state")}
    if plain:
        with pytest.raises(ValueError, match=message):
            PlainRecognizer(**plain).fit(X, y)
    with pytest.raises(ValueError, match=message):
        ContextRecognizer(structure, **params).fit(X, y)
    ContextRecognizer(structure, selection_ratio=1, random_state=np.int64(3)).fit(X, y)

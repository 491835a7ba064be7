"""scikit-learn's estimator checks on the recognizers (Plain, context, CtxNet).

:class:`PlainRecognizer` passes them all. The box recognizers pass every check whose data
fits their structure: a structure fixes the class set (C classes 0..C-1, and every box
classifier needs training windows of its own classes), so checks that train on two
classes, four classes or string labels cannot apply to them; those are listed, each with
its reason, and strict where scikit-learn allows, so the list stays exact.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

pytest.importorskip("sklearn", minversion="1.6")

from sklearn.model_selection import cross_val_score  # noqa: E402
from sklearn.utils.estimator_checks import parametrize_with_checks  # noqa: E402

from ctxnet.models import CtxNetClassifier  # noqa: E402
from ctxnet.recognizers import ContextRecognizer, PlainRecognizer  # noqa: E402

#: Three classes, two boxes: the check data's three-class problems fit it.
THREE = {"name": "three", "classes": ["a", "b", "c"], "primary": ["A", "B", "C"],
         "secondary": ["D", "E", "F"],
         "boxes": {"x": {"opened_by": "A", "interior": ["D", "E"]},
                   "y": {"opened_by": "B", "interior": ["F"]}}}

# selection_ratio=1.0: the paper's 50 % MI selection would drop one of the two features
# of the checks' blobs, and check_classifiers_train asks for 83 % training accuracy.
ESTIMATORS = [
    PlainRecognizer("svl", selection_ratio=1.0),
    ContextRecognizer(THREE, base_estimator="svl", selection_ratio=1.0, binding="random"),
    CtxNetClassifier(THREE, encoder_params={"hidden": [8]}, max_epochs=2, patience=None),
]

WRONG_CLASSES = "the structure fixes the classes 0..2; this check's data has others"
FIXED = {name: WRONG_CLASSES for name in (
    "check_classifiers_classes", "check_classifiers_train", "check_dtype_object")}
# The box classifiers need windows of every class of their sets: these checks' data has two
# classes (a fit raises "no training windows of class(es) [2]"); pickling and idempotent
# fitting are tested on three-class data below instead.
MISSING_CLASS = "every box needs training windows of its classes; this check's data lacks class 2"
CONTEXT = {**FIXED, **{name: MISSING_CLASS for name in (
    "check_estimators_dtypes", "check_pipeline_consistency", "check_estimators_nan_inf",
    "check_estimators_pickle", "check_classifier_data_not_an_array", "check_fit2d_1sample",
    "check_fit2d_1feature", "check_fit_idempotent", "check_fit_check_is_fitted",
    "check_n_features_in")}}
NETWORK = {**FIXED,
           # One class seen, C = 3 outputs: two epochs do not push the others to zero.
           "check_classifiers_one_label": "a head over the structure's 3 classes, one seen"}


def expected_failed_checks(estimator):
    if isinstance(estimator, CtxNetClassifier):
        return NETWORK
    if isinstance(estimator, ContextRecognizer):
        return CONTEXT
    return {}


STRICT = ({"xfail_strict": True}
          if "xfail_strict" in inspect.signature(parametrize_with_checks).parameters else {})


@parametrize_with_checks(ESTIMATORS, expected_failed_checks=expected_failed_checks, **STRICT)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


def test_sklearn_utilities_give_initial_box_accuracy():
    """predict is stateless, so score / cross_val_score measure the initial classifier."""
    rng = np.random.default_rng(0)
    y = np.repeat([0, 1, 2], 30)
    X = rng.standard_normal((90, 4)) + 3.0 * np.eye(3, 4)[y]
    rec = ContextRecognizer(THREE, base_estimator="svl", selection_ratio=1.0).fit(X, y)
    initial = rec.classifiers_[0].predict(X)
    assert rec.score(X, y) == pytest.approx(np.mean(initial == y))
    assert rec.score(X, y) > 0.9
    for row in X[y == 1][:3]:  # move the state machine off the initial box
        rec.decide(row)
    # predict still answers with the initial classifier: no state carried into it
    assert rec.predict(X).tolist() == initial.tolist()
    scores = cross_val_score(ContextRecognizer(THREE, base_estimator="svl"), X, y, cv=3)
    assert scores.min() > 0.8
    # decode reads the rows as one sequence through the state machine, decide by decide.
    decoded = [d.predicted_class for d in rec.decode(X[:12])]
    rec.reset()
    assert decoded == [rec.decide(x).predicted_class for x in X[:12]]


def test_context_recognizer_pickles_and_refits_to_the_same_predictions():
    """What check_estimators_pickle and check_fit_idempotent cannot test on their
    two-class data (:data:`MISSING_CLASS`), on data with the structure's three classes."""
    import pickle

    rng = np.random.default_rng(1)
    y = np.repeat([0, 1, 2], 30)
    X = rng.standard_normal((90, 4)) + 3.0 * np.eye(3, 4)[y]
    rec = ContextRecognizer(THREE, base_estimator="svl", binding="random").fit(X, y)
    copy = pickle.loads(pickle.dumps(rec))
    boxes = {b: c.predict(X) for b, c in rec.classifiers_.items()}
    assert len(boxes) == 3 and copy.binding_ == rec.binding_
    assert all(np.array_equal(copy.classifiers_[b].predict(X), p) for b, p in boxes.items())
    rec.fit(X, y)  # fitted again: the same model
    assert all(np.array_equal(rec.classifiers_[b].predict(X), p) for b, p in boxes.items())

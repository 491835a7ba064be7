"""The paper's base classifiers and the per-box pipeline built around them.

``rf`` random forest with 20 trees, ``nb`` Gaussian naive Bayes, ``nn`` 1-nearest
neighbour, ``svl`` SVC with a linear kernel and ``svr`` SVC with an RBF kernel (both
one-vs-one, scikit-learn's multiclass scheme for SVC); scikit-learn defaults otherwise.

Every box classifier (and Plain) is ``StandardScaler -> MutualInfoSelector(50%) -> model``.
Standardisation decision: raw DWT features differ in scale by orders of magnitude (MAV of
cA3 vs SSC rates in [0, 1]), which ruins distance- and margin-based models (nn, svl, svr);
the scaler is fitted on the training part only. It is applied before every model, since
it changes little or nothing for the others: trees are invariant to monotone maps and the
kNN mutual-information estimate standardises anyway. Gaussian NB is invariant to
per-feature affine maps only up to its ``var_smoothing``, which adds 1e-9 x the largest
feature variance to every variance: on unscaled features of very different scales that
floor can swamp the small-scale ones, so scaling can change (and there improves) NB's
predictions. Set ``standardize=False`` to reproduce an unscaled pipeline.
"""

from __future__ import annotations

from sklearn.ensemble import RandomForestClassifier
from sklearn.naive_bayes import GaussianNB
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from ctxnet.recognizers.selection import MutualInfoSelector

CLASSIFIERS = ("rf", "nb", "nn", "svl", "svr")


def make_classifier(name: str, random_state: int = 0):
    """A fresh, unfitted base classifier by its paper name."""
    if name == "rf":
        return RandomForestClassifier(n_estimators=20, random_state=random_state)
    if name == "nb":
        return GaussianNB()
    if name == "nn":
        return KNeighborsClassifier(n_neighbors=1)
    if name == "svl":
        return SVC(kernel="linear", decision_function_shape="ovo", random_state=random_state)
    if name == "svr":
        return SVC(kernel="rbf", decision_function_shape="ovo", random_state=random_state)
    raise ValueError(f"unknown classifier {name!r}; choose one of {', '.join(CLASSIFIERS)}")


def box_pipeline(base_estimator, selection_ratio: float = 0.5, standardize: bool = True,
                 random_state: int = 0) -> Pipeline:
    """``scaler -> mutual-information selection -> classifier`` for one box.

    ``base_estimator`` is a paper name (``"svl"`` ...) or any scikit-learn classifier
    (cloned, so the argument itself is never fitted).
    """
    from sklearn.base import clone

    model = (make_classifier(base_estimator, random_state) if isinstance(base_estimator, str)
             else clone(base_estimator))
    steps = [("scale", StandardScaler())] if standardize else []
    if selection_ratio < 1.0:
        steps.append(("select", MutualInfoSelector(ratio=selection_ratio,
                                                   random_state=random_state)))
    steps.append(("model", model))
    return Pipeline(steps)

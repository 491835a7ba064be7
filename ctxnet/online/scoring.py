"""From a segment's windows to one decision: per-window box scores, combined.

Per-window scores (``score``):

- ``"decision"``: the model's decision function. For a one-vs-one SVC (the paper's
  ``svl``/``svr``) the class ranking is the *vote count* of the pairwise classifiers,
  libsvm's own rule, so the per-window argmax (first class on ties) is exactly
  ``predict``; the confidence logits are scikit-learn's one-vs-rest transform of the
  same values (votes plus a bounded margin term). Other models: the scores as given.
- ``"proba"``: ``predict_proba``; ranking and confidence both use the probabilities.
- ``"predict"``: one-hot of ``predict`` (any classifier).
- ``"auto"`` (default): ``decision`` where the model has a decision function, else
  ``proba``, else ``predict``. Every choice keeps argmax equal to ``predict`` for
  scikit-learn's classifiers; ``proba`` on an SVC fitted with ``probability=True`` does
  not (Platt scaling), which is why ``auto`` prefers the decision function.

Combining the windows of a segment (``combine``):

- ``"mean"`` (default): mean ranking score over the windows, argmax (first on ties);
- ``"vote"``: majority of the per-window classes, ties to the larger mean score.

The confidence in [0, 1] is the mean probability of the chosen class (``proba``,
``predict``: the share of windows voting for it) or, for decision scores, its softmax
probability ``softmax(mean logits / temperature)``. The latter is a score, not a
calibrated probability: for a one-vs-one SVC whose windows all agree it is about 0.64 in a
6-class box and 0.67 in a 3-class box at ``temperature=1`` (a lower temperature spreads
it), so ``reject_below`` must be chosen per classifier.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

SCORES = ("auto", "proba", "decision", "predict")
COMBINE = ("mean", "vote")


@dataclass(frozen=True)
class WindowScores:
    """Scores of each window of one segment for the classes of one box.

    Attributes
    ----------
    classes : ndarray of shape (k,)
        The classes scored (the box's classes, sorted).
    rank : ndarray of shape (n_windows, k)
        Per-window ranking scores (argmax, first on ties, is the window's class).
    logits : ndarray of shape (n_windows, k) or None
        Confidence logits of decision scores; None when ``rank`` are probabilities.
    kind : str
        The score used (``proba``, ``decision`` or ``predict``).
    """

    classes: np.ndarray
    rank: np.ndarray
    logits: np.ndarray | None
    kind: str

    def restrict(self, classes) -> WindowScores:
        """The columns of ``classes`` only (probabilities renormalised)."""
        classes = np.asarray(classes)
        if np.array_equal(classes, self.classes):
            return self
        missing = sorted(set(classes.tolist()) - set(self.classes.tolist()))
        if missing:
            raise ValueError(f"the scorer gives no score for the box classes {missing}")
        cols = np.searchsorted(self.classes, classes)
        rank = self.rank[:, cols]
        if self.logits is None:
            rank = rank / np.maximum(rank.sum(axis=1, keepdims=True), np.finfo(float).tiny)
        logits = None if self.logits is None else self.logits[:, cols]
        return WindowScores(classes, rank, logits, self.kind)


def resolve_kind(estimator, kind: str = "auto") -> str:
    """The score ``kind`` means for ``estimator`` (see the module docstring)."""
    if kind not in SCORES:
        raise ValueError(f"score must be one of {SCORES}, not {kind!r}")
    if kind == "auto":
        for name, method in (("decision", "decision_function"), ("proba", "predict_proba")):
            if hasattr(estimator, method):
                return name
        return "predict"
    method = {"decision": "decision_function", "proba": "predict_proba"}.get(kind)
    if method and not hasattr(estimator, method):
        raise ValueError(f"score={kind!r} needs {method}, which {type(estimator).__name__} lacks")
    return kind


def _final_step(estimator):
    return estimator.steps[-1][1] if hasattr(estimator, "steps") else estimator


def ovo_scores(dec: np.ndarray, n_classes: int) -> tuple[np.ndarray, np.ndarray]:
    """Votes and one-vs-rest confidences from one-vs-one decision values.

    Pair ``(i, j)`` (in scikit-learn's order ``(0,1), (0,2), ...``) votes for ``i`` when
    its value is positive, else for ``j`` (libsvm's rule). The confidences are
    ``votes + s / (3 (|s| + 1))`` with ``s`` the summed signed values per class, the
    transform of scikit-learn's ``decision_function_shape="ovr"``.
    """
    first, second = _pair_indicators(n_classes)
    positive = (dec > 0).astype(np.float64)
    # Small matrix products: one pass instead of a Python loop over the pairs.
    votes = positive @ first + (1.0 - positive) @ second
    summed = dec @ (first - second)
    return votes, votes + summed / (3 * (np.abs(summed) + 1))


@lru_cache(maxsize=None)
def _pair_indicators(n_classes: int) -> tuple[np.ndarray, np.ndarray]:
    """(n_pairs, n_classes) indicators of the first and second class of each pair."""
    pairs = [(i, j) for i in range(n_classes) for j in range(i + 1, n_classes)]
    first, second = np.zeros((len(pairs), n_classes)), np.zeros((len(pairs), n_classes))
    for k, (i, j) in enumerate(pairs):
        first[k, i] = second[k, j] = 1.0
    return first, second


def estimator_scores(estimator, X, kind: str = "auto", *, resolved: bool = False
                     ) -> WindowScores:
    """Per-window scores of a fitted scikit-learn classifier (or pipeline) on ``X``.

    ``resolved=True`` says ``kind`` already is :func:`resolve_kind`'s answer (a scorer
    resolves once per classifier, not per decision).
    """
    kind = kind if resolved else resolve_kind(estimator, kind)
    classes = np.asarray(estimator.classes_)
    if kind == "proba":
        return WindowScores(classes, np.asarray(estimator.predict_proba(X), float), None, kind)
    if kind == "predict":
        rank = (np.asarray(estimator.predict(X))[:, None] == classes[None, :]).astype(float)
        return WindowScores(classes, rank, None, kind)
    return decision_scores(estimator.decision_function(X), classes, is_ovo(estimator))


def is_ovo(estimator) -> bool:
    """Whether the (final) model's decision values are one-vs-one pairs (SVC's default)."""
    return getattr(_final_step(estimator), "decision_function_shape", None) == "ovo"


def has_pairwise_coef(estimator) -> bool:
    """Whether the (final) model's ``coef_`` rows are class pairs: an SVC's or NuSVC's are,
    whatever its ``decision_function_shape`` (``"ovr"`` reshapes the decision values, not
    the coefficients)."""
    from sklearn.svm import SVC, NuSVC

    return isinstance(_final_step(estimator), (SVC, NuSVC))


def decision_scores(dec, classes: np.ndarray, ovo: bool) -> WindowScores:
    """Window scores from decision values: binary ``(n,)``, one-vs-one pairs or per class."""
    dec = np.asarray(dec, dtype=float)
    if dec.ndim == 1:  # binary: positive values mean classes[1]
        dec = np.stack([-dec, dec], axis=1)
    elif ovo and classes.size > 2:
        votes, logits = ovo_scores(dec, classes.size)
        return WindowScores(classes, votes, logits, "decision")
    return WindowScores(classes, dec, dec, "decision")


def softmax(z: np.ndarray) -> np.ndarray:
    e = np.exp(z - z.max())
    return e / e.sum()


def combine(scores: WindowScores, how: str = "mean", temperature: float = 1.0
            ) -> tuple[int, float, np.ndarray]:
    """Index of the chosen class, its confidence and the mean ranking scores."""
    if how not in COMBINE:
        raise ValueError(f"combine must be one of {COMBINE}, not {how!r}")
    mean = scores.rank.mean(axis=0)
    if how == "mean":
        best = int(np.argmax(mean))
    else:
        counts = np.bincount(scores.rank.argmax(axis=1), minlength=mean.size)
        tied = np.flatnonzero(counts == counts.max())
        best = int(tied[np.argmax(mean[tied])])
    if scores.logits is None:
        confidence = float(mean[best])
    else:
        confidence = float(softmax(scores.logits.mean(axis=0) / temperature)[best])
    return best, confidence, mean

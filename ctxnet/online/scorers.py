"""Box scorers: what the controller asks a recognizer for, whatever kind it is.

A scorer answers ``scores(box, X) -> WindowScores`` for the objects ``X`` (feature rows
or raw windows) with the classifier of ``box``, restricted to that box's classes.

- :class:`ClassifierScorer`: recognizers with one scikit-learn classifier per box
  (``classifiers_[box]``, e.g. :class:`ctxnet.recognizers.ContextRecognizer`);
- :class:`FoldedLinearScorer`: the same for linear box pipelines (``svl``), folded into
  one matrix product (``Controller(..., fold_linear=True)``);
- :class:`BoxProbaScorer`: recognizers scoring every box at once,
  ``box_proba(X) -> (n, n_boxes, C)`` (e.g. ``CtxNetClassifier``), or any such callable
  (an onnxruntime session, :mod:`ctxnet.online.onnx_export`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from contextlib import contextmanager

import numpy as np

from ctxnet.online.scoring import (
    WindowScores,
    decision_scores,
    estimator_scores,
    has_pairwise_coef,
    is_ovo,
    resolve_kind,
)


class ClassifierScorer:
    """Scores from ``recognizer.classifiers_[box]`` (see :mod:`ctxnet.online.scoring`)."""

    def __init__(self, recognizer, kind: str = "auto"):
        self.recognizer = recognizer
        self.kind = kind
        # Resolved once: an impossible choice fails now, not mid-stream.
        self.kinds = {b: resolve_kind(clf, kind) for b, clf in recognizer.classifiers_.items()}

    def scores(self, box: int, X) -> WindowScores:
        classes = self.recognizer.bound_.box_classes[box]
        return estimator_scores(self.recognizer.classifiers_[box], X, self.kinds[box],
                                resolved=True).restrict(classes)


class BoxProbaScorer:
    """Scores from a function giving every box's class probabilities ``(n, n_boxes, C)``.

    Parameters
    ----------
    proba : callable
        ``proba(X) -> ndarray (n, n_boxes, C)``.
    box_classes : sequence of sequences of int
        Class set of each box.
    """

    kind = "proba"

    def __init__(self, proba: Callable[[np.ndarray], np.ndarray], box_classes):
        self.proba = proba
        self.box_classes = [np.asarray(c) for c in box_classes]

    def scores(self, box: int, X) -> WindowScores:
        p = np.asarray(self.proba(X), dtype=np.float64)[:, box, :]
        return WindowScores(np.arange(p.shape[1]), p, None, "proba").restrict(self.box_classes[box])


def make_scorer(recognizer, kind: str = "auto", fold: bool = False):
    """The scorer a fitted recognizer supports (clear error when it supports none).

    ``fold=True`` asks for :class:`FoldedLinearScorer` (decision scores only).
    """
    if getattr(recognizer, "bound_", None) is None:
        raise TypeError(f"{type(recognizer).__name__} has no box structure (bound_): fit a "
                        "context-dependent recognizer before building a controller")
    if fold:
        if kind not in ("auto", "decision") or not hasattr(recognizer, "classifiers_"):
            raise ValueError("fold_linear=True needs scikit-learn box pipelines scored by "
                             f"their decision function, not score={kind!r} on "
                             f"{type(recognizer).__name__}")
        return FoldedLinearScorer(recognizer)
    if hasattr(recognizer, "classifiers_"):
        return ClassifierScorer(recognizer, kind)
    if hasattr(recognizer, "box_proba"):
        if kind not in ("auto", "proba"):
            raise ValueError(f"{type(recognizer).__name__} gives probabilities only; "
                             f"score={kind!r} is not available")
        return BoxProbaScorer(recognizer.box_proba, recognizer.bound_.box_classes)
    raise TypeError(f"{type(recognizer).__name__} offers neither classifiers_[box] nor "
                    "box_proba(X): the controller cannot score its boxes")


def fold_linear(pipeline) -> tuple[np.ndarray, np.ndarray]:
    """``(W, c)`` with ``X @ W.T + c`` equal to a linear pipeline's decision values.

    The pipeline is ``[StandardScaler] -> [feature selector] -> linear model`` (e.g. the
    box pipeline of ``svl``: a linear-kernel SVC has ``coef_`` and ``intercept_``). The
    scaler and the selection are folded into the model's coefficients, so the decision
    values are one matrix product; they equal the pipeline's up to floating-point
    rounding (about 1e-15 relative).

    Raises
    ------
    TypeError
        For a step that is neither a scaler, a selector nor a final linear model.
    """
    from sklearn.preprocessing import StandardScaler

    steps = [s for _, s in pipeline.steps] if hasattr(pipeline, "steps") else [pipeline]
    *prefix, model = steps
    if getattr(model, "kernel", "linear") != "linear" or not hasattr(model, "coef_"):
        raise TypeError(f"{type(model).__name__} is not a linear model: nothing to fold")
    # The input map so far: x -> (x[columns] - offset) / scale.
    columns = np.arange(pipeline.n_features_in_)
    offset, scale = np.zeros(columns.size), np.ones(columns.size)
    for step in prefix:
        if isinstance(step, StandardScaler):
            mean = step.mean_ if step.with_mean else 0.0
            unit = step.scale_ if step.with_std else 1.0
            offset, scale = offset + mean * scale, scale * unit
        elif hasattr(step, "get_support"):
            keep = step.get_support()
            columns, offset, scale = columns[keep], offset[keep], scale[keep]
        else:
            raise TypeError(f"cannot fold the pipeline step {type(step).__name__}")
    coef = np.asarray(model.coef_, dtype=float) / scale
    W = np.zeros((coef.shape[0], pipeline.n_features_in_))
    W[:, columns] = coef
    return W, np.asarray(model.intercept_, dtype=float) - coef @ offset


class FoldedLinearScorer:
    """Decision scores of linear box pipelines as one matrix product per decision.

    The fast path for ``svl``: :func:`fold_linear` of every box's pipeline, scored like
    :class:`ClassifierScorer` with ``score="decision"``. Decisions equal the pipeline's
    except where a pairwise decision value is within rounding (~1e-15) of zero.
    """

    kind = "decision"

    def __init__(self, recognizer):
        self.recognizer = recognizer
        self.maps = {b: fold_linear(clf) for b, clf in recognizer.classifiers_.items()}
        # The folded map gives the coefficients' values: pairs for an SVC even with "ovr".
        self.ovo = {b: is_ovo(clf) or has_pairwise_coef(clf)
                    for b, clf in recognizer.classifiers_.items()}

    def scores(self, box: int, X) -> WindowScores:
        W, c = self.maps[box]
        dec = np.asarray(X, dtype=float) @ W.T + c
        clf = self.recognizer.classifiers_[box]
        dec = dec[:, 0] if W.shape[0] == 1 else dec  # binary models: one column
        return decision_scores(dec, np.asarray(clf.classes_), self.ovo[box]).restrict(
            self.recognizer.bound_.box_classes[box])


@contextmanager
def torch_threads(n: int | None):
    """torch's intra-op threads set to ``n`` for the block (no-op without torch or n)."""
    torch = sys.modules.get("torch")  # a recognizer with a torch network has imported it
    if n is None or torch is None:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def fitted_window(recognizer, features, input_kind: str) -> int | None:
    """Window length (samples) the model was fitted on, where it says (else None)."""
    if input_kind == "windows":
        shape = getattr(recognizer, "window_shape_", None)
        return None if shape is None else int(shape[0])
    parts = [features, *(t for _, t in getattr(features, "transformer_list", []))]
    for part in parts:  # a feature extractor, or the first of a FeatureUnion that knows it
        n = getattr(part, "n_samples_in_", None)
        if n is not None:
            return int(n)
    return None

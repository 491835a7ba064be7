"""What a fitted CtxNet predicts, box by box: a mixin of :class:`ctxnet.models.CtxNetClassifier`.

It reads the fit's ``network_`` and ``features_`` (the fitted extractor, or None where the
objects are given as ``X``); the box state machine that decodes these predictions is
:class:`ctxnet.recognizers.BoxRecognizerMixin`.
"""

from __future__ import annotations

import numpy as np
import torch
from sklearn.utils.validation import check_is_fitted

from ctxnet.models.expansion import check_objects, network_objects
from ctxnet.models.network import batched_logits


class BoxPredictionMixin:
    """Masked logits, predictions and probabilities of every box."""

    def preprocess(self, X) -> np.ndarray:
        """The network's input for ``X``: the features it computes itself (``features_``),
        or ``X`` as given; what an exported network (:mod:`ctxnet.online.onnx_export`) takes."""
        check_is_fitted(self, "network_")
        return network_objects(self.features_, check_objects(self, X))

    def box_logits(self, X) -> torch.Tensor:
        """Masked logits ``(n, n_boxes, C)`` (``-inf`` outside each box's classes)."""
        objects = self.preprocess(X)  # first: it checks that the network is fitted
        return batched_logits(self.network_, objects)

    def box_predictions(self, X) -> dict[int, np.ndarray]:
        """Every box's prediction for every object (argmax of its masked logits, one pass)."""
        preds = self.box_logits(X).argmax(dim=-1).numpy()
        return {b: preds[:, b] for b in range(preds.shape[1])}

    def predict_box(self, box: int, X) -> np.ndarray:
        """Predictions of ``box`` (argmax of its masked logits) for every object."""
        return self.box_logits(X)[:, box].argmax(dim=-1).numpy()

    def box_proba(self, X) -> np.ndarray:
        """Class probabilities of every box ``(n, n_boxes, C)``; exactly 0 outside the box."""
        return torch.softmax(self.box_logits(X), dim=-1).numpy()

    def predict_proba(self, X) -> np.ndarray:
        """Probabilities of the initial box (plain: the only head) over all classes."""
        return self.box_proba(X)[:, 0, :]

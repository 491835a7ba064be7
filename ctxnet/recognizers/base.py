"""What every box recognizer shares: binding resolution and the box state machine.

:class:`BoxRecognizerMixin` is the one home of the paper's multi-classifier state machine,
used by the scikit-learn :class:`ctxnet.recognizers.ContextRecognizer` and by
:class:`ctxnet.models.CtxNetClassifier` alike. A subclass says how a box predicts
(:meth:`BoxRecognizerMixin.predict_box`) and how OCtx chooses a binding
(``_choose_binding``); the mixin resolves the binding mode (``"random"``: RCtx,
``"optimised"``: OCtx, or an explicit tuple), checks that the classes fit the structure,
and decodes.

Two readings of ``X``:

- :meth:`~BoxRecognizerMixin.predict` is *stateless*: every row is decided in the initial
  box (over all C classes), a context-free reading. It is what scikit-learn's ``score``,
  ``cross_val_score`` and ``GridSearchCV`` see, so they give meaningful numbers
  (initial-box accuracy).
- :meth:`~BoxRecognizerMixin.decode` reads the rows as *one sequence* of contractions from
  the initial box, through the state machine (:meth:`~BoxRecognizerMixin.decide`,
  :meth:`~BoxRecognizerMixin.reset`, ``state_``: the stack of open boxes).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from sklearn.utils.validation import check_is_fitted

from ctxnet.boxes import BoxStructure

#: Binding modes of every box recognizer (CtxNet also accepts ``"plain"``: no boxes).
BINDING_MODES = ("random", "optimised")


def as_structure(structure) -> BoxStructure:
    """Accept a BoxStructure, a YAML path or a mapping (e.g. a Hydra config)."""
    if isinstance(structure, BoxStructure):
        return structure
    if isinstance(structure, (str, Path)):
        return BoxStructure.from_yaml(structure)
    return BoxStructure.from_dict(structure)


def check_class_range(y: np.ndarray, structure: BoxStructure) -> None:
    """Clear error when the classes of ``y`` are not among the structure's 0..C-1."""
    n_classes = structure.n_classes
    present = np.unique(y)
    if not set(present.tolist()) <= set(range(n_classes)):
        raise ValueError(
            f"classes {present.tolist()} do not fit structure {structure.name!r} with "
            f"{n_classes} classes 0..{n_classes - 1}: data and structure must agree in number"
        )


@dataclass(frozen=True)
class Decision:
    """One decision of the state machine."""

    box: int  # box whose classifier decided
    predicted_class: int
    movement: str
    opened: int | None  # box entered by this decision
    closed: int | None  # box left by this decision


class BoxRecognizerMixin:
    """Binding resolution, the box state machine and the two readings of ``X``.

    Subclasses set ``binding`` and ``random_state`` parameters, implement
    :meth:`predict_box` and ``_choose_binding(structure, X, y)`` (OCtx, returning a
    :class:`ctxnet.criteria.BindingChoice`), and after fitting hold ``bound_`` (the
    :class:`ctxnet.boxes.BoundStructure`, or ``None`` without boxes).
    """

    binding_modes: tuple[str, ...] = BINDING_MODES

    # -- fitting ---------------------------------------------------------------------------
    def _resolve_binding(self, structure: BoxStructure, X, y,
                         **search) -> tuple[int, ...] | None:
        """The binding to fit (``None``: no boxes); sets ``choice_`` (OCtx's search).

        ``search`` goes to ``_choose_binding`` (e.g. the protocol's shared fit caches).
        """
        self.choice_ = None
        binding = self.binding
        self._check_binding_mode()
        if isinstance(binding, str):
            if binding == "random":
                return structure.sample_bindings(1, seed=int(self.random_state))[0]
            if binding == "optimised":
                self.choice_ = self._choose_binding(structure, X, y, **search)
                return self.choice_.binding
            return None
        return tuple(int(c) for c in binding)

    def _check_binding_mode(self) -> None:
        """Clear error for a binding that is neither a known mode nor a tuple."""
        if isinstance(self.binding, str) and self.binding not in self.binding_modes:
            raise ValueError(f"binding must be one of {self.binding_modes} or a tuple, "
                             f"not {self.binding!r}")

    def _bind(self, structure: BoxStructure | None, binding) -> None:
        """Set ``bound_`` and ``binding_`` (both ``None`` without boxes)."""
        self.bound_ = None if binding is None else structure.bind(binding)
        self.binding_ = None if binding is None else self.bound_.binding

    def _choose_binding(self, structure, X, y, **search):
        raise NotImplementedError

    # -- prediction ------------------------------------------------------------------------
    def predict_box(self, box: int, X) -> np.ndarray:
        """Predictions of ``box``'s classifier for every row of ``X``."""
        raise NotImplementedError

    def box_predictions(self, X) -> dict[int, np.ndarray]:
        """Every box's predictions for every object (the protocol's lookup)."""
        return {b: self.predict_box(b, X) for b in range(self._n_boxes())}

    def predict(self, X) -> np.ndarray:
        """Stateless: every row decided in the initial box (a context-free reading)."""
        return self.predict_box(0, X)

    def _n_boxes(self) -> int:
        check_is_fitted(self, "bound_")
        return 1 if self.bound_ is None else len(self.bound_.box_classes)

    # -- the state machine -----------------------------------------------------------------
    def reset(self) -> None:
        """Back to the initial box."""
        self.state_ = [0]

    @property
    def current_box(self) -> int:
        return self.state_[-1]

    def _check_boxes(self) -> None:
        check_is_fitted(self, "bound_")
        if self.bound_ is None:
            raise ValueError(f"binding={self.binding!r} has no boxes to decide in; use predict")

    def decide(self, x) -> Decision:
        """Classify one object with the current box's classifier and apply the transition."""
        self._check_boxes()
        box = self.current_box
        return self.apply(box, int(self.predict_box(box, np.asarray(x)[None])[0]))

    def apply(self, box: int, predicted: int) -> Decision:
        """Apply the transition of class ``predicted`` in ``box`` (must be the current box)."""
        if box != self.current_box:
            raise ValueError(f"box {box} is not the current box {self.current_box}")
        transition = self.bound_.transitions[box][predicted]
        if transition.is_close:
            self.state_.pop()
            return Decision(box, predicted, transition.movement, None, box)
        if transition.child is not None:
            self.state_.append(transition.child)
        return Decision(box, predicted, transition.movement, transition.child, None)

    def decode(self, X) -> list[Decision]:
        """Decode the rows of ``X`` as one sequence of contractions from the initial box.

        Every box predicts every row once (one pass); the decisions are those of
        :meth:`decide` row by row (for a network, up to float32 rounding: a batch and a
        single row round by ~1e-7 differently, which can flip a near-tie of two classes).
        """
        self._check_boxes()
        preds = self.box_predictions(X)
        self.reset()
        return [self.apply(self.current_box, int(preds[self.current_box][i]))
                for i in range(len(preds[0]))]

"""Plain and context-dependent recognizers, scikit-learn compatible.

:class:`PlainRecognizer` is the context-free baseline: one classifier over all C classes
with the same pipeline (scaling, mutual-information selection) as the initial classifier,
so Plain and RCtx differ only by context. :class:`ContextRecognizer` is the paper's
multi-classifier system: the initial classifier plus one classifier per box, decoded by the
box state machine.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted

from ctxnet.boxes import BoxStructure
from ctxnet.recognizers.bank import ClassifierBank, PrefixCache
from ctxnet.recognizers.octx import choose_binding

BINDING_MODES = ("random", "optimised")


def as_structure(structure) -> BoxStructure:
    """Accept a BoxStructure, a YAML path or a mapping (e.g. a Hydra config)."""
    if isinstance(structure, BoxStructure):
        return structure
    if isinstance(structure, (str, Path)):
        return BoxStructure.from_yaml(structure)
    return BoxStructure.from_dict(structure)


class PlainRecognizer(ClassifierMixin, BaseEstimator):
    """Context-free baseline: one ``scaler -> MI selection -> classifier`` over all classes.

    Parameters
    ----------
    base_estimator : str or classifier
        ``rf``, ``nb``, ``nn``, ``svl``, ``svr`` or any scikit-learn classifier.
    selection_ratio : float
        Share of features kept by mutual information (the paper: 0.5).
    standardize : bool
        Scale features before the model (see :mod:`ctxnet.recognizers.classifiers`).
    random_state : int
    """

    def __init__(self, base_estimator="svl", selection_ratio=0.5, standardize=True, random_state=0):
        self.base_estimator = base_estimator
        self.selection_ratio = selection_ratio
        self.standardize = standardize
        self.random_state = random_state

    def fit(self, X, y, bank: ClassifierBank | None = None, prefix_cache: PrefixCache | None = None):
        """Fit on features ``X`` and classes ``y``.

        ``bank`` (fitted box classifiers of this training part) and ``prefix_cache`` let the
        protocol share fits between methods and classifiers; users leave them out.
        """
        X, y = np.asarray(X), np.asarray(y)
        bank = bank or ClassifierBank(self.base_estimator, X, y, prefix_cache=prefix_cache,
                                      **self._pipeline_params())
        self.classes_ = np.unique(y)
        self.pipeline_ = bank.pipeline(tuple(self.classes_))
        return self

    def predict(self, X):
        check_is_fitted(self, "pipeline_")
        return self.pipeline_.predict(np.asarray(X))

    def _pipeline_params(self) -> dict:
        return {"selection_ratio": self.selection_ratio, "standardize": self.standardize,
                "random_state": self.random_state}


@dataclass(frozen=True)
class Decision:
    """One decision of the state machine."""

    box: int  # box whose classifier decided
    predicted_class: int
    movement: str
    opened: int | None  # box entered by this decision
    closed: int | None  # box left by this decision


class ContextRecognizer(PlainRecognizer):
    """The context-dependent multi-classifier system (Plain's pipeline in every box).

    Parameters
    ----------
    structure : BoxStructure, path or mapping
    base_estimator, selection_ratio, standardize, random_state : as for Plain.
    binding : "random", "optimised" or a tuple
        ``"random"`` (RCtx): a feasible binding drawn with ``random_state``;
        ``"optimised"`` (OCtx): the binding maximising inner-CV SqCov on the training data
        (see :mod:`ctxnet.recognizers.octx`); a tuple: that binding (validated).
    inner_folds, n_repeats : inner cross-validation of OCtx (3 folds, R = 20 draws).
    max_exhaustive : int
        OCtx searches exhaustively up to this many feasible bindings, else evolutionarily.
    search_params : dict or None
        Parameters of the evolutionary algorithm.
    reuse_fits : bool
        OCtx fits each class set once per inner fold (default); ``False`` refits for every
        candidate binding (same result, much slower: the benchmark's reference).

    Attributes
    ----------
    binding_, bound_ : the binding and its state-machine tables.
    classifiers_ : dict box index -> fitted pipeline.
    state : list of open box indices, the initial box first.

    Notes
    -----
    ``predict(X)`` decodes the rows of ``X`` as *one sequence* of contractions starting in
    the initial box, and returns the predicted classes; :meth:`decide` takes one object at
    a time from the current state and :meth:`reset` returns to the initial box.
    """

    def __init__(self, structure=None, base_estimator="svl", binding="random",
                 selection_ratio=0.5, standardize=True, inner_folds=3, n_repeats=20,
                 max_exhaustive=5000, search_params=None, reuse_fits=True, random_state=0):
        super().__init__(base_estimator, selection_ratio, standardize, random_state)
        self.structure = structure
        self.binding = binding
        self.inner_folds = inner_folds
        self.n_repeats = n_repeats
        self.max_exhaustive = max_exhaustive
        self.search_params = search_params
        self.reuse_fits = reuse_fits

    def fit(self, X, y, bank: ClassifierBank | None = None, prefix_cache: PrefixCache | None = None):
        X, y = np.asarray(X), np.asarray(y)
        structure = as_structure(self.structure)
        n_classes = structure.n_classes
        present = np.unique(y)
        if not set(present.tolist()) <= set(range(n_classes)):
            raise ValueError(
                f"classes {present.tolist()} do not fit structure {structure.name!r} with "
                f"{n_classes} classes 0..{n_classes - 1}: data and structure must agree in number"
            )
        self.structure_ = structure
        self.choice_ = None
        if isinstance(self.binding, str):
            if self.binding not in BINDING_MODES:
                raise ValueError(f"binding must be one of {BINDING_MODES} or a tuple, not {self.binding!r}")
            if self.binding == "random":
                binding = structure.sample_bindings(1, seed=self.random_state)[0]
            else:
                self.choice_ = choose_binding(
                    structure, self.base_estimator, X, y, inner_folds=self.inner_folds,
                    n_repeats=self.n_repeats, random_state=self.random_state,
                    max_exhaustive=self.max_exhaustive, search_params=self.search_params,
                    pipeline_params=self._pipeline_params(), prefix_cache=prefix_cache,
                    reuse=self.reuse_fits,
                )
                binding = self.choice_.binding
        else:
            binding = tuple(self.binding)
        self.bound_ = structure.bind(binding)
        self.binding_ = self.bound_.binding
        bank = bank or ClassifierBank(self.base_estimator, X, y, prefix_cache=prefix_cache,
                                      **self._pipeline_params())
        self.classifiers_ = {b: bank.pipeline(classes) for b, classes in enumerate(self.bound_.box_classes)}
        self.classes_ = np.arange(n_classes)
        self.pipeline_ = self.classifiers_[0]
        self.reset()
        return self

    # -- the state machine -------------------------------------------------------------
    def reset(self) -> None:
        """Back to the initial box."""
        self.state = [0]

    @property
    def current_box(self) -> int:
        return self.state[-1]

    def decide(self, x) -> Decision:
        """Classify one object with the current box's classifier and apply the transition."""
        check_is_fitted(self, "classifiers_")
        box = self.current_box
        predicted = int(self.classifiers_[box].predict(np.asarray(x).reshape(1, -1))[0])
        return self.apply(box, predicted)

    def apply(self, box: int, predicted: int) -> Decision:
        """Apply the transition of class ``predicted`` in ``box`` (must be the current box)."""
        if box != self.current_box:
            raise ValueError(f"box {box} is not the current box {self.current_box}")
        transition = self.bound_.transitions[box][predicted]
        if transition.is_close:
            self.state.pop()
            return Decision(box, predicted, transition.movement, None, box)
        if transition.child is not None:
            self.state.append(transition.child)
        return Decision(box, predicted, transition.movement, transition.child, None)

    def predict_sequence(self, X) -> list[Decision]:
        """Decode a sequence of objects from the initial box."""
        self.reset()
        return [self.decide(x) for x in np.asarray(X)]

    def predict(self, X):
        return np.array([d.predicted_class for d in self.predict_sequence(X)])

    def box_predictions(self, X) -> dict[int, np.ndarray]:
        """Every box classifier's predictions for every object (the protocol's lookup)."""
        check_is_fitted(self, "classifiers_")
        X = np.asarray(X)
        return {b: clf.predict(X) for b, clf in self.classifiers_.items()}

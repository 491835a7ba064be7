"""Plain and context-dependent recognizers, scikit-learn compatible.

:class:`PlainRecognizer` is the context-free baseline: one classifier over all C classes
with the same pipeline (scaling, mutual-information selection) as the initial classifier,
so Plain and RCtx differ only by context. :class:`ContextRecognizer` is the paper's
multi-classifier system: the initial classifier plus one classifier per box, decoded by the
box state machine of :class:`ctxnet.recognizers.base.BoxRecognizerMixin`.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from ctxnet.checks import is_integer, is_real
from ctxnet.recognizers.bank import ClassifierBank, PrefixCache
from ctxnet.recognizers.base import BoxRecognizerMixin, as_structure, check_class_range
from ctxnet.recognizers.octx import choose_binding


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

    def fit(self, X, y, bank: ClassifierBank | None = None,
            prefix_cache: PrefixCache | None = None, groups=None):
        """Fit on features ``X`` and classes ``y``.

        ``bank`` (fitted box classifiers of this training part) and ``prefix_cache`` let the
        protocol share fits between methods and classifiers; users leave them out.
        ``groups`` (each window's repetition) makes every inner split repetition-wise; a
        single classifier has none, so Plain ignores it.
        """
        self._check_params()
        X, y = validate_data(self, X, y)
        check_classification_targets(y)
        bank = bank or ClassifierBank(self.base_estimator, X, y, prefix_cache=prefix_cache,
                                      **self.pipeline_params())
        self.classes_ = np.unique(y)
        self.pipeline_ = bank.pipeline(tuple(self.classes_))
        return self

    def predict(self, X):
        """The class of every row of features ``X``."""
        check_is_fitted(self, "pipeline_")
        return self.pipeline_.predict(validate_data(self, X, reset=False))

    def _check_params(self) -> None:
        """Refuse, before any fit, what the protocol's config refuses for it (the estimator
        used directly has no such config in front of it)."""
        ratio = self.selection_ratio
        if not is_real(ratio) or not 0 < ratio <= 1:
            raise ValueError(f"selection_ratio={ratio!r}: must be in (0, 1], the share of "
                             "features kept (1: no selection)")
        seed = self.random_state
        if not is_integer(seed):
            raise ValueError(f"random_state={seed!r}: give an integer seed (the same seed, "
                             "the same fits and binding)")

    def pipeline_params(self) -> dict:
        """The box pipeline settings of this recognizer (see ``box_pipeline``)."""
        return {"selection_ratio": self.selection_ratio, "standardize": self.standardize,
                "random_state": self.random_state}


class ContextRecognizer(BoxRecognizerMixin, PlainRecognizer):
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
    structure_ : BoxStructure
    binding_, bound_ : the binding and its state-machine tables.
    choice_ : BindingChoice or None (only for ``"optimised"``)
    classifiers_ : dict box index -> fitted pipeline.
    state_ : list of open box indices, the initial box first.

    Notes
    -----
    ``predict(X)`` is stateless (every row decided by the initial classifier, over all
    classes); :meth:`decode` reads the rows as *one sequence* of contractions from the
    initial box; :meth:`decide` takes one object at a time from the current state and
    :meth:`reset` returns to the initial box (see :mod:`ctxnet.recognizers.base`).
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

    def fit(self, X, y, bank: ClassifierBank | None = None,
            prefix_cache: PrefixCache | None = None, groups=None):
        """Fit on features ``X`` and classes ``y`` (``bank``, ``prefix_cache``: as for Plain).

        ``groups`` (each window's repetition) makes OCtx's inner folds repetition-wise.
        """
        self._check_params()
        X, y = validate_data(self, X, y)
        check_classification_targets(y)
        structure = as_structure(self.structure)
        check_class_range(y, structure)
        self.structure_ = structure
        self._bind(structure, self._resolve_binding(structure, X, y, prefix_cache=prefix_cache,
                                                    groups=groups))
        bank = bank or ClassifierBank(self.base_estimator, X, y, prefix_cache=prefix_cache,
                                      **self.pipeline_params())
        self.classifiers_ = {b: bank.pipeline(classes)
                             for b, classes in enumerate(self.bound_.box_classes)}
        self.classes_ = np.arange(structure.n_classes)
        self.pipeline_ = self.classifiers_[0]
        self.reset()
        return self

    def _check_params(self) -> None:
        super()._check_params()
        if self.binding == "optimised":  # the settings of OCtx's inner validation
            for key, low in (("n_repeats", 1), ("inner_folds", 1)):
                value = getattr(self, key)
                if not is_integer(value) or value < low:
                    raise ValueError(f"{key}={value!r}: must be an integer >= {low}")

    def _choose_binding(self, structure, X, y, prefix_cache=None, groups=None):
        return choose_binding(
            structure, self.base_estimator, X, y, inner_folds=self.inner_folds,
            n_repeats=self.n_repeats, random_state=self.random_state,
            max_exhaustive=self.max_exhaustive, search_params=self.search_params,
            pipeline_params=self.pipeline_params(), prefix_cache=prefix_cache,
            reuse=self.reuse_fits, groups=groups,
        )

    def predict_box(self, box: int, X) -> np.ndarray:
        """Predictions of ``box``'s classifier for every row of ``X``."""
        check_is_fitted(self, "classifiers_")
        return self.classifiers_[box].predict(np.asarray(X))

    def box_predictions(self, X) -> dict[int, np.ndarray]:
        """Every box classifier's predictions for every row (the protocol's lookup)."""
        check_is_fitted(self, "classifiers_")
        return super().box_predictions(validate_data(self, X, reset=False))

    def predict(self, X) -> np.ndarray:
        """Stateless: every row decided by the initial classifier (over all classes)."""
        check_is_fitted(self, "classifiers_")
        return self.predict_box(0, validate_data(self, X, reset=False))

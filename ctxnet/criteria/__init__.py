"""The sequence criteria: what OCtx optimises and what the protocol scores.

Pure functions below every recognizer and model, so that both OCtx searches (the
scikit-learn one and CtxNet's) and the protocol use one objective:

- :mod:`~ctxnet.criteria.sequences`: the movement sequences (one per root-to-leaf path);
- :mod:`~ctxnet.criteria.metrics`: ZO and SqCov, the paper's formulas;
- :mod:`~ctxnet.criteria.scoring`: common-random-number draws and scoring by lookup;
- :mod:`~ctxnet.criteria.search`: the binding search over lookups (:func:`search_binding`).
"""

from ctxnet.criteria.metrics import first_error_positions, sequence_scores, zo_sqcov
from ctxnet.criteria.scoring import SequenceDraws, score_binding, score_plain
from ctxnet.criteria.search import BindingChoice, inner_draws, resolve_method, search_binding
from ctxnet.criteria.sequences import Step, format_sequence, movement_sequences, step_classes

__all__ = [
    "BindingChoice",
    "SequenceDraws",
    "Step",
    "first_error_positions",
    "format_sequence",
    "inner_draws",
    "movement_sequences",
    "resolve_method",
    "score_binding",
    "score_plain",
    "search_binding",
    "sequence_scores",
    "step_classes",
    "zo_sqcov",
]

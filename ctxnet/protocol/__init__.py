"""The experiment: outer folds, cells, resume, statistics and tables.

The sequence criteria it scores with (movement sequences, ZO/SqCov, scoring by lookup,
the binding search) live one layer down, in :mod:`ctxnet.criteria`; which recognizer a
cell holds is the caller's (``make_recognizer``, e.g. :class:`ctxnet.jobs.RecognizerFactory`).
The whole run with its files is :func:`ctxnet.protocol.experiment.run_experiment`.
"""

from ctxnet.protocol.cells import (
    SubjectCells,
    check_classes,
    choice_columns,
    evaluate_subject,
    evaluate_subjects,
    fit_params,
    outer_folds,
    run_fold,
    score_recognizer,
    subject_inputs,
)
from ctxnet.protocol.config import METHODS, ProtocolConfig, check_method, check_methods
from ctxnet.protocol.stats import block_ranks, pairwise_tests, significance_marks, wilcoxon_p

__all__ = [
    "METHODS",
    "ProtocolConfig",
    "SubjectCells",
    "block_ranks",
    "check_classes",
    "choice_columns",
    "check_method",
    "check_methods",
    "evaluate_subject",
    "evaluate_subjects",
    "fit_params",
    "outer_folds",
    "pairwise_tests",
    "run_fold",
    "score_recognizer",
    "significance_marks",
    "subject_inputs",
    "wilcoxon_p",
]

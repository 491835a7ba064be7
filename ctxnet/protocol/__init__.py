"""Evaluation protocol: sequences, ZO / SqCov, cross-validation, statistics and tables."""

from ctxnet.protocol.metrics import first_error_positions, sequence_scores, zo_sqcov
from ctxnet.protocol.stats import block_ranks, pairwise_tests, significance_marks, wilcoxon_p

__all__ = [
    "block_ranks",
    "first_error_positions",
    "pairwise_tests",
    "sequence_scores",
    "significance_marks",
    "wilcoxon_p",
    "zo_sqcov",
]

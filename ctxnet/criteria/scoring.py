"""Scoring sequences by lookup: the fast path of the protocol.

Before the first error a context recognizer is always in the true box of the step, so
SqCov and ZO need, per step, only the prediction of the true box's classifier for the drawn
object. With predictions computed once per (class set, test object), every binding is
scored without running a classifier again. :class:`ctxnet.recognizers.ContextRecognizer`
runs the full state machine; the tests check both agree.

Objects are drawn with replacement through common random numbers: for sequence ``g``,
repetition ``r`` and step ``t`` a uniform ``u[g][r, t]`` is drawn once, and the object is
the ``floor(u * n_c)``-th test object of the step's class ``c``. Every binding and method
(Plain, RCtx, OCtx) is therefore scored on draws that differ only where their class
sequences differ, which makes the comparison paired and the result independent of the
order in which bindings are scored.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ctxnet.criteria.metrics import leading_correct, sequence_scores
from ctxnet.criteria.sequences import Step, step_classes


class SequenceDraws:
    """Common random numbers for ``n_repeats`` object draws of every sequence.

    Parameters
    ----------
    sequences : list of list of Step
    n_repeats : int
        R of the paper (20).
    seed : int or numpy Generator
    """

    def __init__(self, sequences: Sequence[Sequence[Step]], n_repeats: int = 20, seed=0):
        rng = np.random.default_rng(seed)
        self.sequences = [list(s) for s in sequences]
        self.n_repeats = int(n_repeats)
        self.uniforms = [rng.random((self.n_repeats, len(s))) for s in self.sequences]

    def objects(self, classes: np.ndarray, u: np.ndarray, y_test: np.ndarray) -> np.ndarray:
        """Positions in the test set of the drawn objects for one sequence: (R, L)."""
        pools = self._pools(y_test)
        out = np.empty(u.shape, dtype=np.int64)
        for t, c in enumerate(classes):
            pool = pools.get(int(c))
            if pool is None:
                raise ValueError(f"the test part has no object of class {c}")
            out[:, t] = pool[np.minimum((u[:, t] * len(pool)).astype(np.int64), len(pool) - 1)]
        return out

    def _pools(self, y_test: np.ndarray) -> dict[int, np.ndarray]:
        # The same test part is scored for every binding: index its classes once.
        if getattr(self, "_pool_source", None) is not y_test:
            self._pool_source = y_test
            self._pool_cache = {int(c): np.flatnonzero(y_test == c) for c in np.unique(y_test)}
        return self._pool_cache


def score_binding(
    structure,
    binding: Sequence[int],
    draws: SequenceDraws,
    y_test: np.ndarray,
    predict_box: Callable[[int], np.ndarray],
) -> tuple[float, float]:
    """ZO and SqCov of a context recognizer with ``binding`` on the test part.

    ``predict_box(b)`` returns the predictions of box ``b``'s classifier (under
    ``binding``) for every test object; memoise it, it is called once per step.
    """
    leading, lengths = [], []
    for seq, u in zip(draws.sequences, draws.uniforms, strict=True):
        classes = step_classes(structure, seq, binding)
        objects = draws.objects(classes, u, y_test)
        correct = np.empty(objects.shape, dtype=bool)
        for t, step in enumerate(seq):
            correct[:, t] = predict_box(step.box)[objects[:, t]] == classes[t]
        leading.append(leading_correct(correct))
        lengths.append(np.full(len(correct), len(seq)))
    return _means(leading, lengths)


def score_plain(
    structure, binding: Sequence[int], draws: SequenceDraws, y_test: np.ndarray,
    predictions: np.ndarray,
) -> tuple[float, float]:
    """ZO and SqCov of a context-free classifier on the class sequences of ``binding``."""
    leading, lengths = [], []
    for seq, u in zip(draws.sequences, draws.uniforms, strict=True):
        classes = step_classes(structure, seq, binding)
        objects = draws.objects(classes, u, y_test)
        leading.append(leading_correct(predictions[objects] == classes[None, :]))
        lengths.append(np.full(len(objects), len(seq)))
    return _means(leading, lengths)


def _means(leading, lengths) -> tuple[float, float]:
    zo, sq = sequence_scores(np.concatenate(leading), np.concatenate(lengths))
    return float(zo.mean()), float(sq.mean())

"""OCtx for CtxNet: choose the binding through one shared masked head, without retraining.

The sklearn OCtx (:mod:`ctxnet.recognizers.octx`) fits one classifier per class set and
inner fold. A network cannot afford that, and does not need to: a box's decision is the
argmax of its logits restricted to its class set, so one network with a single *shared*
head over all C classes gives the decision of *any* box under *any* binding by masking.

Strategy (cost in brackets):

1. split the training part into inner folds (``inner_folds >= 2``: stratified k-fold;
   ``inner_folds <= 1``: one stratified ``val_fraction`` split);
2. per inner fold, train encoder + shared all-class head on the inner training part
   (*one training per inner fold*, each with its own early-stopping split) and compute its
   logits on the inner validation objects once;
3. per class set of the structure (``signalset3``: 21), the masked argmax of those logits;
4. score every candidate binding by lookup with the protocol's own
   :func:`~ctxnet.criteria.search_binding` (mean inner SqCov; exhaustive search up
   to ``max_exhaustive`` feasible bindings, else the evolutionary algorithm) - *no
   network is run again* (160 candidates cost a few milliseconds);
5. the caller then trains the final network (per-box heads) once, for the winner; with
   ``reuse_selection`` the selection networks, re-masked for the winner
   (:func:`ctxnet.models.network.remask`), join it in an ensemble at no extra training.

Total: ``max(1, inner_folds) + 1`` trainings instead of one per candidate binding.

With ``stop_below`` (the score another candidate input set already reached,
:mod:`ctxnet.models.inputs`), the folds stop as soon as no binding can beat it any more:
after k of n folds the best any binding can reach is (the best sum of SqCov over the k
folds + n - k) / n, every fold still to come counted as perfect
(:func:`best_reachable`). Exact: a stopped candidate would have lost.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from ctxnet.criteria import BindingChoice, inner_draws, resolve_method, search_binding
from ctxnet.data import kfold_splits, stratified_split
from ctxnet.models.heads import box_masks, masked_argmax, masked_log_softmax


def inner_splits(y: np.ndarray, inner_folds: int, val_fraction: float, seed: int,
                 groups=None):
    """The (train, validation) index pairs of the selection (see the module docstring).

    ``groups`` (the windows' repetitions) keeps every repetition on one side.
    """
    if inner_folds <= 1:
        train, val = stratified_split(y, val_fraction, seed, groups)
        if not len(val):
            raise ValueError("OCtx needs validation objects: set val_fraction > 0 or "
                             "inner_folds >= 2")
        return [(train, val)]
    return kfold_splits(y, inner_folds, seed, "CtxNet OCtx inner cross-validation", groups)


def fewest_training_repetitions(y, groups, inner_folds: int, val_fraction: float,
                                seed: int) -> int | None:
    """The fewest repetitions any inner fold of the selection trains on (:func:`inner_splits`
    with the fit's settings); None without ``groups`` (splits of windows)."""
    if groups is None:
        return None
    groups = np.asarray(groups)
    return min(np.unique(groups[train]).size
               for train, _ in inner_splits(y, inner_folds, val_fraction, seed, groups))


def choose_binding_masked(structure, y, train_logits: Callable, *, inner_folds=1,
                          val_fraction=0.2, n_repeats=20, random_state=0, max_exhaustive=5000,
                          search_params=None, groups=None, n_folds=None,
                          stop_below=None) -> BindingChoice | None:
    """The binding maximising inner SqCov, scored through one shared head per inner fold.

    Parameters
    ----------
    structure : BoxStructure
    y : the classes of the training part
    train_logits : callable
        ``train_logits(train, val, fold) -> (n_val, C)``: all-class logits on the objects
        ``val`` of a network trained on the objects ``train`` only (index arrays into the
        training part; the caller holds the objects, so it can also cut dense windows or
        augment copies of exactly the ``train`` objects); or ``(M, n_val, C)``, one row per
        member of an ensemble, scored as :class:`~ctxnet.models.network.Ensemble` decides:
        each member's probabilities inside a class set, averaged.
    inner_folds, val_fraction : see :func:`inner_splits`
    n_repeats, random_state, max_exhaustive, search_params : as for the sklearn OCtx.
    groups : array-like or None
        The windows' repetitions: every split repetition-wise.
    n_folds : int or None
        Train and score the first ``n_folds`` inner folds only (None: all); the cheap
        comparison of candidate inputs in :mod:`ctxnet.models.inputs`.
    stop_below : float or None
        A score to beat strictly (ties keep the earlier candidate): before each fold, stop
        and return ``None`` once no binding can beat it (:func:`best_reachable`; only with
        an exhaustive search, whose maximum is exact). None: every fold.

    Returns
    -------
    BindingChoice or None
        ``n_fits`` is the number of selection trainings; ``None``: stopped early.
    """
    class_sets = sorted(structure.class_sets())
    masks = box_masks(class_sets, structure.n_classes)
    lookups, y_val = [], []
    splits = inner_splits(y, inner_folds, val_fraction, random_state, groups)[:n_folds]
    draws = inner_draws(structure, n_repeats, random_state, len(splits))
    if stop_below is not None and resolve_method(structure, "auto", max_exhaustive) != "exhaustive":
        stop_below = None  # the evolutionary search's maximum is no exact bound
    for k, (train, val) in enumerate(splits):
        if stop_below is not None and best_reachable(
                structure, lookups, y_val, draws[:k], len(splits)) <= stop_below:
            return None
        preds = set_predictions(torch.as_tensor(np.asarray(train_logits(train, val, k))), masks)
        lookups.append({s: preds[:, i] for i, s in enumerate(class_sets)}.__getitem__)
        y_val.append(y[val])
    return search_binding(structure, lookups, y_val, draws, max_exhaustive=max_exhaustive,
                          search_params=search_params, seed=random_state, n_fits=len(lookups))


def set_predictions(logits: torch.Tensor, masks: torch.Tensor) -> np.ndarray:
    """``(n, n_sets)``: the class every set's classifier decides from all-class ``logits``
    ``(n, C)``, or from an ensemble's ``(M, n, C)`` as
    :class:`~ctxnet.models.network.Ensemble` decides (each member's probabilities inside
    the set, averaged)."""
    if logits.ndim == 3:
        logp = masked_log_softmax(logits[:, :, None, :], masks)  # (M, n, n_sets, C)
        return torch.logsumexp(logp, dim=0).argmax(dim=-1).numpy()
    return masked_argmax(logits[:, None, :], masks).numpy()


def held_out_log_loss(structure, y, held_out) -> float:
    """The mean negative log-likelihood of the true class on the selection's held-out
    objects: per inner fold, the mean over its validation objects and every class set of
    the feasible bindings that holds the object's class of the masked log-softmax of the
    shared head's logits (how surely any box that can decide the object decides it right);
    then the mean over the folds, each counting once, as the inner SqCov's folds do.

    A proper scoring rule over every held-out window, not the best binding's SqCov over a
    few inner sequences: the smooth ``input_criterion="nll"`` of
    :mod:`ctxnet.models.inputs`. ``held_out``: ``(val, logits)`` per fold, ``val`` an
    index array into ``y``, ``logits`` the ``(n_val, C)`` all-class logits on it.
    """
    class_sets = sorted(structure.class_sets())
    masks = box_masks(class_sets, structure.n_classes)
    losses = []
    for val, logits in held_out:
        true = torch.as_tensor(np.asarray(y)[val])
        logp = masked_log_softmax(torch.as_tensor(np.asarray(logits))[:, None, :], masks)
        holds = masks[:, true].T  # (n_val, n_sets): the sets that can decide the object
        picked = logp[torch.arange(len(true)), :, true]  # the true class in every set
        losses.append(float(-picked[holds].mean()))
    return float(np.mean(losses))


#: Added to every bound: float rounding of a mean of n SqCov values stays far below it.
_ROUNDING = 1e-9


def best_reachable(structure, lookups, y_val, draws, n_folds: int) -> float:
    """The highest mean inner SqCov over ``n_folds`` folds any binding can still reach.

    ``lookups``, ``y_val``, ``draws``: the folds scored so far (k of them, exhaustively);
    every fold still to come counts as perfect (SqCov 1): (best sum over the k + n - k) / n,
    plus a margin for float rounding, so that ``best_reachable(...) <= to_beat`` means that
    no binding can end above ``to_beat`` (with no fold scored: 1, which nothing exceeds).
    """
    k = len(lookups)
    if k == 0:
        return 1.0
    best = search_binding(structure, lookups, y_val, draws, method="exhaustive").score
    return (best * k + (n_folds - k)) / n_folds + _ROUNDING

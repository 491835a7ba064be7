"""OCtx's selection stage of :class:`ctxnet.models.CtxNetClassifier`.

The selection trains one plain network (a shared all-class head) per inner fold, finds the
best binding on their inner-validation logits (:func:`ctxnet.models.octx.choose_binding_masked`)
and, with candidate input sets (:mod:`ctxnet.models.inputs`), does both once per candidate
and keeps the winner. A mixin of the wrapper: it uses ``_prepare`` (the fit's training
set), ``_train`` (one training) and ``_say`` (a verbose line) of
:class:`ctxnet.models.stages.TrainingStagesMixin`, and the wrapper's ``_resolve_binding``
(the binding mode).
"""

from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import lightning as L
import numpy as np
import torch

from ctxnet.models.inputs import INNER, choose_inputs, with_enough_repetitions
from ctxnet.models.network import batched_logits
from ctxnet.models.octx import (
    choose_binding_masked,
    fewest_training_repetitions,
    held_out_log_loss,
    inner_splits,
)
from ctxnet.models.settings import MIN_SPLIT_REPETITIONS
from ctxnet.models.training import epochs_run


class InputRun(NamedTuple):
    """A candidate input set's selection: its fitted extractor, selection networks (one per
    trained fold), training objects (a partner's: none, only their width) and the
    ``encoder_params`` its networks were built with."""

    features: object
    networks: list
    objects: torch.Tensor
    encoder_params: dict


class OCtxSelectionMixin:
    """Selection trainings, the masked binding search and the input choice of a fit."""

    def _choose_inputs(self, candidates, structure, inputs, stream, n_folds):
        """OCtx's selection on every candidate feature set (:mod:`ctxnet.models.inputs`);
        each candidate starts from the random state ``stream`` seeds (the fit's)."""
        X, y, groups = inputs[:3]
        runs = {}  # every candidate's extractor and selection networks, for ensemble_inputs
        if any(c.min_repetitions for c in candidates.values()):
            candidates = with_enough_repetitions(candidates, self._fewest_repetitions(y, groups))
        self.input_criterion_ = self._resolve_input_criterion(y, groups)
        by_log_loss = self.input_criterion_ == "nll"

        def select(name, candidate, to_beat):
            self._prepare(inputs, candidate, name)
            held_out = [] if by_log_loss else None
            prune = candidate.prune and not by_log_loss  # the bound is one of SqCov
            choice = self._choose_binding(structure, X, y, groups, n_folds=n_folds,
                                          stop_below=to_beat if prune else None,
                                          held_out=held_out)
            if self.ensemble_inputs:  # else the losers' networks and objects are let go
                runs[name] = self._input_run(candidate)
            if choice is None:
                self._say(f" {name}: stopped after {len(self._selection_networks)} selection "
                          f"training(s), it cannot beat {to_beat:.4f}")
                return None
            if by_log_loss:
                loss = held_out_log_loss(structure, y, held_out)
                self._say(f" {name}: held-out log-loss {loss:.4f} (inner SqCov "
                          f"{choice.score:.4f})")
                return -loss, dict(vars(self))
            return choice.score, dict(vars(self))

        partners = self._partner_runs(candidates, inputs, stream)
        choice, state = choose_inputs({name: c for name, c in candidates.items()
                                       if not c.partner}, select, stream)
        vars(self).update(state)  # the winner's data and its selection trainings so far
        self.input_choice_ = choice
        # A candidate stopped before its first training has no network to join the ensemble.
        self._other_inputs = {name: run for name, run in runs.items()
                              if name != choice.name and run.networks}
        self._other_inputs.update(partners)
        binding = self._resolve_binding(structure, X, y, groups=groups)  # + its other folds
        self._log_group = None  # the final networks log at the top, as without candidates
        if self.ensemble_inputs == INNER:
            return self._choose_joint(structure, y, groups, binding)
        if self._other_inputs:  # the losers' (ensemble_inputs) and the partners' networks
            self.input_choice_ = replace(choice, joint=(choice.name, *self._other_inputs),
                                         joined=True)
        return binding

    def _partner_runs(self, candidates, inputs, stream) -> dict:
        """The partner candidates' selection networks, every inner fold trained (as a
        binding search would train them; no search: a partner is never ranked), each
        partner from the random state ``stream`` seeds, as every candidate starts."""
        y, groups = inputs[1:3]
        splits = inner_splits(y, self._inner_folds(), float(self.val_fraction),
                              int(self.random_state), groups)
        runs = {}
        for name, candidate in candidates.items():
            if not candidate.partner:
                continue
            L.seed_everything(stream, workers=True, verbose=False)
            self._prepare(inputs, candidate, name)
            train_logits = self._selection_logits(int(self.random_state))
            for fold, (train, val) in enumerate(splits):
                train_logits(train, val, fold)
            self._say(f" {name} (partner): {len(splits)} selection training(s)")
            # Only the width of a partner's objects is read (its block of columns): the
            # training objects themselves are let go.
            width = self._data.objects.shape[1]
            runs[name] = self._input_run(candidate)._replace(objects=torch.empty((0, width)))
        return runs

    def _input_run(self, candidate) -> InputRun:
        """The :class:`InputRun` of the candidate just selected (the fit's current state)."""
        return InputRun(self.features_, self._selection_networks, self._data.objects,
                        candidate.encoder_params)

    def _resolve_input_criterion(self, y, groups) -> str:
        """``input_criterion`` for this fit: ``"auto"`` is ``"nll"`` where an inner fold
        trains on fewer than :data:`~ctxnet.models.settings.MIN_SPLIT_REPETITIONS` whole
        repetitions (its SqCov then rests on a network of two repetitions or fewer, scored on
        the few sequences of one held-out repetition), else ``"sqcov"``."""
        if self.input_criterion != "auto":
            return self.input_criterion
        fewest = self._fewest_repetitions(y, groups)
        return "nll" if fewest is not None and fewest < MIN_SPLIT_REPETITIONS else "sqcov"

    def _fewest_repetitions(self, y, groups) -> int | None:
        """The fewest whole repetitions an inner fold of the selection trains on (None:
        splits of windows)."""
        return fewest_training_repetitions(y, groups, self._inner_folds(),
                                           float(self.val_fraction), int(self.random_state))

    def _choose_joint(self, structure, y, groups, binding):
        """``ensemble_inputs="inner"``: the winner's selection networks and those of every
        other candidate that trained all folds, averaged in probability, scored on the same
        inner folds (their best binding, no training); they join only if strictly better."""
        n_folds = max(1, self._inner_folds())
        others = {name: run for name, run in self._other_inputs.items()
                  if len(run.networks) == n_folds}  # a candidate stopped early lost clearly
        self._other_inputs = {}
        if not others:
            return binding
        members = [(self._data.objects, self._selection_networks),
                   *((run.objects, run.networks) for run in others.values())]

        def joint_logits(train, val, fold):  # per member: the ensemble's average per set
            return torch.stack([batched_logits(networks[fold], objects[val], masked=False)[:, 0]
                                for objects, networks in members])

        joint = choose_binding_masked(structure, y, joint_logits, **self._search(groups))
        joined = joint.score > self.choice_.score
        self.input_choice_ = replace(self.input_choice_, joint=(self.input_choice_.name,
                                                                *others),
                                     joint_score=float(joint.score), joined=joined)
        self._say(f" joint {'+'.join(self.input_choice_.joint)}: inner SqCov "
                  f"{joint.score:.4f} against {self.choice_.score:.4f}"
                  + (", joins" if joined else ""))
        if not joined:
            return binding
        self.choice_, self._other_inputs = joint, others
        return joint.binding

    def _inner_folds(self) -> int:
        """OCtx's selection folds of this fit (``inner_folds_``, set first by ``fit``)."""
        return self.inner_folds_

    def _resolve_inner_folds(self, y, groups) -> int:
        """``inner_folds``, or the paper's 3 (``<= 1``: one split); with
        ``inner_per_repetition`` and ``groups``, one fold per training repetition: as many
        folds as the class with the fewest repetitions has (a repetition that lacks a class
        then shares a fold with another, so every fold validates every class)."""
        if not isinstance(self.inner_per_repetition, (bool, np.bool_)):
            raise ValueError(f"model.inner_per_repetition={self.inner_per_repetition!r}: use "
                             "true (one OCtx inner fold per training repetition) or false")
        if self.inner_per_repetition and groups is not None:
            return min(np.unique(groups[y == c]).size for c in np.unique(y))
        return 3 if self.inner_folds is None else int(self.inner_folds)

    def _choose_binding(self, structure, X, y, groups=None, n_folds=None, stop_below=None,
                        held_out=None):
        return choose_binding_masked(
            structure, y, self._selection_logits(int(self.random_state), held_out),
            n_folds=n_folds, stop_below=stop_below, **self._search(groups))

    def _search(self, groups) -> dict:
        """The inner folds and binding search settings of OCtx's selection."""
        return {"inner_folds": self._inner_folds(), "val_fraction": float(self.val_fraction),
                "n_repeats": int(self.n_repeats), "random_state": int(self.random_state),
                "max_exhaustive": int(self.max_exhaustive),
                "search_params": self.search_params, "groups": groups}

    def _selection_logits(self, seed, held_out=None):
        """``train_logits`` of :func:`choose_binding_masked`: a plain network per inner fold,
        trained once per fit (the input choice's winner keeps the folds it has trained);
        each fold's ``(val, logits)`` appended to the list ``held_out`` where one is given."""
        def train_logits(train, val, fold):
            if fold == len(self._selection_networks):
                result = self._train(self._all_classes, torch.ones(1), True, f"select{fold}",
                                     seed + 1 + fold, head="shared", index=train)
                self._selection_networks.append(result.network)
                self._selection_epochs.append(epochs_run(result))
            network = self._selection_networks[fold]
            logits = batched_logits(network, self._data.objects[val], masked=False)[:, 0, :]
            if held_out is not None:
                held_out.append((val, logits))
            return logits
        return train_logits

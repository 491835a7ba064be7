"""OCtx's selection stage of :class:`ctxnet.models.CtxNetClassifier`.

The selection trains one plain network (a shared all-class head) per inner fold, finds the
best binding on their inner-validation logits (:func:`ctxnet.models.octx.choose_binding_masked`)
and, with candidate input sets (:mod:`ctxnet.models.inputs`), does both once per candidate
and keeps the winner. A mixin of the wrapper: it uses the wrapper's ``_prepare`` (the fit's
training set), ``_train`` (one training), ``_say`` (a verbose line) and ``_resolve_binding``
(the binding mode).
"""

from __future__ import annotations

import torch

from ctxnet.models.inputs import choose_inputs
from ctxnet.models.network import batched_logits
from ctxnet.models.octx import choose_binding_masked
from ctxnet.models.training import epochs_run


class OCtxSelectionMixin:
    """Selection trainings, the masked binding search and the input choice of a fit."""

    def _choose_inputs(self, candidates, structure, inputs, seed, n_folds):
        """OCtx's selection on every candidate feature set (:mod:`ctxnet.models.inputs`)."""
        X, y, groups = inputs[:3]
        runs = {}  # every candidate's extractor and selection networks, for ensemble_inputs

        def select(name, candidate, to_beat):
            self._prepare(inputs, candidate.extractor, name, candidate.settings,
                          candidate.pretrained_encoder)
            choice = self._choose_binding(structure, X, y, groups, n_folds=n_folds,
                                          stop_below=to_beat)
            runs[name] = (self.features_, self._selection_networks, self._data.objects.shape)
            if choice is None:
                self._say(f" {name}: stopped after {len(self._selection_networks)} selection "
                          f"training(s), it cannot beat {to_beat:.4f}")
                return None
            return choice.score, dict(vars(self))

        choice, state = choose_inputs(candidates, select, seed)
        vars(self).update(state)  # the winner's data and its selection trainings so far
        self.input_choice_ = choice
        self._other_inputs = {name: run for name, run in runs.items() if name != choice.name}
        binding = self._resolve_binding(structure, X, y, groups=groups)  # + its other folds
        self._log_group = None  # the final networks log at the top, as without candidates
        return binding

    def _inner_folds(self) -> int:
        """OCtx's selection folds: ``inner_folds``, or the paper's 3 (``<= 1``: one split)."""
        return 3 if self.inner_folds is None else int(self.inner_folds)

    def _choose_binding(self, structure, X, y, groups=None, n_folds=None, stop_below=None):
        return choose_binding_masked(
            structure, y, self._selection_logits(int(self.random_state)),
            inner_folds=self._inner_folds(),
            val_fraction=float(self.val_fraction),
            n_repeats=int(self.n_repeats), random_state=int(self.random_state),
            max_exhaustive=int(self.max_exhaustive), search_params=self.search_params,
            groups=groups, n_folds=n_folds, stop_below=stop_below)

    def _selection_logits(self, seed):
        """``train_logits`` of :func:`choose_binding_masked`: a plain network per inner fold,
        trained once per fit (the input choice's winner keeps the folds it has trained)."""
        def train_logits(train, val, fold):
            if fold == len(self._selection_networks):
                result = self._train(self._all_classes, torch.ones(1), True, f"select{fold}",
                                     seed + 1 + fold, head="shared", index=train)
                self._selection_networks.append(result.network)
                self._selection_epochs.append(epochs_run(result))
            network = self._selection_networks[fold]
            return batched_logits(network, self._data.objects[val], masked=False)[:, 0, :]
        return train_logits

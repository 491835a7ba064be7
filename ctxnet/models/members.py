"""The final networks of a CtxNet fit and the ensemble they form.

A mixin of :class:`ctxnet.models.CtxNetClassifier`: ``n_members`` final networks (early
stopped, or a fixed schedule on all training objects, ``final_epochs``), then, at no extra
training, OCtx's selection networks re-masked for the winning binding (``reuse_selection``)
and the other candidate input sets' selection networks, each reading its own features
(``ensemble_inputs``, and the partners' always). It uses ``_train`` and ``_settings``
(:class:`ctxnet.models.stages.TrainingStagesMixin`) and the fit's state
(``_selection_networks``, ``_selection_epochs``, ``_other_inputs``, ``_data``,
``_encoder_overrides``). Members built with a candidate's own ``encoder_params`` are
listed in ``member_encoder_params_`` (None: all the estimator's encoder), for the file.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from sklearn.pipeline import FeatureUnion

from ctxnet.models.network import Ensemble, InputColumns, remask
from ctxnet.models.training import epochs_run


def is_count(value) -> bool:
    """Whether ``value`` is a whole number >= 1 (an int or a numpy integer, not a bool)."""
    whole = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    return whole and value >= 1


def check_final_epochs(value) -> None:
    """Refuse a ``final_epochs`` that would train nothing, or another count than given."""
    if not (value is None or value == "selected" or is_count(value)):
        raise ValueError(f"model.final_epochs={value!r}: use null (early stopping), "
                         "'selected' (the selection trainings' median best epoch) or a whole "
                         "number of epochs >= 1")


def check_n_members(value) -> None:
    """Refuse an ensemble size that is not a whole number >= 1."""
    if not is_count(value):
        raise ValueError(f"model.n_members={value!r}: must be a whole number >= 1 (the final "
                         "networks trained on the whole training part)")


class FinalMembersMixin:
    """The final training stage of a fit and its ensemble."""

    def _final_settings(self, masks, weights, per_box_mean, seed):
        """Settings of final member seeds: early stopping, or a fixed schedule on all objects."""
        if self.final_epochs is None:
            self.final_epochs_ = None
            return self._settings
        epochs = self.final_epochs
        if epochs == "selected":
            counts = self._selection_epochs
            if not counts:  # no OCtx selection: one early-stopped training tells the count
                counts = [epochs_run(self._train(masks, weights, per_box_mean, "epochs",
                                                  seed + 500))]
            epochs = max(1, int(np.median(counts)))
        self.final_epochs_ = int(epochs)
        return lambda s: replace(self._settings(s), max_epochs=int(epochs), val_fraction=0.0,
                                 patience=None)

    def _fit_final(self, masks, weights, per_box_mean, seed) -> None:
        """The final network(s), each with its own seed for its data: validation split (if
        any), shuffling and augmentation copies. Initialisation, dropout and mixup draw on
        torch's generator, seeded once per fit (``reproducible``), so a member's weights also
        follow from the stages before it (deterministic for a given fit)."""
        n = int(self.n_members)
        settings = self._final_settings(masks, weights, per_box_mean, seed)
        results = [self._train(masks, weights, per_box_mean, "final" if n == 1 else f"final{m}",
                               seed + 1000 * m, settings=settings(seed + 1000 * m))
                   for m in range(n)]
        members = [r.network for r in results]
        self.member_heads_ = [self.head] * n
        if self.reuse_selection and self._selection_networks:
            members += [remask(net, masks) for net in self._selection_networks]
            self.member_heads_ += ["shared"] * len(self._selection_networks)
        self.member_encoder_params_ = [dict(self._encoder_overrides)] * len(members)
        if self._other_inputs:  # ensemble_inputs' and the partners' networks
            members, self.member_heads_, self.member_columns_ = self._join_other_inputs(
                members, self.member_heads_, masks)
        if not any(self.member_encoder_params_):  # every member the estimator's encoder
            self.member_encoder_params_ = None
        self.network_ = (members[0] if len(members) == 1 else Ensemble(members)).eval()
        self.history_, self.best_epoch_ = results[0].history, results[0].best_epoch
        self.fit_seconds_ = sum(r.seconds for r in results)

    def _join_other_inputs(self, members, heads, masks):
        """``ensemble_inputs`` and partners: the other candidates' selection networks (the
        losers' with ``ensemble_inputs``, the partners' always), re-masked for the
        winning binding, join ``members`` (the winner's); every member reads its own block
        of the candidates' features side by side (winner first, then the others in order).

        Returns the members, their head kinds and columns; sets ``features_`` to the union.
        """
        width = self._data.objects.shape[1]
        columns = [(0, width)] * len(members)
        parts = [(self.input_choice_.name, self.features_)]
        joined = [InputColumns(m, 0, width) for m in members]
        for name, run in self._other_inputs.items():
            start, stop = width, width + run.objects.shape[1]
            joined += [InputColumns(remask(net, masks), start, stop) for net in run.networks]
            columns += [(start, stop)] * len(run.networks)
            heads = [*heads, *["shared"] * len(run.networks)]
            self.member_encoder_params_ += [dict(run.encoder_params)] * len(run.networks)
            parts.append((name, run.features))
            width = stop
        self.features_ = FeatureUnion(parts)  # fitted parts: they learn only the window shape
        return joined, heads, columns

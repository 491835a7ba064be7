"""One training stage of a :class:`ctxnet.models.CtxNetClassifier` fit, and its data.

A mixin of the wrapper, as :mod:`ctxnet.models.selection` and :mod:`ctxnet.models.members`
are: ``_prepare`` builds the fit's :class:`ctxnet.models.expansion.TrainingSet` for one
input set (a candidate's settings, encoder weights and ``encoder_params`` over the
estimator's), ``_train`` builds a network, loads the encoder weights (shrunk and
perturbed where the settings say so) and trains it on part of that set, ``_settings`` are
the training settings of a stage, and ``_say`` prints a verbose line.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from sklearn.base import clone

from ctxnet.models.encoders import COLUMN_CHANNELS, data_arguments, merged_encoder_params
from ctxnet.models.expansion import TrainingSet
from ctxnet.models.inputs import Candidate
from ctxnet.models.network import build_network
from ctxnet.models.persistence import load_encoder_weights
from ctxnet.models.settings import TrainSettings
from ctxnet.models.training import stage_line, train_network


class TrainingStagesMixin:
    """``_prepare``, ``_train``, ``_settings`` and ``_say`` of a CtxNet fit."""

    _overrides: dict = {}  # a candidate input set's own training settings, during its fit

    def _settings(self, stage_seed: int) -> TrainSettings:
        settings = TrainSettings.of(self, stage_seed)
        return replace(settings, **self._overrides) if self._overrides else settings

    def _prepare(self, inputs, candidate: Candidate, name=None) -> None:
        """The fit's :class:`TrainingSet` on ``candidate``'s extractor (fitted here; None: X
        as given), its settings, encoder weights and ``encoder_params`` over the estimator's.

        ``name`` names a candidate input set: its trainings log under ``<log_dir>/<name>/``.
        """
        self._overrides = dict(candidate.settings)
        self._encoder_init = (self.pretrained_encoder if candidate.pretrained_encoder is None
                              else candidate.pretrained_encoder)
        self._encoder_overrides = dict(candidate.encoder_params)
        X, y, groups, positions, augment = inputs
        extractor = candidate.extractor
        self.features_ = None if extractor is None else clone(extractor).fit(X)
        self._data = TrainingSet(X, y, groups, positions, self.features_, self.dense_step,
                                 augment, int(self.n_copies))
        self._selection_networks, self._selection_epochs = [], []
        self.stage_histories_, self._log_group = {}, name

    def _train(self, masks, weights, per_box_mean, stage, seed, head=None, index=None,
               settings=None):
        """One training on the objects ``index`` of the fit's :class:`TrainingSet` (all: None)."""
        data = self._data
        index = np.arange(len(data.y)) if index is None else np.asarray(index)
        settings = settings or self._settings(seed)
        if self._log_group is not None and settings.log_dir is not None:  # one per candidate
            settings = replace(settings, log_dir=str(Path(settings.log_dir) / self._log_group))
        objects = data.objects[index]
        network = build_network(self.encoder, merged_encoder_params(
            self.encoder_params, self._encoder_overrides), objects.shape[1:],
                                head or self.head, masks, window_shape=data.X.shape[1:],
                                column_channels=data.channels if COLUMN_CHANNELS
                                in data_arguments(self.encoder) else None)
        if self._encoder_init is not None:
            load_encoder_weights(network.encoder, self._encoder_init, self.encoder_name,
                                 settings.encoder_shrink, settings.encoder_perturb)
        result = train_network(
            network, objects, data.y[index], weights, per_box_mean, settings, stage,
            None if data.groups is None else data.groups[index], data.expander(index, seed),
            data.channels if settings.channel_dropout else None)
        self.stage_histories_[stage] = result.history
        self._say(stage_line(stage, result, max(1, self._inner_folds()), int(self.n_members)))
        return result

    def _say(self, line: str) -> None:
        """Print ``line`` with ``verbose``, after its prefix when it is a string."""
        if self.verbose:
            prefix = self.verbose if isinstance(self.verbose, str) else ""
            print(prefix + line, flush=True)

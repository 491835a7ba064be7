"""The epoch callbacks of one CtxNet training: history, the kept epoch, early stopping.

They read :attr:`ctxnet.models.lightning.CtxNetModule.epoch_metrics` (the values Lightning
would log, whether or not they are published to Lightning's logging), so they need no
Lightning logger. :data:`MONITORS` are the metrics they may watch; :func:`resolved_monitor`
resolves ``monitor="auto"``.
"""

from __future__ import annotations

import copy
import math

import lightning as L


class History(L.Callback):
    """Epoch-wise metrics (``epoch``, ``train_loss``, ``val_loss``, ...) kept in memory.

    CtxNet's own callbacks read :attr:`CtxNetModule.epoch_metrics`, which hold the values
    Lightning would log, whether or not they are published to Lightning's logging.
    """

    def __init__(self):
        self.epochs: list[dict] = []

    def on_train_epoch_end(self, trainer, pl_module):
        self.epochs.append({"epoch": int(trainer.current_epoch), **pl_module.epoch_metrics})


#: Metrics early stopping may watch, and whether lower is better.
MONITORS = {"val_loss": "min", "val_acc": "max"}
#: ``monitor`` that watches ``val_acc`` where the validation split is repetition-wise and
#: ``val_loss`` where it is a split of windows (:func:`resolved_monitor`; with
#: ``val_split="auto"`` ``val_acc`` wherever the fit is repetition-wise:
#: :func:`ctxnet.models.training.early_stopping_split`).
AUTO_MONITOR = "auto"
#: How :class:`BestWeights` breaks ties in ``val_acc``: the later epoch, or the epoch of the
#: lower ``val_loss`` (of equally accurate epochs, the less over-confident one).
ACC_TIES = ("later", "val_loss")


def resolved_monitor(monitor: str, groups) -> str:
    """The metric one training watches: ``monitor``, or for :data:`AUTO_MONITOR` ``val_acc``
    with ``groups`` (the split holds out whole repetitions; with ``val_split="auto"``, the
    fit is repetition-wise) and ``val_loss`` without.

    Why: on a held-out repetition the loss of a network that grows confident can be lowest
    after a few epochs (2-14 in a contraction_intensity fit) while its accuracy still rises, so
    ``val_loss`` stops the trainings, and the epoch count ``final_epochs="selected"`` takes
    from them, far too early; on a split of neighbouring windows both agree.
    """
    if monitor != AUTO_MONITOR:
        return monitor
    return "val_loss" if groups is None else "val_acc"


class BestWeights(L.Callback):
    """Keep the network weights of the best epoch by ``monitor``; restore them at the end.

    ``val_loss``: the lowest; ``val_acc``: the highest, ties (validation accuracy moves in
    steps of one window) going with ``ties="later"`` to the later epoch, which has trained
    longer, with ``ties="val_loss"`` to the one of lower ``val_loss`` (the later on equal
    loss too): see :data:`ACC_TIES`.
    """

    def __init__(self, monitor: str = "val_loss", ties: str = "later"):
        if ties not in ACC_TIES:
            raise ValueError(f"acc_ties must be one of {list(ACC_TIES)}, not {ties!r}")
        self.monitor, self.ties = monitor, ties
        self.sign = 1.0 if MONITORS[monitor] == "min" else -1.0
        self.best_value = self.best_loss = float("inf")
        self.best_epoch: int | None = None
        self.state: dict | None = None

    def on_train_epoch_end(self, trainer, pl_module):
        value = pl_module.epoch_metrics.get(self.monitor)
        if value is None:
            return
        value = self.sign * value
        loss = pl_module.epoch_metrics.get("val_loss", float("inf"))
        tie = self.sign < 0 and value == self.best_value and (
            self.ties == "later" or loss <= self.best_loss)
        if value < self.best_value or tie:
            self.best_value, self.best_loss = value, loss
            self.best_epoch = int(trainer.current_epoch)
            self.state = copy.deepcopy(pl_module.network.state_dict())

    def on_fit_end(self, trainer, pl_module):
        if self.state is not None:
            pl_module.network.load_state_dict(self.state)


class Patience(L.Callback):
    """Early stopping: stop after ``patience`` epochs without a strict gain in ``monitor``.

    The rule of Lightning's ``EarlyStopping(monitor, patience=patience, mode=...,
    min_delta=0, check_finite=True, check_on_train_epoch_end=True)`` (a non-finite value
    stops at once; tested against it), applied to :attr:`CtxNetModule.epoch_metrics`, so
    that it needs no Lightning logging.
    """

    def __init__(self, monitor: str, patience: int):
        self.monitor, self.patience = monitor, int(patience)
        self.sign = 1.0 if MONITORS[monitor] == "min" else -1.0
        self.best_value = float("inf")
        self.wait = 0

    def on_train_epoch_end(self, trainer, pl_module):
        value = pl_module.epoch_metrics.get(self.monitor)
        if value is None:
            return
        value = self.sign * value
        if not math.isfinite(value):
            trainer.should_stop = True
        elif value < self.best_value:
            self.best_value, self.wait = value, 0
        else:
            self.wait += 1
            if self.wait >= self.patience:
                trainer.should_stop = True

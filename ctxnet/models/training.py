"""Running one CtxNet training with Lightning: seeding, quiet trainers, best weights.

:func:`train_network` is the single place a :class:`lightning.Trainer` is built. By default
it is silent (no logger, no checkpoint files, no progress bar: the protocol has its own
progress bar); with ``log_dir`` it writes a CSV log and the best Lightning checkpoint of
the stage under ``<log_dir>/<stage>/`` (Lightning's rule: of tied ``val_acc`` epochs the
first, where the network returned keeps the one ``acc_ties`` says). Lightning runs the
training loop only: the inner validation split is scored by
:meth:`CtxNetModule.validate` after every epoch's last step (the same numbers as
Lightning's validation loop, faster). Early stopping
(:class:`ctxnet.models.callbacks.Patience`) watches ``val_loss`` (or ``val_acc``) on that
split and the best epoch's weights are restored at the end
(:class:`ctxnet.models.callbacks.BestWeights`). These
callbacks read the module's own epoch metrics; the metrics go to Lightning's logging
(``trainer.callback_metrics``, loggers, progress bar) only where something else listens,
which saves about a sixth of a small network's training and changes no number.
"""

from __future__ import annotations

import inspect
import logging
import os
import random
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, fields, replace
from pathlib import Path

import lightning as L
import numpy as np
import torch
from lightning.pytorch.callbacks import ModelCheckpoint

from ctxnet.checks import is_integer
from ctxnet.models.callbacks import MONITORS, BestWeights, History, Patience, resolved_monitor
from ctxnet.models.datamodule import WindowDataModule
from ctxnet.models.lightning import CtxNetModule
from ctxnet.models.network import CtxNetwork
from ctxnet.models.settings import MIN_SPLIT_REPETITIONS, TrainSettings

_LIGHTNING_LOGGERS = ("lightning.pytorch", "lightning.fabric", "pytorch_lightning")


def rng_states() -> tuple:
    """Python's, NumPy's legacy global and torch's random states, the GPUs' too where CUDA
    is available (see :func:`set_rng_states`)."""
    cuda = torch.cuda.get_rng_state_all() if torch.cuda.is_available() else None
    return (random.getstate(), np.random.get_state(),  # noqa: NPY002
            torch.random.get_rng_state(), cuda)


def set_rng_states(states: tuple) -> None:
    """Put back the random states :func:`rng_states` returned."""
    random.setstate(states[0])
    np.random.set_state(states[1])  # noqa: NPY002
    torch.random.set_rng_state(states[2])
    if states[3] is not None:
        torch.cuda.set_rng_state_all(states[3])


@contextmanager
def reproducible(seed: int, quiet: bool = True):
    """Seed Python, NumPy and torch, use deterministic algorithms and one CPU thread, then
    restore it all.

    One intra-op thread: with more, torch's parallel reductions round differently, so the
    weights would depend on the machine's core count (by ~1e-7; the protocol's cells already
    run with one thread, and ``train.py`` and LOSO pretraining now do too). For these small
    networks one thread is also the faster: ``train.py model=ctxnet subjects=[A1]`` took 20 s
    against 29 s with two on a loaded 2-core VM (session 29). The caller's random states,
    the deterministic-algorithms flag, the thread count, Lightning's seed variables and (with
    ``quiet``) its log levels are put back on exit, so fitting has no global side effect.
    """
    states = rng_states()  # seed_everything seeds NumPy's legacy global generator: that one
    deterministic = torch.are_deterministic_algorithms_enabled()
    threads = torch.get_num_threads()
    env = {key: os.environ.get(key) for key in ("PL_GLOBAL_SEED", "PL_SEED_WORKERS")}
    levels = {name: logging.getLogger(name).level for name in _LIGHTNING_LOGGERS}
    torch.use_deterministic_algorithms(True)
    torch.set_num_threads(1)
    if quiet:
        for name in _LIGHTNING_LOGGERS:
            logging.getLogger(name).setLevel(logging.WARNING)
    try:
        with warnings.catch_warnings():
            # Small in-memory tensors: worker processes would cost more than they save.
            warnings.filterwarnings("ignore", message=".*does not have many workers.*")
            warnings.filterwarnings("ignore", message=".*smaller than the logging interval.*")
            # Lightning 2.6 calling a torch 2.13-deprecated pytree API (not ours to fix).
            warnings.filterwarnings("ignore", message=".*isinstance.treespec, LeafSpec.*")
            L.seed_everything(seed, workers=True, verbose=False)
            yield
    finally:
        set_rng_states(states)
        torch.use_deterministic_algorithms(deterministic)
        torch.set_num_threads(threads)
        for key, value in env.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        for name, level in levels.items():
            logging.getLogger(name).setLevel(level)


def network_stream(random_state, network_seed) -> int:
    """The seed of a fit's own random stream: ``network_seed``, or ``random_state`` if None.

    The stream is what :func:`reproducible` seeds: torch's (weight initialisation, dropout,
    the on-the-fly draws of mixup, input noise, gain and dropped electrodes) and NumPy's and
    Python's global generators. The splits, the inner and selection folds, the shuffling,
    dense windows, augmentation and the RCtx draw have their own seeds, derived from
    ``random_state`` alone, so another ``network_seed`` under the same protocol seed
    measures what the training's randomness alone moves.

    Raises
    ------
    ValueError
        If ``network_seed`` is neither None nor an integer in [0, 2**32).
    """
    if network_seed is None:
        return int(random_state)
    if not is_integer(network_seed) or not 0 <= network_seed < 2**32:
        raise ValueError(f"network_seed={network_seed!r}: give an integer seed from 0 to "
                         "2**32 - 1, or null for the run's seed (seed=, the estimator's "
                         "random_state)")
    return int(network_seed)


#: Lightning Trainer arguments of a CtxNet training unless ``trainer_params`` says otherwise
#: (``conf/trainer/default.yaml`` holds the same, tested).
TRAINER_DEFAULTS = {"accelerator": "cpu", "devices": 1, "precision": "32-true",
                    "gradient_clip_val": None, "log_every_n_steps": 5,
                    "enable_progress_bar": False}

# What makes a training silent and self-contained: set by the code, not a user default.
_QUIET = {"logger": False, "enable_checkpointing": False, "enable_model_summary": False,
          "num_sanity_val_steps": 0}


#: The settings :class:`CtxNetModule` takes: each training passes them all.
MODULE_SETTINGS = tuple(f.name for f in fields(TrainSettings)
                        if f.name in inspect.signature(CtxNetModule).parameters)


@dataclass
class TrainResult:
    """A trained network (its fitted input scaler inside) and what happened."""

    network: CtxNetwork
    history: list[dict]
    best_epoch: int | None
    seconds: float
    monitor: str = "val_loss"  # the metric the kept epoch is the best of


def epochs_run(result: TrainResult) -> int:
    """Epochs up to the kept weights of one training (all epochs if none was kept)."""
    return len(result.history) if result.best_epoch is None else result.best_epoch + 1


def cuda_determinism(trainer_params: dict | None) -> None:
    """Let cuBLAS run deterministically on a GPU trainer (it raises otherwise).

    With ``torch.use_deterministic_algorithms(True)`` (:func:`reproducible`), CUDA >= 10.2
    needs a fixed cuBLAS workspace, set before the first cuBLAS call; a value the user
    set is kept.
    """
    accelerator = str({**TRAINER_DEFAULTS, **(trainer_params or {})}["accelerator"])
    if accelerator in ("gpu", "cuda", "auto"):
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")


def _trainer(settings: TrainSettings, has_val: bool, stage: str, callbacks: list) -> L.Trainer:
    cuda_determinism(settings.trainer_params)  # where the trainer is built: before any CUDA
    kwargs = {"max_epochs": settings.max_epochs, **TRAINER_DEFAULTS, **_QUIET,
              **(settings.trainer_params or {})}
    if settings.patience and has_val:
        callbacks.append(Patience(settings.monitor, settings.patience))
    callbacks += [make() for make in settings.callbacks or ()]
    kwargs["limit_val_batches"] = 0  # CtxNetModule.validate scores the split itself
    if settings.log_dir is not None:
        from lightning.pytorch.loggers import CSVLogger

        root = Path(settings.log_dir)
        kwargs["logger"] = CSVLogger(root, name=stage, version="")
        kwargs["enable_checkpointing"] = True
        callbacks.append(ModelCheckpoint(dirpath=root / stage, filename="best",
                                         monitor=settings.monitor if has_val else None,
                                         mode=MONITORS[settings.monitor]))
        kwargs["default_root_dir"] = str(root)
    return L.Trainer(callbacks=callbacks, **kwargs)


def early_stopping_split(val_split: str, monitor: str, groups) -> tuple:
    """Where one training's early-stopping split comes from, and the metric it watches.

    Parameters
    ----------
    val_split : {"repetitions", "windows", "auto"}
    monitor : {"val_loss", "val_acc", "auto"}
    groups : array-like or None
        The repetition of each window of the training part (``None``: window CV).

    Returns
    -------
    split_groups : array-like or None
        ``groups`` where the split holds out whole repetitions, ``None`` for a stratified
        split of windows: ``"repetitions"`` keeps ``groups``, ``"windows"`` drops them,
        ``"auto"`` keeps them where they name at least :data:`MIN_SPLIT_REPETITIONS`
        repetitions (contraction_intensity's inner training parts under repetition-wise
        CV hold two, 3DC's four or five).
    monitor : {"val_loss", "val_acc"}
        :func:`ctxnet.models.callbacks.resolved_monitor` of the split, except that with
        ``"auto"`` it goes by the fit's ``groups``: ``val_acc`` on a window split drawn
        because too few repetitions are there (session 20 found it better than
        ``val_loss`` there), as on a held-out repetition.
    """
    split_groups = groups
    if groups is None or val_split == "windows" or (
            val_split == "auto"
            and np.unique(np.asarray(groups)).size < MIN_SPLIT_REPETITIONS):
        split_groups = None
    return split_groups, resolved_monitor(monitor, groups if val_split == "auto"
                                          else split_groups)


def train_network(network: CtxNetwork, X, y, box_weights: torch.Tensor, per_box_mean: bool,
                  settings: TrainSettings, stage: str = "final", groups=None,
                  expand=None, channels=None) -> TrainResult:
    """Fit ``network`` on one training part (inner split for early stopping) and return it.

    ``stage`` names the run in logs (``final``, ``select0``, ...); ``groups`` (the windows'
    repetitions) makes the validation split repetition-wise; ``expand`` makes the training
    objects of the inner training split (:class:`WindowDataModule`); ``channels`` (``(C, F)``
    booleans, :func:`ctxnet.features.column_channels`) says which electrodes each feature
    column comes from, for ``channel_dropout``. The Standardizer fitted on the training
    objects is copied into the network.
    """
    start = time.perf_counter()
    groups, monitor = early_stopping_split(settings.val_split, settings.monitor, groups)
    settings = replace(settings, monitor=monitor)
    data = WindowDataModule(X, y, settings.val_fraction, settings.batch_size, settings.seed,
                            log_scale=settings.log_scale, groups=groups, expand=expand)
    network.scaler.set(data.scaler)
    history, best = History(), BestWeights(settings.monitor, settings.acc_ties)
    trainer = _trainer(settings, data.has_validation, stage, [history, best])
    own = [history, best, *(cb for cb in trainer.callbacks if isinstance(cb, Patience))]
    # Published to Lightning's logging only where something listens: a logger, the progress
    # bar, a user's callback (they may read trainer.callback_metrics).
    listened = bool(trainer.loggers) or any(cb not in own for cb in trainer.callbacks)
    module = CtxNetModule(network, box_weights, per_box_mean,
                          validation=data.val_dataloader() if data.has_validation else None,
                          publish_metrics=listened, channels=channels,
                          **{name: getattr(settings, name) for name in MODULE_SETTINGS})
    trainer.fit(module, train_dataloaders=data.train_dataloader())
    network.eval()
    return TrainResult(network, history.epochs, best.best_epoch, time.perf_counter() - start,
                       settings.monitor)


def stage_line(stage: str, result: TrainResult, n_select: int, n_members: int) -> str:
    """One line on a finished training: `` selection 2/3: 41 epoch(s) (best val_loss ...)``.

    ``stage`` as the wrapper names it: ``select<i>`` (OCtx's selection trainings, of
    ``n_select``), ``epochs`` (the run that finds the epoch count), ``final`` or
    ``final<m>`` (of ``n_members``).
    """
    if stage.startswith("select"):
        label = f"selection {int(stage[6:]) + 1}/{n_select}"
    elif stage.startswith("final") and stage != "final":
        label = f"final {int(stage[5:]) + 1}/{n_members}"
    else:
        label = {"epochs": "epoch count"}.get(stage, stage)
    best = ""
    if (result.best_epoch is not None and result.best_epoch < len(result.history)
            and result.monitor in result.history[result.best_epoch]):
        value = result.history[result.best_epoch][result.monitor]
        best = f" (best {result.monitor} {value:.3f} at epoch {result.best_epoch + 1})"
    return f" {label}: {len(result.history)} epoch(s){best}, {result.seconds:.1f} s"

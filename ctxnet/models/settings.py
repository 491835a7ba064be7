"""The optimisation settings of one CtxNet training (:class:`TrainSettings`): the one set
of defaults, validated before any training starts, and read from an estimator's parameters
of the same names (:meth:`TrainSettings.of`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from ctxnet.models.callbacks import ACC_TIES, AUTO_MONITOR, MONITORS
from ctxnet.models.lightning import DEFAULT_OPTIMIZER, MIXUP_PAIRS

#: ``val_split``: where ``groups`` are given, the early-stopping split holds out whole
#: repetitions, a stratified share of windows all the same, or (``auto``) repetitions only
#: where the training part holds :data:`MIN_SPLIT_REPETITIONS`
#: (:func:`ctxnet.models.training.early_stopping_split`).
VAL_SPLITS = ("repetitions", "windows", "auto")
#: ``val_split="auto"`` holds out repetitions only where at least this many are there: with
#: the default ``val_fraction`` (0.2) one of three, so that two remain to train on; with
#: two, a held-out repetition halves the data.
MIN_SPLIT_REPETITIONS = 3


#: Lightning Trainer arguments that would set the training's length behind the settings'.
EPOCH_KEYS = frozenset({"max_epochs"})  # max_steps, max_time: a stop inside it, allowed
#: Lightning Trainer arguments CtxNet sets itself, which a ``trainer_params`` entry would not
#: change (or would change in one job only): it scores its early-stopping split itself
#: (``limit_val_batches``), logs and checkpoints exactly where it is given a ``log_dir``
#: (``logger``, ``enable_checkpointing``, ``default_root_dir``) and takes callbacks through
#: ``model.callbacks``.
OWNED_TRAINER_KEYS = frozenset({"limit_val_batches", "logger", "enable_checkpointing",
                                "default_root_dir", "callbacks"})


class SettingError(ValueError):
    """A training setting that cannot work, named by its config key (``trainer.max_epochs``,
    ``model.<others>``: what the user changes); ``setting``, ``value`` and ``must`` let a
    caller name another key for it (a candidate's ``features.<name>.<setting>``)."""

    def __init__(self, setting: str, value, must: str):
        self.setting, self.value, self.must = setting, value, must
        group = "trainer" if setting == "max_epochs" else "model"
        super().__init__(f"{group}.{setting}={value!r}: must be {must}")


@dataclass
class TrainSettings:
    """Optimisation settings of one training: the one set of defaults.

    :class:`ctxnet.models.CtxNetClassifier`'s parameters of the same names default to these,
    and ``conf/model/ctxnet.yaml`` / ``conf/trainer/default.yaml`` hold the same values
    (tested).

    Attributes
    ----------
    max_epochs, batch_size : int
    lr, weight_decay : float
        Passed to ``optimizer``.
    val_fraction : float
        Stratified share of the training part held out for early stopping.
    val_split : {"repetitions", "windows", "auto"}
        Given the windows' repetitions (``groups``), the early-stopping split holds out whole
        repetitions, or (``"windows"``) a stratified share of windows all the same, or
        (``"auto"``) repetitions where the training part holds at least
        :data:`MIN_SPLIT_REPETITIONS` of them, windows where it holds fewer
        (:func:`ctxnet.models.training.early_stopping_split`).
    patience : int or None
        Early-stopping patience in epochs (``None``: train ``max_epochs``).
    monitor : {"val_loss", "val_acc", "auto"}
        Early stopping and the kept epoch; ``"auto"``:
        :func:`ctxnet.models.callbacks.resolved_monitor` (with ``val_split="auto"``:
        :func:`ctxnet.models.training.early_stopping_split`).
    acc_ties : {"later", "val_loss"}
        Which of equally accurate epochs ``val_acc`` keeps
        (:class:`ctxnet.models.callbacks.BestWeights`).
    noise, gain, mixup, label_smoothing : float
        Training augmentation and label smoothing in every box
        (:class:`ctxnet.models.lightning.CtxNetModule`; 0: off).
    mixup_pairs : {"any", "same_class"}
        Whom mixup blends a window with: any window of its batch, or one of its own class
        (the targets then stay as they are; :class:`ctxnet.models.lightning.CtxNetModule`).
    channel_dropout : float
        Training augmentation: each training object's electrodes dropped independently
        with this probability, every input of a dropped one at the training mean
        (:class:`ctxnet.models.lightning.CtxNetModule`; 0: off).
    smooth_val_loss : bool
        The validation loss smoothed as the training loss is (default: plain).
    encoder_lr_scale : float
        The encoder's learning rate as a share of ``lr``: 1 the same, below 1 a gentler
        fine-tune of a pretrained encoder, 0 a frozen one.
    encoder_shrink, encoder_perturb : float
        Shrink-and-perturb of pretrained encoder weights before the fine-tune (Ash & Adams
        2020): every encoder parameter becomes ``encoder_shrink`` x the pretrained value +
        ``encoder_perturb`` x its fresh (seeded) initialisation; 1 and 0: loaded as they are
        (:func:`ctxnet.models.persistence.load_encoder_weights`). Only with pretrained weights.
    ema_epochs : float
        Time constant in epochs of an exponential moving average of the weights, which is
        what is validated, kept and returned (0: off;
        :class:`ctxnet.models.lightning.WeightAverage`).
    log_scale : bool
        See :class:`ctxnet.models.datamodule.Standardizer`.
    optimizer : callable
        ``optimizer(parameters, lr=..., weight_decay=...)``: a torch optimizer class or a
        partial of one (Hydra ``_partial_: true``). Default:
        :data:`ctxnet.models.lightning.DEFAULT_OPTIMIZER`.
    scheduler : callable or None
        ``scheduler(optimizer)`` -> a learning-rate scheduler stepped once per epoch (a
        Hydra partial); ``None``: cosine annealing over ``max_epochs``.
    callbacks : list of callables or None
        Each called with no argument gives a fresh Lightning callback for every training
        (Hydra partials), added to the trainer.
    seed : int
    trainer_params : dict or None
        :class:`lightning.Trainer` arguments over :data:`ctxnet.models.training.TRAINER_DEFAULTS`.
    log_dir : str or None
        Where CSV logs and checkpoints of every stage go (``None``: nothing written).
    """

    max_epochs: int = 150
    batch_size: int = 64
    lr: float = 2e-3
    weight_decay: float = 1e-2
    val_fraction: float = 0.2
    val_split: str = "repetitions"
    patience: int | None = 25
    monitor: str = "val_loss"
    acc_ties: str = "later"
    noise: float = 0.0
    gain: float = 0.0
    channel_dropout: float = 0.0
    mixup: float = 0.0
    mixup_pairs: str = "any"
    label_smoothing: float = 0.0
    smooth_val_loss: bool = False
    encoder_lr_scale: float = 1.0
    encoder_shrink: float = 1.0
    encoder_perturb: float = 0.0
    ema_epochs: float = 0.0
    log_scale: bool = True
    optimizer: Callable = DEFAULT_OPTIMIZER
    scheduler: Callable | None = None
    callbacks: list | None = None
    seed: int = 0
    trainer_params: dict | None = None
    log_dir: str | None = None

    def __post_init__(self):
        choices = {"monitor": [*MONITORS, AUTO_MONITOR], "val_split": list(VAL_SPLITS),
                   "acc_ties": list(ACC_TIES)}
        checks = {**{name: getattr(self, name) in allowed for name, allowed in choices.items()},
                  "max_epochs": self.max_epochs >= 0, "batch_size": self.batch_size >= 1,
                  "lr": self.lr > 0, "weight_decay": self.weight_decay >= 0,
                  "val_fraction": 0 <= self.val_fraction < 1,
                  "patience": self.patience is None or self.patience >= 1,
                  "mixup": math.isfinite(self.mixup) and self.mixup >= 0,
                  "label_smoothing": 0 <= self.label_smoothing < 1,
                  "channel_dropout": 0 <= self.channel_dropout < 1,
                  "smooth_val_loss": not self.smooth_val_loss or self.label_smoothing > 0,
                  "mixup_pairs": (self.mixup_pairs in MIXUP_PAIRS
                                  and (self.mixup_pairs == "any" or self.mixup > 0)),
                  "encoder_lr_scale": 0 <= self.encoder_lr_scale < math.inf,
                  "encoder_shrink": 0 < self.encoder_shrink <= 1,
                  "encoder_perturb": 0 <= self.encoder_perturb < math.inf,
                  "ema_epochs": 0 <= self.ema_epochs < math.inf,
                  # The schedule's length is max_epochs: a trainer's own count would run past it.
                  "trainer_params": not set(self.trainer_params or {}) & (
                      EPOCH_KEYS | OWNED_TRAINER_KEYS)}
        wanted = {**{name: f"one of {allowed}" for name, allowed in choices.items()},
                  "max_epochs": ">= 0", "batch_size": ">= 1",
                  "lr": "> 0", "weight_decay": ">= 0", "val_fraction": "in [0, 1)",
                  "patience": "null or >= 1", "mixup": ">= 0 (0: off)",
                  "label_smoothing": "in [0, 1) (0: off)",
                  "channel_dropout": "in [0, 1) (0: off)",
                  "smooth_val_loss": "false where label_smoothing is 0 (nothing to smooth)",
                  "mixup_pairs": (f"one of {list(MIXUP_PAIRS)}"
                                  if self.mixup_pairs not in MIXUP_PAIRS else
                                  "'any' where mixup is 0 (nothing is blended; a candidate "
                                  "input set that blends takes its own, "
                                  "features.<name>.mixup_pairs)"),
                  "encoder_lr_scale": "finite and >= 0 (1: as lr, 0: frozen)",
                  "encoder_shrink": "in (0, 1] (1: the pretrained weights as they are)",
                  "encoder_perturb": "finite and >= 0 (0: no fresh initialisation added)",
                  "ema_epochs": "finite and >= 0 (0: off)",
                  "trainer_params": (
                      f"without {sorted(EPOCH_KEYS)} (set model.max_epochs or "
                      "model.final_epochs)" if set(self.trainer_params or {}) & EPOCH_KEYS
                      else f"without {sorted(OWNED_TRAINER_KEYS)}, which CtxNet sets itself "
                      "(callbacks: model.callbacks; logs: train.py's out_dir)")}
        for name, ok in checks.items():
            if not ok:
                raise SettingError(name, getattr(self, name), wanted[name])

    @property
    def warm_start(self) -> bool:
        """Whether shrink-and-perturb changes pretrained weights (not 1 and 0)."""
        return self.encoder_shrink != 1 or self.encoder_perturb != 0

    @classmethod
    def of(cls, estimator, seed: int) -> TrainSettings:
        """The settings held by ``estimator``'s parameters of the same names, with ``seed``.

        Every field but ``seed`` is read (:func:`read_setting`), so a new field needs only
        the estimator parameter of its name.
        """
        return cls(**{f.name: read_setting(f.name, getattr(estimator, f.name))
                      for f in fields(cls) if f.name != "seed"}, seed=seed)


#: Scalar kinds a field's annotation asks for (the annotation as written, a string).
_SCALARS = {"int": int, "float": float, "str": str, "bool": bool}
#: Annotations whose values are taken as given (callables, lists; ``log_dir`` may be a path).
_AS_GIVEN = ("Callable", "Callable | None", "list | None", "str | None")


def read_setting(name: str, value):
    """``value`` of the :class:`TrainSettings` field ``name`` as its annotation wants it.

    NumPy and OmegaConf scalars become Python ones. A value that would change in the
    conversion (``max_epochs=2.5``, ``smooth_val_loss="false"``) raises
    :class:`SettingError` instead of becoming another setting.
    """
    annotation = FIELD_ANNOTATIONS[name]
    if annotation in _AS_GIVEN:
        return value
    if annotation == "dict | None":
        return dict(value or {})
    if value is None and annotation.endswith(" | None"):
        return None
    kind = _SCALARS[annotation.removesuffix(" | None")]
    numeric = isinstance(value, (int, float, np.integer, np.floating, np.bool_))
    if kind is str:
        ok = isinstance(value, str)
    elif kind is bool:
        ok = isinstance(value, (bool, np.bool_)) or (numeric and value in (0, 1))
    else:
        ok = numeric and not isinstance(value, (bool, np.bool_)) and (
            kind is float or float(value).is_integer())
    if not ok:
        raise SettingError(name, value, f"a{'n' if kind is int else ''} {kind.__name__}")
    return kind(value)


#: Every field's annotation, as :func:`read_setting` reads it.
FIELD_ANNOTATIONS = {f.name: f.type for f in fields(TrainSettings)}
_unread = {n: a for n, a in FIELD_ANNOTATIONS.items()
           if a not in (*_SCALARS, *(f"{k} | None" for k in _SCALARS), "dict | None", *_AS_GIVEN)}
if _unread:  # a new kind of field needs a rule above, not a silent pass-through
    raise TypeError(f"TrainSettings fields of an annotation read_setting does not know: {_unread}")

"""The LightningModule of CtxNet: joint masked loss, configurable optimiser and schedule."""

from __future__ import annotations

import functools
import math

import lightning as L
import torch

from ctxnet.models.heads import joint_loss
from ctxnet.models.network import CtxNetwork

#: AdamW with torch's fused kernel (``fused``: one pass over each parameter, on CPU and
#: CUDA; torch >= 2.4): AdamW's update to float32 rounding (tested against the
#: per-parameter loop), a third of the multi-tensor ``foreach`` step's time on a
#: CtxNet MLP (0.16 against 0.48 ms, session 32). Until session 31 the default was
#: ``foreach=True``, bit-identical to the loop on CPU.
DEFAULT_OPTIMIZER = functools.partial(torch.optim.AdamW, fused=True)


class EpochMeans:
    """Batch-size-weighted epoch means of the loss and accuracy, as Lightning reduces them.

    The same float32 arithmetic as ``self.log(..., on_epoch=True, batch_size=n)`` (sum of
    ``value * n``, divided by the summed ``n``), so logging once per epoch instead of once
    per batch changes no logged value and hence no early-stopping decision.
    """

    def __init__(self):
        self.sums: dict[str, torch.Tensor] = {}
        self.count = 0

    def add(self, loss: torch.Tensor, acc: torch.Tensor, batch_size: int) -> None:
        for name, value in (("loss", loss), ("acc", acc)):
            weighted = value.float() * batch_size  # 0.0 + x is x: no zero start needed
            self.sums[name] = self.sums[name] + weighted if name in self.sums else weighted
        self.count += batch_size

    def means(self) -> dict[str, torch.Tensor]:
        count = torch.tensor(max(self.count, 1))
        return {name: total / count for name, total in self.sums.items()}


class WeightAverage:
    """An exponential moving average of a network's floating-point weights and buffers.

    Polyak averaging with a time constant of ``steps`` optimiser steps: after step ``t`` the
    average moves towards the weights by ``max(1 - exp(-1 / steps), 1 / t)``, so it is the
    running mean of the first ``steps`` steps (no pull towards the random initialisation),
    then an EMA. :meth:`swap` exchanges the average and the live weights in place (the
    optimiser keeps its parameters); integer buffers are not averaged.
    """

    def __init__(self, network: torch.nn.Module, steps: float):
        self.live = [t for t in network.state_dict().values() if t.is_floating_point()]
        self.average = [t.detach().clone() for t in self.live]
        self.decay = math.exp(-1.0 / float(steps))  # steps > 0
        self.count = 0
        self.swapped = False

    @torch.no_grad()
    def update(self) -> None:
        """Move the average towards the live weights after one optimiser step."""
        self.count += 1
        share = max(1.0 - self.decay, 1.0 / self.count)
        for average, live in zip(self.average, self.live, strict=True):
            average.lerp_(live, share)

    @torch.no_grad()
    def swap(self) -> None:
        """Put the average into the network and keep its weights aside (or the reverse)."""
        for average, live in zip(self.average, self.live, strict=True):
            held = live.clone()
            live.copy_(average)
            average.copy_(held)
        self.swapped = not self.swapped


#: Whom mixup blends a training window with (:class:`CtxNetModule`'s ``mixup_pairs``).
MIXUP_PAIRS = ("any", "same_class")


def same_class_partners(y: torch.Tensor) -> torch.Tensor:
    """A random partner of every object among the objects of its class (a permutation
    within each class, so an object alone in its class is its own partner).

    >>> y = torch.tensor([0, 1, 0, 1, 1, 2])
    >>> partners = same_class_partners(y)
    >>> bool((y[partners] == y).all()), sorted(partners.tolist())
    (True, [0, 1, 2, 3, 4, 5])
    """
    partner = torch.arange(len(y), device=y.device)
    for c in torch.unique(y):
        members = torch.nonzero(y == c).flatten()
        partner[members] = members[torch.randperm(len(members), device=y.device)]
    return partner


class CtxNetModule(L.LightningModule):
    """Trains a :class:`CtxNetwork` with the joint loss of :func:`ctxnet.models.heads.joint_loss`.

    Parameters
    ----------
    network : CtxNetwork
    box_weights : (n_boxes,) tensor
    per_box_mean : bool
        See :func:`~ctxnet.models.heads.joint_loss`.
    lr, weight_decay : float
        Passed to ``optimizer``.
    max_epochs : int
        Length of the default cosine learning-rate schedule.
    noise : float
        Gaussian noise added to the (network-)standardised inputs during training (0: off).
    gain : float
        Multiplicative jitter of each input channel (windows) or feature: ``x * (1 + g)``
        with ``g ~ N(0, gain^2)`` per object (0: off); mimics electrode-contact changes.
    channel_dropout : float
        Each object's electrodes dropped independently with this probability during
        training (0: off): a dropped channel of a window, or every feature column computed
        from it (``channels``), is set to 0, the training mean once standardised; mimics an
        electrode that loses contact. It comes before the mixup blend, so a blended object's
        dropped electrode keeps its partner's share.
    channels : array-like (C, F) of bool or None
        Which electrodes each feature column depends on (:func:`ctxnet.features.column_channels`);
        ``None`` for windows, whose last axis holds the channels.
    mixup : float
        Mixup (Zhang et al. 2018) of the standardised inputs during training: every window
        is blended with another window of its batch, ``s x_i + (1 - s) x_j`` with
        ``s = max(u, 1 - u)``, ``u ~ Beta(mixup, mixup)``, and learnt with the blended
        targets of :func:`~ctxnet.models.heads.joint_loss` (0: off; the training accuracy
        counts the dominant class).
    mixup_pairs : {"any", "same_class"}
        Whom a window is blended with: any window of its batch, or (``"same_class"``) one of
        its own class in the batch (itself where it is the only one), so that the targets
        stay as they are: windows of one class are blended (of one recording or of
        different ones, as the batch holds them), and no class boundary is blurred
        (:func:`same_class_partners`).
    label_smoothing : float
        Label smoothing inside every box in the training loss
        (:func:`~ctxnet.models.heads.joint_loss`; 0: off).
    smooth_val_loss : bool
        Smooth the validation loss the same way (what early stopping and the kept epoch
        watch with ``monitor="val_loss"``: then the objective the network trains); the
        validation accuracy is never changed.
    optimizer : callable
        ``optimizer(parameters, lr=lr, weight_decay=weight_decay)`` (default
        :data:`DEFAULT_OPTIMIZER`).
    ema_epochs : float
        An exponential moving average of the weights (:class:`WeightAverage`) with this
        time constant in epochs (0: off), updated after every training batch. From each
        epoch's last step to the next epoch's first the network holds the average, so the
        validation split, the kept epoch, the epoch callbacks and checkpoints all see it,
        and a training returns it (where no kept epoch is restored); the optimiser goes on
        from the live weights. Checkpoints hold the average only (no resuming state).
    encoder_lr_scale : float
        The encoder's parameters learn at ``lr * encoder_lr_scale`` (their own parameter
        group; 0: weights frozen, AdamW's decoupled weight decay scales with the rate too,
        while a BatchNorm's running statistics, cnn1d and tcn, still adapt to the
        target); 1: one group, as before the option existed. The default cosine schedule
        keeps the ratio; a user ``scheduler`` that sets absolute rates (OneCycleLR)
        overrides it.
    scheduler : callable or None
        ``scheduler(optimizer)``, stepped per epoch; ``None``: cosine over ``max_epochs``.
    validation : DataLoader of (objects, classes) batches, or None
        The early-stopping split, scored after the last training step of every epoch
        (:meth:`validate`) instead of in Lightning's validation loop: the same weights,
        batches, evaluation mode and precision context, and the same one random draw of a
        new DataLoader iterator, so the same ``val_loss``, ``val_acc`` and random streams
        to the bit, without the loop's per-epoch overhead (a tenth of a selection training).

    publish_metrics : bool
        Hand the epoch metrics to Lightning's logging (``self.log``: loggers, progress bar,
        ``trainer.callback_metrics``). :func:`ctxnet.models.training.train_network` turns it
        off where nothing but its own callbacks listens: they read :attr:`epoch_metrics`,
        and Lightning's logging costs about a sixth of a small network's training.

    Attributes
    ----------
    epoch_metrics : dict of str to float
        ``train_loss``, ``train_acc``, ``val_loss``, ``val_acc`` of the epoch that ends (the
        ``val_`` ones with a validation split), where the accuracy is over (window, box)
        pairs whose box contains the window's class: complete when the epoch's
        ``on_train_epoch_end`` hooks run. The same values are logged when published.
    """

    def __init__(self, network: CtxNetwork, box_weights: torch.Tensor, per_box_mean: bool = True,
                 lr: float = 1e-3, weight_decay: float = 1e-4, max_epochs: int = 100,
                 noise: float = 0.0, gain: float = 0.0, optimizer=DEFAULT_OPTIMIZER,
                 scheduler=None, validation=None, publish_metrics: bool = True,
                 mixup: float = 0.0, encoder_lr_scale: float = 1.0, ema_epochs: float = 0.0,
                 label_smoothing: float = 0.0, smooth_val_loss: bool = False,
                 channel_dropout: float = 0.0, channels: torch.Tensor | None = None,
                 mixup_pairs: str = "any"):
        super().__init__()
        self.network = network
        self.optimizer, self.scheduler = optimizer, scheduler
        self.validation = validation
        self.register_buffer("box_weights", torch.as_tensor(box_weights, dtype=torch.float32))
        self.save_hyperparameters(ignore=["network", "box_weights", "optimizer", "scheduler",
                                          "validation", "publish_metrics", "channels"])
        if channel_dropout and channels is None and network.scaler.mean.ndim == 1:
            raise ValueError("channel_dropout on feature vectors needs the channels of their "
                             "columns (ctxnet.features.column_channels)")
        self.register_buffer("channels", None if channels is None
                             else torch.as_tensor(channels, dtype=torch.float32),
                             persistent=False)  # the fit's data, not the network's
        self.publish_metrics = publish_metrics
        self.epoch_metrics: dict[str, float] = {}
        self._sums = {"train": EpochMeans(), "val": EpochMeans()}
        self.average: WeightAverage | None = None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.network(x)

    def _augment(self, x: torch.Tensor) -> torch.Tensor:
        hp = self.hparams
        if hp.gain:
            shape = (x.shape[0], 1, x.shape[2]) if x.ndim == 3 else x.shape
            x = x * (1.0 + hp.gain * torch.randn(shape, device=x.device))
        if hp.noise:
            x = x + hp.noise * torch.randn_like(x)
        if hp.channel_dropout:
            x = self._drop_channels(x)
        return x

    def _drop_channels(self, x: torch.Tensor) -> torch.Tensor:
        """Each object's electrodes dropped with probability ``channel_dropout``: every input
        of a dropped one at 0, the training mean of the standardised input."""
        n_channels = x.shape[2] if self.channels is None else self.channels.shape[0]
        dropped = (torch.rand(x.shape[0], n_channels, device=x.device)
                   < self.hparams.channel_dropout).to(x.dtype)
        if self.channels is None:  # windows (B, T, C)
            return x * (1.0 - dropped)[:, None, :]
        return x * ((dropped @ self.channels.to(x.dtype)) == 0).to(x.dtype)

    def _mixup(self, y: torch.Tensor):
        """The batch's blending: ``(augment, mixed)`` for the network and the joint loss."""
        alpha = self.hparams.mixup
        u = torch.distributions.Beta(alpha, alpha).sample((len(y),)).to(y.device)
        share = torch.maximum(u, 1.0 - u)
        same_class = self.hparams.mixup_pairs == "same_class"
        partner = (same_class_partners(y) if same_class
                   else torch.randperm(len(y), device=y.device))

        def augment(z: torch.Tensor) -> torch.Tensor:
            z = self._augment(z)
            s = share.view(-1, *([1] * (z.ndim - 1)))
            return s * z + (1.0 - s) * z[partner]

        return augment, None if same_class else (y[partner], share)  # a partner's class: y's

    def _step(self, batch, stage: str) -> torch.Tensor:
        x, y = batch
        augment, mixed = None, None
        if stage == "train":
            augment = self._augment
            if self.hparams.mixup:
                augment, mixed = self._mixup(y)
        masked = self.network(x, augment=augment)
        masks = self.network.masks
        smoothed = stage == "train" or self.hparams.smooth_val_loss
        smoothing = self.hparams.label_smoothing if smoothed else 0.0
        loss = joint_loss(masked, y, masks, self.box_weights, self.hparams.per_box_mean, mixed,
                          smoothing)
        eligible = masks[:, y].T
        correct = (masked.argmax(dim=-1) == y[:, None]) & eligible
        acc = correct.sum() / eligible.sum().clamp_min(1)
        self._sums[stage].add(loss.detach(), acc.detach(), len(y))
        return loss

    def on_train_start(self):
        if self.hparams.ema_epochs:
            steps = self.hparams.ema_epochs * max(1, self.trainer.num_training_batches)
            self.average = WeightAverage(self.network, steps)

    def on_train_end(self):
        if self.average is not None and not self.average.swapped:
            self.average.swap()  # a stop inside an epoch (max_steps, max_time) returns it too

    def on_train_epoch_start(self):
        if self.average is not None and self.average.swapped:
            self.average.swap()  # the live weights back for the optimiser
        self._sums["train"] = EpochMeans()
        self.epoch_metrics = {}

    def training_step(self, batch, batch_idx):
        return self._step(batch, "train")

    def on_train_batch_end(self, outputs, batch, batch_idx):
        # Logged at the last batch, not in on_train_epoch_end: History runs before that hook.
        if self.average is not None:
            self.average.update()
        if batch_idx + 1 == self.trainer.num_training_batches:
            if self.average is not None:
                self.average.swap()  # the epoch ends with the averaged weights
            if self.validation is not None:  # first: the order Lightning's loop logged in
                self.validate()
            self._log_epoch("train")

    @torch.no_grad()
    def validate(self) -> None:
        """Score and log the validation batches with the current weights, in eval mode."""
        self._sums["val"] = EpochMeans()
        modes = {module: module.training for module in self.network.modules()}
        self.network.eval()
        try:
            with self.trainer.precision_plugin.val_step_context():
                for x, y in self.validation:
                    self._step((x.to(self.device), y.to(self.device)), "val")
        finally:
            for module, training in modes.items():
                module.train(training)
        self._log_epoch("val")

    def _log_epoch(self, stage: str) -> None:
        # One self.log per metric and epoch: per batch it cost a third of a training's time.
        for name, value in self._sums[stage].means().items():
            self.epoch_metrics[f"{stage}_{name}"] = float(value)
            if self.publish_metrics:
                self.log(f"{stage}_{name}", value, on_step=False, on_epoch=True,
                         prog_bar=stage == "val" or name == "loss", batch_size=1)

    def configure_optimizers(self):
        hp = self.hparams
        parameters = self.parameters()
        if hp.encoder_lr_scale != 1.0:
            encoder = list(self.network.encoder.parameters())
            ids = {id(p) for p in encoder}
            parameters = [{"params": encoder, "lr": hp.lr * hp.encoder_lr_scale},
                          {"params": [p for p in self.parameters() if id(p) not in ids]}]
        optimizer = self.optimizer(parameters, lr=hp.lr, weight_decay=hp.weight_decay)
        if self.scheduler is None:
            schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer,
                                                                  T_max=max(1, hp.max_epochs))
        else:
            schedule = self.scheduler(optimizer)
        return {"optimizer": optimizer, "lr_scheduler": schedule}

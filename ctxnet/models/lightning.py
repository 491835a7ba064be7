"""The LightningModule of CtxNet: joint masked loss, configurable optimiser and schedule."""

from __future__ import annotations

import lightning as L
import torch

from ctxnet.models.heads import joint_loss
from ctxnet.models.network import CtxNetwork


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
    optimizer : callable
        ``optimizer(parameters, lr=lr, weight_decay=weight_decay)`` (default AdamW).
    scheduler : callable or None
        ``scheduler(optimizer)``, stepped per epoch; ``None``: cosine over ``max_epochs``.

    Logged: ``train_loss``, ``train_acc``, ``val_loss``, ``val_acc`` per epoch, where the
    accuracy is over (window, box) pairs whose box contains the window's class.
    """

    def __init__(self, network: CtxNetwork, box_weights: torch.Tensor, per_box_mean: bool = True,
                 lr: float = 1e-3, weight_decay: float = 1e-4, max_epochs: int = 100,
                 noise: float = 0.0, gain: float = 0.0, optimizer=torch.optim.AdamW,
                 scheduler=None):
        super().__init__()
        self.network = network
        self.optimizer, self.scheduler = optimizer, scheduler
        self.register_buffer("box_weights", torch.as_tensor(box_weights, dtype=torch.float32))
        self.save_hyperparameters(ignore=["network", "box_weights", "optimizer", "scheduler"])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.network(x)

    def _augment(self, x: torch.Tensor) -> torch.Tensor:
        hp = self.hparams
        if hp.gain:
            shape = (x.shape[0], 1, x.shape[2]) if x.ndim == 3 else x.shape
            x = x * (1.0 + hp.gain * torch.randn(shape, device=x.device))
        if hp.noise:
            x = x + hp.noise * torch.randn_like(x)
        return x

    def _step(self, batch, stage: str) -> torch.Tensor:
        x, y = batch
        masked = self.network(x, augment=self._augment if stage == "train" else None)
        masks = self.network.masks
        loss = joint_loss(masked, y, masks, self.box_weights, self.hparams.per_box_mean)
        eligible = masks[:, y].T
        correct = (masked.argmax(dim=-1) == y[:, None]) & eligible
        acc = correct.sum() / eligible.sum().clamp_min(1)
        self.log(f"{stage}_loss", loss, on_step=False, on_epoch=True, prog_bar=True,
                 batch_size=len(y))
        self.log(f"{stage}_acc", acc, on_step=False, on_epoch=True, prog_bar=stage == "val",
                 batch_size=len(y))
        return loss

    def training_step(self, batch, batch_idx):
        return self._step(batch, "train")

    def validation_step(self, batch, batch_idx):
        self._step(batch, "val")

    def configure_optimizers(self):
        hp = self.hparams
        optimizer = self.optimizer(self.parameters(), lr=hp.lr, weight_decay=hp.weight_decay)
        if self.scheduler is None:
            schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer,
                                                                  T_max=max(1, hp.max_epochs))
        else:
            schedule = self.scheduler(optimizer)
        return {"optimizer": optimizer, "lr_scheduler": schedule}

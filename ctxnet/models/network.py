"""CtxNetwork: input scaling, a shared encoder, masked heads (one per box; plain: one box).

``forward(x) -> (B, n_boxes, C)`` masked logits of *raw* objects (the standardisation
fitted on the training split lives in the network, :class:`InputScaler`, so a saved
network is self-contained); box ``b``'s prediction is the argmax of row ``b`` (always
inside its class set, see :mod:`ctxnet.models.heads`). :class:`Ensemble` averages
networks; :func:`remask` shows a shared head through other box masks without retraining;
:class:`InputColumns` lets members that read different feature sets share one input.
The weights of the joint loss per box are chosen here from the structure (:func:`box_weights`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

from ctxnet.models.datamodule import Standardizer
from ctxnet.models.encoders import build_encoder, merged_encoder_params
from ctxnet.models.heads import SharedHead, build_head

LOSS_WEIGHTINGS = ("box", "window", "steps")


class InputScaler(nn.Module):
    """A fitted :class:`~ctxnet.models.datamodule.Standardizer` as the network's first layer.

    Buffers (saved with the weights): ``mean`` and ``scale`` broadcasting against one
    object, ``log_floor`` per last-axis column (0: the column stays linear).
    """

    def __init__(self, input_shape: Sequence[int]):
        super().__init__()
        last = int(input_shape[-1])
        shape = (last,) if len(input_shape) == 1 else (1, last)
        self.register_buffer("mean", torch.zeros(shape))
        self.register_buffer("scale", torch.ones(shape))
        self.register_buffer("log_floor", torch.zeros(last))

    def set(self, scaler: Standardizer) -> InputScaler:
        """Copy a fitted Standardizer's statistics."""
        self.mean.copy_(torch.as_tensor(scaler.mean, dtype=torch.float32).view_as(self.mean))
        self.scale.copy_(torch.as_tensor(scaler.scale, dtype=torch.float32).view_as(self.scale))
        floor = scaler.log_floor if scaler.log_floor is not None else 0.0
        self.log_floor.copy_(torch.as_tensor(floor, dtype=torch.float32).expand_as(self.log_floor))
        return self

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        logged = self.log_floor > 0
        if bool(logged.any()):
            floor = torch.where(logged, self.log_floor, torch.ones_like(self.log_floor))
            x = torch.where(logged, torch.log(torch.maximum(x, floor)), x)
        return (x - self.mean) / self.scale


class CtxNetwork(nn.Module):
    """Input scaling -> shared encoder -> masked head(s).

    Parameters
    ----------
    encoder : nn.Module with ``out_dim``
    head : MaskedHead
    scaler : InputScaler
    """

    def __init__(self, encoder: nn.Module, head: nn.Module, scaler: InputScaler):
        super().__init__()
        self.scaler = scaler
        self.encoder = encoder
        self.head = head

    @property
    def masks(self) -> torch.Tensor:
        return self.head.masks

    def forward(self, x: torch.Tensor, augment=None) -> torch.Tensor:
        """Masked logits; ``augment`` (training only) transforms the scaled input."""
        z = self.scaler(x)
        if augment is not None:
            z = augment(z)
        return self.head(self.encoder(z))

    def raw(self, x: torch.Tensor) -> torch.Tensor:
        """Unmasked logits ``(B, n_boxes, C)``."""
        return self.head.raw(self.encoder(self.scaler(x)))


def remask(network: CtxNetwork, masks: torch.Tensor) -> CtxNetwork:
    """A shared-head network seen through other box masks: same weights, no retraining.

    This is what makes OCtx cheap for CtxNet: the all-class network that scored the
    candidate bindings becomes, for the winner, a network with one mask per box.
    """
    if not isinstance(network.head, SharedHead):
        raise ValueError("only a shared head can be re-masked")
    head = SharedHead(network.head.layer.in_features, masks)
    head.layer.load_state_dict(network.head.layer.state_dict())
    return CtxNetwork(network.encoder, head, network.scaler)


class Ensemble(nn.Module):
    """Members averaged in probability: ``log(mean_m softmax(member_m(x)))`` per box.

    Every member is masked alike, so the average is exactly 0 outside each box (its log
    ``-inf``) and the argmax can still never leave the box.
    """

    def __init__(self, members: Sequence[CtxNetwork]):
        super().__init__()
        self.members = nn.ModuleList(members)

    @property
    def masks(self) -> torch.Tensor:
        return self.members[0].masks

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        logp = torch.stack([torch.log_softmax(m(x), dim=-1) for m in self.members])
        return torch.logsumexp(logp, dim=0) - math.log(len(self.members))


class InputColumns(nn.Module):
    """A network that reads the feature columns ``start:stop`` of its input.

    The members of an ensemble across candidate input sets
    (``CtxNetClassifier(ensemble_inputs=True)``) take one input, the candidates' features
    side by side, each member its own block of it.
    """

    def __init__(self, network: nn.Module, start: int, stop: int):
        super().__init__()
        self.network, self.start, self.stop = network, int(start), int(stop)

    @property
    def masks(self) -> torch.Tensor:
        return self.network.masks

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.network(x[:, self.start:self.stop])

    def raw(self, x: torch.Tensor) -> torch.Tensor:
        return self.network.raw(x[:, self.start:self.stop])


def build_network(encoder: str, encoder_params: dict | None, input_shape: Sequence[int],
                  head, masks: torch.Tensor, columns=None, member_params=None,
                  window_shape: Sequence[int] | None = None,
                  column_channels=None) -> nn.Module:
    """Encoder from the registry plus a ``per_box`` or ``shared`` head over ``masks``.

    ``head`` may be a list of head kinds: an :class:`Ensemble` of one network per entry;
    ``columns``, one ``(start, stop)`` per entry, gives each its block of feature columns
    (:class:`InputColumns`; None: all of ``input_shape``); ``member_params``, one dict per
    entry, the encoder arguments each changes over ``encoder_params`` (None: none);
    ``window_shape``, the fit's input shape, and ``column_channels``, ``(C, F)`` booleans
    over ``input_shape``'s columns, for an encoder that reads them
    (:func:`~ctxnet.models.encoders.build_encoder`; a member gets its block's columns).
    """
    if not isinstance(head, str):
        overrides = member_params or [None] * len(head)
        blocks = columns or [None] * len(head)
        members = []
        for h, block, extra in zip(head, blocks, overrides, strict=True):
            params = merged_encoder_params(encoder_params, extra)
            if block is None:
                members.append(build_network(encoder, params, input_shape, h, masks,
                                             window_shape=window_shape,
                                             column_channels=column_channels))
            else:
                start, stop = block
                own = None if column_channels is None else column_channels[:, start:stop]
                members.append(InputColumns(build_network(
                    encoder, params, (stop - start,), h, masks, window_shape=window_shape,
                    column_channels=own), start, stop))
        return members[0] if len(members) == 1 else Ensemble(members)
    enc = build_encoder(encoder, input_shape, encoder_params, window_shape, column_channels)
    return CtxNetwork(enc, build_head(head, enc.out_dim, masks), InputScaler(input_shape))


def box_weights(weighting, structure=None, n_boxes: int = 1) -> tuple[torch.Tensor, bool]:
    """Per-box weights of the joint loss and whether each box is averaged on its own.

    ``"box"``: every box counts the same (each averaged over its own windows);
    ``"window"``: every (window, box) pair counts the same, so the initial box, which sees
    every window, dominates; ``"steps"``: boxes weighted by how many steps of the
    protocol's movement sequences they decide (what SqCov rewards); a sequence of floats:
    those weights per box (averaged per box).
    """
    check_loss_weighting(weighting)
    if isinstance(weighting, str):
        if weighting == "steps" and structure is not None and n_boxes > 1:
            from ctxnet.criteria.sequences import movement_sequences

            counts = torch.zeros(n_boxes)
            for seq in movement_sequences(structure):
                for step in seq:
                    counts[step.box] += 1
            return counts / counts.mean(), True
        return torch.ones(n_boxes), weighting != "window"
    weights = torch.as_tensor([float(w) for w in weighting])
    if weights.shape != (n_boxes,):
        raise ValueError(f"model.loss_weighting={list(weighting)}: expected {n_boxes} box "
                         f"weights, one per box (the initial box first), got {len(weights)}")
    return weights, True


def check_loss_weighting(weighting) -> None:
    """Refuse a ``loss_weighting`` that is neither a name of :data:`LOSS_WEIGHTINGS` nor a
    sequence of finite non-negative box weights with a positive sum (its length, one per
    box, is checked by :func:`box_weights`, which knows the boxes)."""
    if isinstance(weighting, str):
        if weighting not in LOSS_WEIGHTINGS:
            raise ValueError(f"model.loss_weighting={weighting!r} is unknown; choose from "
                             f"{', '.join(LOSS_WEIGHTINGS)} or a list of box weights")
        return
    try:
        weights = [float(w) for w in weighting]
    except (TypeError, ValueError):
        weights = None
    if (weights is None or any(isinstance(w, bool) for w in weighting)
            or not all(math.isfinite(w) and w >= 0 for w in weights) or sum(weights) <= 0):
        raise ValueError(f"model.loss_weighting={weighting!r}: use one of "
                         f"{', '.join(LOSS_WEIGHTINGS)} or a list of finite non-negative box "
                         "weights, not all 0")


@torch.no_grad()
def batched_logits(network, X, masked: bool = True, batch: int = 1024) -> torch.Tensor:
    """Logits ``(n, n_boxes, C)`` of raw objects (an array) in evaluation mode, masked or
    raw (:attr:`CtxNetwork.raw`), in batches."""
    network.eval()
    forward = network if masked else network.raw
    outs = [forward(torch.from_numpy(X[i:i + batch])) for i in range(0, len(X), batch)]
    return torch.cat(outs) if outs else torch.empty(0, *network.masks.shape)

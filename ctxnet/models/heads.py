"""Masked output heads: a box can only ever predict its own classes.

A box's *mask* is a boolean row over the C classes (``True`` inside the box). Masking is
exact, not a penalty: logits are first made finite (NaN and -inf become the lowest float,
+inf the largest) and then every class outside the box is set to ``-inf``. So

* ``argmax`` can never leave the box (every in-box logit is finite, hence larger than
  ``-inf``; ties go to the lowest in-box class),
* the softmax gives exactly 0 outside the box and sums to 1 inside it,

whatever the network outputs. Two heads share the interface ``(B, D) -> (B, n_boxes, C)``:
``per_box`` (one linear layer per box, the default) and ``shared`` (one layer, a mask per
box: any class set can be scored from it without retraining, which OCtx uses).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn


def box_masks(box_classes: Sequence[Sequence[int]], n_classes: int) -> torch.Tensor:
    """Boolean masks ``(n_boxes, n_classes)`` from each box's class set."""
    masks = torch.zeros(len(box_classes), n_classes, dtype=torch.bool)
    for b, classes in enumerate(box_classes):
        if not classes:
            raise ValueError(f"box {b} has no class")
        masks[b, list(classes)] = True
    return masks


def mask_logits(logits: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Finite logits inside ``mask`` and ``-inf`` outside (``mask`` broadcasts).

    Every row of ``mask`` must hold at least one ``True``.
    """
    info = torch.finfo(logits.dtype)
    finite = torch.nan_to_num(logits, nan=info.min, posinf=info.max, neginf=info.min)
    return finite.masked_fill(~mask, float("-inf"))


def masked_argmax(logits: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The in-box class with the largest logit (first such class on ties)."""
    return mask_logits(logits, mask).argmax(dim=-1)


def masked_log_softmax(logits: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Log-probabilities over the box's classes; exactly ``-inf`` outside the box."""
    return torch.log_softmax(mask_logits(logits, mask), dim=-1)


class MaskedHead(nn.Module):
    """Base of the heads: holds the masks as a buffer (saved with the weights)."""

    def __init__(self, masks: torch.Tensor):
        super().__init__()
        self.register_buffer("masks", masks.clone().bool())

    @property
    def n_boxes(self) -> int:
        return int(self.masks.shape[0])

    @property
    def n_classes(self) -> int:
        return int(self.masks.shape[1])

    def raw(self, z: torch.Tensor) -> torch.Tensor:
        """Unmasked logits ``(B, n_boxes, C)``."""
        raise NotImplementedError

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return mask_logits(self.raw(z), self.masks)


class PerBoxHeads(MaskedHead):
    """One linear layer per box (the initial box included), each masked to its classes.

    The layers are stored as one ``Linear(D, n_boxes * C)`` (one matrix product for all).
    """

    def __init__(self, in_dim: int, masks: torch.Tensor):
        super().__init__(masks)
        self.layer = nn.Linear(in_dim, self.n_boxes * self.n_classes)

    def raw(self, z: torch.Tensor) -> torch.Tensor:
        return self.layer(z).view(-1, self.n_boxes, self.n_classes)


class SharedHead(MaskedHead):
    """One linear layer over all classes; box ``b`` sees it through mask ``b``."""

    def __init__(self, in_dim: int, masks: torch.Tensor):
        super().__init__(masks)
        self.layer = nn.Linear(in_dim, self.n_classes)

    def raw(self, z: torch.Tensor) -> torch.Tensor:
        return self.layer(z).unsqueeze(1).expand(-1, self.n_boxes, -1)


HEADS = {"per_box": PerBoxHeads, "shared": SharedHead}


def check_head(kind) -> None:
    """Refuse a head name that is not in :data:`HEADS`."""
    if not isinstance(kind, str) or kind not in HEADS:
        raise ValueError(f"model.head={kind!r} is unknown; choose from {', '.join(HEADS)}")


def build_head(kind: str, in_dim: int, masks: torch.Tensor) -> MaskedHead:
    """``per_box`` or ``shared`` head over ``masks``."""
    check_head(kind)
    return HEADS[kind](in_dim, masks)


def joint_loss(masked: torch.Tensor, y: torch.Tensor, masks: torch.Tensor,
               box_weights: torch.Tensor, per_box_mean: bool = True,
               mixed: tuple[torch.Tensor, torch.Tensor] | None = None,
               smoothing: float = 0.0) -> torch.Tensor:
    """Cross-entropy of every window in every box whose class set contains its class.

    Parameters
    ----------
    masked : (B, n_boxes, C) masked logits
    y : (B,) classes
    masks : (n_boxes, C)
    box_weights : (n_boxes,) non-negative weights
    per_box_mean : bool
        ``True``: average each box's loss over its eligible windows, then take the weighted
        mean over boxes (every box counts by its weight, whatever its size); ``False``:
        weighted mean over all eligible (window, box) pairs (large boxes count more).
    mixed : (partner classes (B,), share (B,)) or None
        Mixup targets: window ``i`` is ``share[i]`` of a window of class ``y[i]`` and
        ``1 - share[i]`` of one of class ``partner[i]``. In every box each class counts by
        its share if the box holds it and not at all otherwise, so a box never learns a
        class it does not contain; a (window, box) pair weighs the share of its classes
        inside the box. ``share = 1`` everywhere is the plain loss.
    smoothing : float
        Label smoothing inside every box (Szegedy et al. 2016): a class's target is
        ``1 - smoothing`` on it plus ``smoothing`` spread evenly over the box's classes
        (never outside the box); 0: the plain cross-entropy.
    """
    terms = [(y, None)] if mixed is None else [(y, mixed[1]), (mixed[0], 1.0 - mixed[1])]
    # Ineligible pairs get a harmless in-box target and weight 0 (no inf, no NaN gradient).
    fallback = masks.float().argmax(dim=1)
    logp = torch.log_softmax(masked, dim=-1)
    if smoothing:  # (B, n_boxes): the cross-entropy against the box's uniform distribution
        inside = torch.where(masks[None], logp, torch.zeros_like(logp))
        spread = -inside.sum(dim=-1) / masks.sum(dim=-1).clamp_min(1)[None]
    weight = loss = 0.0
    for classes, share in terms:
        eligible = masks[:, classes].T  # (B, n_boxes): the window's class is in the box
        target = torch.where(eligible, classes[:, None], fallback[None, :])
        nll = -logp.gather(-1, target.unsqueeze(-1)).squeeze(-1)
        if smoothing:
            nll = (1.0 - smoothing) * nll + smoothing * spread
        w = eligible.float() if share is None else eligible * share[:, None]
        loss = loss + torch.where(eligible, nll, torch.zeros_like(nll)) * w
        weight = weight + w
    if per_box_mean:
        counts = weight.sum(dim=0)
        present = counts > 0
        per_box = loss.sum(dim=0) / counts.clamp_min(1e-12)
        w = box_weights * present
        return (per_box * w).sum() / w.sum().clamp_min(1e-12)
    pairs = weight * box_weights[None, :]
    return (loss * box_weights[None, :]).sum() / pairs.sum().clamp_min(1e-12)

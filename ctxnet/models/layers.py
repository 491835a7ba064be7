"""Layers the encoders share."""

from __future__ import annotations

import torch
from torch import nn


class Dropout(nn.Dropout):
    """Dropout whose keep-mask is drawn as ``uniform >= p``: :class:`torch.nn.Dropout`'s
    operation, faster on CPU.

    In training every element is kept with probability ``1 - p`` and scaled by
    ``1 / (1 - p)``, as :func:`torch.nn.functional.dropout` does; in evaluation (or with
    ``p = 0``) the input passes unchanged. The one difference is how the mask is drawn:
    torch's CPU ``bernoulli_`` costs about twice ``rand`` (session 32: 0.13 against 0.07
    ms for a 64 x 256 batch), and an MLP encoder draws three masks a step. The random
    stream differs, not the distribution. ``inplace`` is not supported (the mask is
    applied out of place).
    """

    def __init__(self, p: float = 0.5):
        super().__init__(p)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training or self.p == 0.0:
            return x
        if self.p == 1.0:
            return torch.zeros_like(x)
        # In place on the fresh draw: 1.0 where kept, then the scale (no boolean tensor).
        keep = torch.rand_like(x).ge_(self.p).mul_(1.0 / (1.0 - self.p))
        return x * keep

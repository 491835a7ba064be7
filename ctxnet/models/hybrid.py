"""The hybrid encoder: the MLP on feature columns beside a 1-D CNN on the raw window.

``encoder=hybrid`` (``conf/encoder/hybrid.yaml``); its objects are CtxNet's own features
followed by the window's samples (``ctxnet.features.RawWindow`` last in the extractor:
``model=ctxnet_hybrid``), so it needs raw windows as ``X`` and ``model.features``
(``ctxnet.models.inputs.check_window_last``, before any data is read).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ctxnet.models.encoders import CNN1DEncoder, MLPEncoder, register_encoder


class HybridEncoder(nn.Module):
    """The MLP on feature columns beside a 1-D CNN on the raw window they were computed from.

    Its objects are a feature vector followed by the window's samples, time-major
    (``ctxnet.features.RawWindow`` last: ``model=ctxnet_hybrid``); every box head reads
    both embeddings. The window columns arrive z-scored column by column (the input
    scaling); the CNN's front end removes each window's mean and RMS level, as for windows.

    Parameters
    ----------
    input_shape : (F,)
        ``F`` = feature columns + ``T * C``.
    window_shape : (T, C)
        The fit's window shape (given by CtxNet, :func:`build_encoder`).
    features : dict or None
        Arguments of the :class:`MLPEncoder` on the feature columns.
    window : dict or None
        Arguments of the :class:`CNN1DEncoder` on the window.
    """

    input_kind = "features"
    parts = {"features": MLPEncoder, "window": CNN1DEncoder}  # their arguments, checked

    def __init__(self, input_shape, window_shape=None, features=None, window=None):
        super().__init__()
        if window_shape is None or len(window_shape) != 2:
            raise ValueError("encoder hybrid needs raw windows as X, its features computed "
                             f"inside (model.features); got inputs of shape {window_shape}")
        self.window_shape = tuple(int(s) for s in window_shape)
        self.n_features = int(input_shape[0]) - int(np.prod(self.window_shape))
        if self.n_features < 1:
            raise ValueError(f"encoder hybrid: {input_shape[0]} input columns hold no features "
                             f"before a {self.window_shape} window's samples; put "
                             "ctxnet.features.RawWindow last in a FeatureUnion after them")
        self.features = MLPEncoder((self.n_features,), **dict(features or {}))
        self.window = CNN1DEncoder(self.window_shape, **dict(window or {}))
        self.out_dim = self.features.out_dim + self.window.out_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        raw = x[:, self.n_features:].reshape(-1, *self.window_shape)
        return torch.cat([self.features(x[:, :self.n_features]), self.window(raw)], dim=1)


register_encoder("hybrid", HybridEncoder, "features")

"""The channel-wise encoder: one MLP shared by every electrode's feature columns.

``encoder=channelwise`` (``conf/encoder/channelwise.yaml``; ``model=ctxnet_channelwise``).
The same statistic of every electrode (its MAV, its DWT band energies...) is read by the
same weights, as a convolution shares them along time; the electrode embeddings, side by
side in electrode order, then go through an :class:`~ctxnet.models.encoders.MLPEncoder`,
which keeps the spatial pattern that tells the classes apart. The shared part does not
depend on the number of electrodes, so it is what could carry over between armbands of 8
and 10 (cross-dataset pretraining: not offered yet, ``pretrain=loso`` refuses it).

Which columns belong to which electrode is found by probing the fitted extractor
(:func:`ctxnet.features.column_channels`; CtxNet gives the map at every build and keeps
it in its checkpoint, ``column_channels_``), so it needs
raw windows as ``X`` and ``model.features`` computed electrode by electrode (``td``,
``dwt``, ``tdpsd`` and their unions). Within an electrode, its columns keep their order
in the feature vector; every electrode must have as many, in the same order of
statistics, which per-electrode extractors give.
"""

from __future__ import annotations

import numpy as np
import torch
from sklearn.base import clone
from torch import nn

from ctxnet.features import column_channels
from ctxnet.models.encoders import MLPEncoder, register_encoder

NEEDS_FEATURES = ("encoder channelwise groups feature columns by electrode: give CtxNet raw "
                  "windows and its extractor as model.features (e.g. model=ctxnet_channelwise)")


def electrode_columns(column_channels, n_columns: int) -> np.ndarray:
    """``(C, k)`` column indices, electrode by electrode, of a ``(C, F)`` boolean map.

    Raises ValueError unless every column comes from exactly one electrode and every
    electrode has ``k`` columns.
    """
    if column_channels is None:
        raise ValueError(NEEDS_FEATURES)
    depends = np.asarray(column_channels, dtype=bool)
    if depends.ndim != 2 or depends.shape[1] != n_columns:
        raise ValueError(f"encoder channelwise: column_channels of shape {depends.shape} does "
                         f"not map the {n_columns} input columns")
    owners = depends.sum(axis=0)
    shared, constant = np.flatnonzero(owners > 1), np.flatnonzero(owners == 0)
    if shared.size:
        raise ValueError(f"encoder channelwise: feature column(s) {shared[:5].tolist()} are "
                         "computed from several electrodes; use features computed electrode "
                         "by electrode (td, dwt, tdpsd) or encoder=mlp")
    if constant.size:
        raise ValueError(f"encoder channelwise: feature column(s) {constant[:5].tolist()} do "
                         "not change with any electrode (ctxnet.features.column_channels); "
                         "drop them from the extractor or use encoder=mlp")
    counts = depends.sum(axis=1)
    if np.any(counts != counts[0]):
        raise ValueError(f"encoder channelwise: the electrodes have {counts.tolist()} feature "
                         "columns each; compute the same statistics on every electrode or "
                         "use encoder=mlp")
    return np.stack([np.flatnonzero(row) for row in depends])


def check_statistics_order(extractor, index: np.ndarray) -> None:
    """Refuse electrodes whose columns (``index``, :func:`electrode_columns`) are not the same
    statistics in the same order, where the fitted ``extractor``'s column names tell (the
    project's name electrode ``c`` ``ch<c+1>_``; names without that tag are not checked)."""
    try:
        names = np.asarray(extractor.get_feature_names_out(), dtype=str)
    except (AttributeError, ValueError, TypeError):  # a user's extractor without names
        return
    tags = [f"ch{c + 1}_" for c in range(len(index))]
    if not all(tag in name for tag, row in zip(tags, index, strict=True) for name in names[row]):
        return
    first = [name.replace(tags[0], "", 1) for name in names[index[0]]]
    for c in range(1, len(index)):
        if [name.replace(tags[c], "", 1) for name in names[index[c]]] != first:
            raise ValueError(f"encoder channelwise: the columns of electrode {c + 1} are not "
                             "electrode 1's statistics in the same order; compute the same "
                             "statistics on every electrode or use encoder=mlp")


def check_electrode_features(extractors: dict, X) -> None:
    """Refuse, before any training, an input set whose columns the encoder cannot group:
    ``extractors`` maps a candidate's name (``""``: ``model.features`` itself) to its
    extractor, fitted here on the windows ``X``."""
    if any(extractor is None for extractor in extractors.values()):
        raise ValueError(NEEDS_FEATURES)
    for name, extractor in extractors.items():
        fitted = clone(extractor).fit(X)
        depends = column_channels(fitted, X)
        try:
            check_statistics_order(fitted, electrode_columns(depends, depends.shape[1]))
        except ValueError as exc:
            raise ValueError(f"model.features{'.' + name if name else ''}: {exc}") from None


class ChannelwiseEncoder(nn.Module):
    """One MLP on each electrode's feature columns (weights shared), then an MLP across them.

    Parameters
    ----------
    input_shape : (F,)
    column_channels : array-like (C, F) of bool
        The electrode of every input column (given by CtxNet, :func:`build_encoder`).
    channel_hidden : sequence of int
        Widths of the shared per-electrode MLP; electrode embeddings of ``channel_hidden[-1]``
        (empty: the electrode's columns as they are, which makes it ``mlp`` with its
        columns in electrode order).
    hidden : sequence of int
        Widths of the MLP across the ``C * channel_hidden[-1]`` embeddings; the last one
        is ``out_dim``.
    dropout : float
        Dropout after every hidden layer of both MLPs.
    input_dropout : float
        Dropout on the input features.
    """

    input_kind = "features"

    def __init__(self, input_shape, column_channels=None, channel_hidden=(32,),
                 hidden=(256, 256), dropout=0.2, input_dropout=0.1):
        super().__init__()
        index = electrode_columns(column_channels, int(input_shape[0]))
        # The data's map, rebuilt with the network: not a weight, so not in the state_dict.
        self.register_buffer("index", torch.as_tensor(index, dtype=torch.long),
                             persistent=False)
        self.electrode = MLPEncoder((index.shape[1],), channel_hidden, dropout, input_dropout)
        self.across = MLPEncoder((index.shape[0] * self.electrode.out_dim,), hidden, dropout,
                                 input_dropout=0.0)
        self.out_dim = self.across.out_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        per_electrode = self.electrode(x[:, self.index])  # (B, C, k) -> (B, C, h)
        return self.across(per_electrode.flatten(1))


register_encoder("channelwise", ChannelwiseEncoder, "features")

"""Encoders of CtxNet: a registry of networks mapping one input to an embedding.

Every encoder maps a batch to ``(batch, out_dim)``; its ``input_kind`` says which input the
protocol feeds it (:func:`ctxnet.protocol.subject_inputs` gives both per subject):

================ ========== ================ ==============================================
name             input_kind input shape      what it is
================ ========== ================ ==============================================
``mlp``          features   ``(B, F)``       MLP on DWT features (F = 192 for 8 ch.)
``cnn1d``        windows    ``(B, T, C)``    strided 1-D CNN on raw windows
``tcn``          windows    ``(B, T, C)``    dilated residual temporal conv. network
``hybrid``       features   ``(B, F + T C)`` ``mlp`` on features beside ``cnn1d`` on the
                                             raw window (:mod:`ctxnet.models.hybrid`)
``channelwise``  features   ``(B, F)``       one MLP shared by every electrode's columns,
                                             then ``mlp`` across the electrodes
                                             (:mod:`ctxnet.models.channelwise`)
================ ========== ================ ==============================================

The window encoders share a front end (:class:`WindowFrontEnd`): per-window DC removal
(the signal's own high-pass), an optional RMS normalisation of each window (force-level
invariance) and a strided stem convolution; they pool with mean and log-energy, the two
statistics EMG amplitude features are built on. Any ``nn.Module`` class with an
``input_kind`` attribute, taking the object shape first, can be passed as the encoder
(``conf/encoder/<name>.yaml`` is a ``_target_`` node with ``_partial_: true``), or
registered by name with :func:`register_encoder`.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial

import torch
from torch import nn

from ctxnet.models.layers import Dropout

INPUT_KINDS = ("features", "windows")
#: The argument an encoder takes to be given the fit's window shape (``hybrid``).
WINDOW_SHAPE = "window_shape"
#: The argument an encoder takes to be given the electrodes of its feature columns, ``(C, F)``
#: booleans (:func:`ctxnet.features.column_channels`; ``channelwise``).
COLUMN_CHANNELS = "column_channels"
#: Arguments that come from the fit's data, never from a setting (``encoder_params``).
DATA_ARGUMENTS = (WINDOW_SHAPE, COLUMN_CHANNELS)


@dataclass(frozen=True)
class EncoderSpec:
    """A registered encoder: ``build(input_shape, **params) -> nn.Module`` and its input kind."""

    build: Callable[..., nn.Module]
    input_kind: str


ENCODERS: dict[str, EncoderSpec] = {}


def register_encoder(name: str, build: Callable[..., nn.Module], input_kind: str) -> None:
    """Make ``encoder=name`` available; ``build(input_shape, **params)`` must set ``out_dim``.

    ``input_shape`` is one object's shape: ``(F,)`` for features, ``(T, C)`` for windows.
    """
    if input_kind not in INPUT_KINDS:
        raise ValueError(f"input_kind must be one of {INPUT_KINDS}, not {input_kind!r}")
    ENCODERS[name] = EncoderSpec(build, input_kind)


def encoder_spec(encoder) -> EncoderSpec:
    """The build function and input kind of ``encoder``.

    ``encoder`` is a registered name, or (as braindecode's ``module=``) an ``nn.Module``
    class or a ``functools.partial`` of one (what a Hydra ``_target_`` node with
    ``_partial_: true`` gives) whose class has an ``input_kind`` attribute; it is called
    with the object shape first.
    """
    if isinstance(encoder, str):
        try:
            return ENCODERS[encoder]
        except KeyError:
            raise ValueError(f"unknown encoder {encoder!r}; choose from "
                             f"{', '.join(ENCODERS)}") from None
    kind = getattr(_encoder_class(encoder), "input_kind", None)
    if kind not in INPUT_KINDS:
        raise ValueError(f"encoder {encoder!r}: its class needs an input_kind attribute, one "
                         f"of {INPUT_KINDS}")
    return EncoderSpec(encoder, kind)


def encoder_name(encoder) -> str:
    """A short name for tables and titles: the registry name where there is one."""
    if isinstance(encoder, str):
        return encoder
    cls = _encoder_class(encoder)
    for name, spec in ENCODERS.items():
        if spec.build is cls:
            return name
    return getattr(cls, "__name__", str(cls))


def encoder_to_dict(encoder, params: dict | None) -> dict:
    """``encoder`` (name, class or partial) and its ``params`` as plain data, for files."""
    if isinstance(encoder, str):
        return {"name": encoder, "params": dict(params or {})}
    cls = _encoder_class(encoder)
    keywords = dict(getattr(encoder, "keywords", None) or {})
    return {"target": f"{cls.__module__}.{cls.__qualname__}",
            "params": merged_encoder_params(keywords, params)}


def encoder_from_dict(spec: dict):
    """Inverse of :func:`encoder_to_dict`: ``(encoder, params)``; only ``nn.Module`` classes."""
    if "name" in spec:
        return spec["name"], spec["params"] or None
    module, _, name = spec["target"].rpartition(".")
    cls = getattr(importlib.import_module(module), name, None)
    if not (isinstance(cls, type) and issubclass(cls, nn.Module)):
        raise ValueError(f"encoder {spec['target']!r} is not an nn.Module class")
    return partial(cls, **spec["params"]), None


def merged_encoder_params(params: dict | None, overrides: dict | None) -> dict | None:
    """``overrides`` (a candidate's ``encoder_params``) over ``params`` (None: none at all);
    a mapping over a mapping (a part's arguments, ``hybrid``) is merged key by key."""
    if not overrides:
        return params
    merged = dict(params or {})
    for key, value in overrides.items():
        both = isinstance(value, Mapping) and isinstance(merged.get(key), Mapping)
        merged[key] = {**merged[key], **value} if both else value
    return merged


def check_encoder_params(encoder, params: dict | None, where: str) -> None:
    """Refuse keyword arguments ``encoder``'s class does not take, naming ``where`` they are."""
    if not params:
        return
    cls = _encoder_class(encoder_spec(encoder).build)
    taken = [p for p in list(inspect.signature(cls).parameters.values())[1:]  # 1st: the shape
             if p.name not in DATA_ARGUMENTS]
    if any(p.kind is p.VAR_KEYWORD for p in taken):
        return
    known = sorted(p.name for p in taken)
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ValueError(f"{where}: encoder {encoder_name(encoder)!r} takes no argument(s) "
                         f"{unknown}; it takes {known}")
    for key, part in getattr(cls, "parts", {}).items():
        if not isinstance(params.get(key) or {}, Mapping):
            raise ValueError(f"{where}.{key} must be a mapping of {encoder_name(part)!r} "
                             f"arguments, not {params[key]!r}")
        check_encoder_params(part, params.get(key), f"{where}.{key}")  # a part's own dict


def check_encoder(encoder, params: dict | None) -> None:
    """An estimator's encoder arguments checked before training: the keywords a partial
    ``encoder`` binds (a Hydra ``_target_`` node's keys) and ``encoder_params``."""
    if isinstance(encoder, partial):
        check_encoder_params(encoder, encoder.keywords, "encoder")
    check_encoder_params(encoder, params, "encoder_params")


def _encoder_class(encoder):
    while isinstance(encoder, partial):
        encoder = encoder.func
    return encoder


def data_arguments(encoder) -> tuple[str, ...]:
    """The :data:`DATA_ARGUMENTS` ``encoder``'s class takes (``hybrid``: ``window_shape``;
    ``channelwise``: ``column_channels``)."""
    taken = inspect.signature(_encoder_class(encoder_spec(encoder).build)).parameters
    return tuple(name for name in DATA_ARGUMENTS if name in taken)


def build_encoder(encoder, input_shape: Sequence[int], params: dict | None = None,
                  window_shape: Sequence[int] | None = None,
                  column_channels=None) -> nn.Module:
    """Instantiate ``encoder`` (see :func:`encoder_spec`) for objects of ``input_shape``.

    An encoder whose class takes a ``window_shape`` argument (``hybrid``) is given the
    shape of the fit's inputs, ``(T, C)`` for windows, as braindecode gives a model its
    ``n_chans`` and ``n_times`` from the data; one that takes ``column_channels``
    (``channelwise``) the electrodes of its feature columns, ``(C, F)`` booleans.
    """
    spec = encoder_spec(encoder)
    expected = 1 if spec.input_kind == "features" else 2
    if len(input_shape) != expected:
        raise ValueError(
            f"encoder {encoder_name(encoder)!r} takes {spec.input_kind} of {expected}-D "
            f"objects, got objects of shape {tuple(input_shape)}"
        )
    bound = getattr(spec.build, "keywords", None) or {}  # a partial's: its parts merge too
    params = merged_encoder_params({k: v for k, v in bound.items() if isinstance(v, Mapping)},
                                   params) or {}
    given = {WINDOW_SHAPE: None if window_shape is None else tuple(window_shape),
             COLUMN_CHANNELS: column_channels}
    params.update({name: given[name] for name in data_arguments(encoder)})
    return spec.build(tuple(int(s) for s in input_shape), **params)


class MLPEncoder(nn.Module):
    """``[Linear -> LayerNorm -> GELU -> Dropout] x len(hidden)`` on a feature vector.

    Parameters
    ----------
    input_shape : (F,)
    hidden : sequence of int
        Widths of the hidden layers; the last one is ``out_dim``.
    dropout : float
        Dropout after every hidden layer.
    input_dropout : float
        Dropout on the input features (a cheap augmentation for small training sets).
    skip : bool
        Wide and deep (Cheng et al. 2016): the standardised input features are passed on
        beside the last hidden layer (``out_dim = hidden[-1] + F``), so every box's linear
        head is a linear model of the features plus the MLP's correction; a linear model
        carries over to a shifted recording more predictably than the MLP alone.
    """

    input_kind = "features"

    def __init__(self, input_shape, hidden=(256, 256), dropout=0.2, input_dropout=0.1,
                 skip=False):
        super().__init__()
        layers: list[nn.Module] = [Dropout(input_dropout)] if input_dropout else []
        width = input_shape[0]
        for h in hidden:
            layers += [nn.Linear(width, h), nn.LayerNorm(h), nn.GELU(), Dropout(dropout)]
            width = h
        self.net = nn.Sequential(*layers)
        self.skip = bool(skip) and bool(hidden)  # without hidden layers it is linear already
        self.out_dim = width + (input_shape[0] if self.skip else 0)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.skip:
            return torch.cat([self.net(x), x], dim=-1)
        return self.net(x)


class WindowFrontEnd(nn.Module):
    """Raw window ``(B, T, C)`` -> ``(B, width, T / stride)``: DC removal, RMS norm, stem.

    Parameters
    ----------
    n_channels : int
    width : int
        Output feature maps of the stem.
    kernel, stride : int
        Stem convolution; the stride sets the time resolution of the rest of the network.
    rms_norm : bool
        Divide each window by its RMS over channels and time, keeping the spatial pattern
        (which carries the class) and dropping the contraction level; ``log_rms`` of the
        window is returned beside the maps so the head can still use it.
    """

    def __init__(self, n_channels, width, kernel=9, stride=4, rms_norm=True):
        super().__init__()
        self.rms_norm = rms_norm
        self.stem = nn.Sequential(
            nn.Conv1d(n_channels, width, kernel, stride=stride, padding=kernel // 2),
            nn.BatchNorm1d(width), nn.GELU(),
        )

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = x.transpose(1, 2)  # (B, C, T)
        x = x - x.mean(dim=2, keepdim=True)
        energy = x.pow(2).mean(dim=(1, 2), keepdim=True).clamp_min(1e-12)
        if self.rms_norm:
            x = x / energy.sqrt()
        return self.stem(x), 0.5 * energy.log().flatten(1)


def pool_maps(maps: torch.Tensor) -> torch.Tensor:
    """Mean and log-energy of every feature map over time: ``(B, W, T) -> (B, 2 W)``."""
    return torch.cat([maps.mean(dim=2), maps.pow(2).mean(dim=2).add(1e-6).log()], dim=1)


class CNN1DEncoder(nn.Module):
    """Strided 1-D CNN on raw windows.

    Front end (:class:`WindowFrontEnd`), then ``[Conv1d(stride 2) -> BatchNorm -> GELU]``
    per entry of ``channels``, mean/log-energy pooling, ``Linear -> out_dim``.

    Parameters
    ----------
    input_shape : (T, C)
    channels : sequence of int
        Feature maps of the stem and of each further block.
    kernel : int
    stem_stride : int
    rms_norm : bool
        See :class:`WindowFrontEnd`.
    dropout : float
    out_dim : int
    """

    input_kind = "windows"

    def __init__(self, input_shape, channels=(32, 64, 64), kernel=9, stem_stride=4,
                 rms_norm=True, dropout=0.2, out_dim=128):
        super().__init__()
        _, n_channels = input_shape
        self.front = WindowFrontEnd(n_channels, channels[0], kernel, stem_stride, rms_norm)
        blocks: list[nn.Module] = []
        for c_in, c_out in zip(channels[:-1], channels[1:], strict=True):
            blocks += [nn.Conv1d(c_in, c_out, kernel, stride=2, padding=kernel // 2),
                       nn.BatchNorm1d(c_out), nn.GELU()]
        self.blocks = nn.Sequential(*blocks)
        self.proj = nn.Sequential(Dropout(dropout), nn.Linear(2 * channels[-1] + 1, out_dim),
                                  nn.GELU())
        self.out_dim = out_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        maps, log_rms = self.front(x)
        return self.proj(torch.cat([pool_maps(self.blocks(maps)), log_rms], dim=1))


class TemporalBlock(nn.Module):
    """Residual block of two dilated convolutions (non-causal: a window is decided whole)."""

    def __init__(self, width, kernel, dilation, dropout):
        super().__init__()
        pad = dilation * (kernel - 1) // 2
        self.net = nn.Sequential(
            nn.Conv1d(width, width, kernel, padding=pad, dilation=dilation),
            nn.BatchNorm1d(width), nn.GELU(), Dropout(dropout),
            nn.Conv1d(width, width, kernel, padding=pad, dilation=dilation),
            nn.BatchNorm1d(width),
        )
        self.act = nn.GELU()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.act(x + self.net(x))


class TCNEncoder(nn.Module):
    """Temporal convolutional network on raw windows.

    Front end (:class:`WindowFrontEnd`), residual blocks with dilations ``1, 2, 4, ...``
    (receptive field ``1 + 2 (kernel - 1) (2^levels - 1)`` stem steps), mean/log-energy
    pooling, ``Linear -> out_dim``.

    Parameters
    ----------
    input_shape : (T, C)
    width : int
    levels : int
        Number of residual blocks.
    kernel : int
        Odd kernel size of the dilated convolutions.
    stem_stride : int
    rms_norm : bool
    dropout : float
    out_dim : int
    """

    input_kind = "windows"

    def __init__(self, input_shape, width=48, levels=4, kernel=3, stem_stride=8,
                 rms_norm=True, dropout=0.2, out_dim=128):
        super().__init__()
        if kernel % 2 == 0:
            raise ValueError(f"tcn kernel must be odd (same-length output), not {kernel}")
        _, n_channels = input_shape
        self.front = WindowFrontEnd(n_channels, width, 2 * stem_stride + 1, stem_stride, rms_norm)
        self.blocks = nn.Sequential(*(TemporalBlock(width, kernel, 2 ** i, dropout)
                                      for i in range(levels)))
        self.proj = nn.Sequential(Dropout(dropout), nn.Linear(2 * width + 1, out_dim), nn.GELU())
        self.out_dim = out_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        maps, log_rms = self.front(x)
        return self.proj(torch.cat([pool_maps(self.blocks(maps)), log_rms], dim=1))


register_encoder("mlp", MLPEncoder, "features")
register_encoder("cnn1d", CNN1DEncoder, "windows")
register_encoder("tcn", TCNEncoder, "windows")

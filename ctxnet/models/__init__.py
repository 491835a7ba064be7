"""CtxNet: a shared sEMG encoder with masked per-box heads (Lightning, Hydra, scikit-learn).

Networks (:mod:`~ctxnet.models.encoders`, :mod:`~ctxnet.models.heads`,
:mod:`~ctxnet.models.network`) are apart from training (:mod:`~ctxnet.models.lightning`,
:mod:`~ctxnet.models.datamodule`, :mod:`~ctxnet.models.settings`,
:mod:`~ctxnet.models.training`); the scikit-learn
wrapper (:mod:`~ctxnet.models.wrapper`) puts CtxNet into the protocol beside the baselines.
"""

from ctxnet.models.channelwise import ChannelwiseEncoder
from ctxnet.models.curves import plot_curve
from ctxnet.models.encoders import ENCODERS, build_encoder, register_encoder
from ctxnet.models.heads import HEADS, box_masks, mask_logits, masked_argmax
from ctxnet.models.hybrid import HybridEncoder
from ctxnet.models.network import CtxNetwork, build_network
from ctxnet.models.persistence import CheckpointError
from ctxnet.models.pretrain import Pretrained, loso_pretrain
from ctxnet.models.settings import TrainSettings
from ctxnet.models.wrapper import CtxNetClassifier

__all__ = [
    "ENCODERS",
    "HEADS",
    "ChannelwiseEncoder",
    "CheckpointError",
    "CtxNetClassifier",
    "CtxNetwork",
    "HybridEncoder",
    "Pretrained",
    "TrainSettings",
    "box_masks",
    "build_encoder",
    "build_network",
    "loso_pretrain",
    "mask_logits",
    "masked_argmax",
    "plot_curve",
    "register_encoder",
]

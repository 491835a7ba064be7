"""Online control of the prosthesis: streaming box state machine on a live sEMG stream.

:class:`Controller` listens to a multichannel stream fed in chunks of any size, detects
contractions from the signal envelope (:mod:`~ctxnet.online.detector`), decides each one
with the classifier of the current box (:mod:`~ctxnet.online.scoring`,
:mod:`~ctxnet.online.scorers`), applies the movement to the box state machine and emits
timestamped events (:mod:`~ctxnet.online.events`). Controllers are saved and loaded
(:mod:`~ctxnet.online.serialize`); CtxNet runs under onnxruntime
(:mod:`~ctxnet.online.onnx_export`). :mod:`~ctxnet.online.replay` replays real
recordings through it.
"""

from ctxnet.online.buffer import RingBuffer
from ctxnet.online.controller import Controller, SegmentDecision
from ctxnet.online.detector import DetectorConfig
from ctxnet.online.envelope import RestCalibration
from ctxnet.online.events import KINDS, Event
from ctxnet.online.serialize import ControllerFileError

__all__ = [
    "KINDS",
    "Controller",
    "ControllerFileError",
    "DetectorConfig",
    "Event",
    "RestCalibration",
    "RingBuffer",
    "SegmentDecision",
]

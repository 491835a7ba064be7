"""Recognizers: the context-free baseline and the context-dependent system (scikit-learn API)."""

from ctxnet.recognizers.bank import ClassifierBank, PrefixCache
from ctxnet.recognizers.base import (
    BINDING_MODES,
    BoxRecognizerMixin,
    Decision,
    as_structure,
    check_class_range,
)
from ctxnet.recognizers.classifiers import CLASSIFIERS, box_pipeline, make_classifier
from ctxnet.recognizers.context import ContextRecognizer, PlainRecognizer
from ctxnet.recognizers.octx import choose_binding
from ctxnet.recognizers.selection import MutualInfoSelector, mutual_info_classif_fast

__all__ = [
    "BINDING_MODES",
    "CLASSIFIERS",
    "BoxRecognizerMixin",
    "ClassifierBank",
    "ContextRecognizer",
    "Decision",
    "MutualInfoSelector",
    "PlainRecognizer",
    "PrefixCache",
    "as_structure",
    "box_pipeline",
    "check_class_range",
    "choose_binding",
    "make_classifier",
    "mutual_info_classif_fast",
]

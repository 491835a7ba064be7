"""Recognizers: the context-free baseline and the context-dependent system (scikit-learn API)."""

from ctxnet.recognizers.bank import ClassifierBank, PrefixCache
from ctxnet.recognizers.classifiers import CLASSIFIERS, box_pipeline, make_classifier
from ctxnet.recognizers.context import ContextRecognizer, Decision, PlainRecognizer, as_structure
from ctxnet.recognizers.octx import BindingChoice, choose_binding
from ctxnet.recognizers.selection import MutualInfoSelector, mutual_info_classif_fast

__all__ = [
    "CLASSIFIERS",
    "BindingChoice",
    "ClassifierBank",
    "ContextRecognizer",
    "MutualInfoSelector",
    "Decision",
    "PlainRecognizer",
    "PrefixCache",
    "as_structure",
    "box_pipeline",
    "choose_binding",
    "make_classifier",
    "mutual_info_classif_fast",
]

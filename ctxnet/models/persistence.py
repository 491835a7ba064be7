"""Saving and loading a fitted :class:`ctxnet.models.CtxNetClassifier` (plain data + weights).

The file is read with ``torch.load(weights_only=True)``: it holds tensors and plain
Python data only (the encoder as a name or class path, the feature extractor as a spec of
:func:`ctxnet.features.features_to_spec`), never a pickled object. A file that cannot be
read so (missing, empty, truncated, another format, a pickle of objects) raises
:class:`CheckpointError` naming the file and what it should be; torch's own message is
not passed on, since one of them advises the unsafe ``weights_only=False``.
"""

from __future__ import annotations

import pickle
import warnings
import zipfile
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from sklearn.base import clone

from ctxnet.criteria import BindingChoice
from ctxnet.data import SignalAugment, atomic_path
from ctxnet.features import features_from_spec, features_to_spec
from ctxnet.models.encoders import encoder_from_dict, encoder_to_dict, merged_encoder_params
from ctxnet.models.heads import box_masks
from ctxnet.models.inputs import feature_candidates
from ctxnet.models.network import build_network
from ctxnet.models.settings import TrainSettings
from ctxnet.recognizers import as_structure

FORMAT = "ctxnet-classifier/4"
#: Formats :func:`load_classifier` reads (/2: no feature extractor, window shape = input shape;
#: /3: every member the estimator's encoder).
READS = ("ctxnet-classifier/2", "ctxnet-classifier/3", FORMAT)


class CheckpointError(ValueError):
    """A checkpoint file that cannot be used: the message names the file and the fix."""


WHAT = ("a CtxNetClassifier file (CtxNetClassifier.save, train.py's "
        "<out_dir>/<subject>/model.ckpt)")


def brief(exc: BaseException, limit: int = 200) -> str:
    """An exception's type and message on one line, at most ``limit`` characters."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:limit]}{'...' if len(text) > limit else ''}"


def read_checkpoint(path, what: str = WHAT):
    """``torch.load(path, weights_only=True)``, or a :class:`CheckpointError` naming ``path``.

    ``what`` says what the file should be, for the message.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such file; expected {what}")
    if path.stat().st_size == 0:
        raise CheckpointError(f"{path}: empty file (0 bytes); expected {what}")
    try:
        with warnings.catch_warnings():  # torch's note on a pickle protocol: ours says more
            warnings.filterwarnings("ignore", message="Detected pickle protocol")
            return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:  # torch's message advises weights_only=False: never that
        raise CheckpointError(f"{path}: holds Python objects that a safe load refuses (a "
                              f"pickle, e.g. model.joblib, or a foreign checkpoint); expected "
                              f"{what}") from None
    except (EOFError, RuntimeError, zipfile.BadZipFile, OSError, ValueError,
            KeyError, IndexError) as exc:  # a text file or stray bytes: the legacy unpickler's
        raise CheckpointError(f"{path}: unreadable ({type(exc).__name__}; truncated or not "
                              f"a torch file); expected {what}") from None


def save_classifier(clf, path) -> Path:
    """Write a fitted classifier's weights, binding and parameters to ``path``."""
    params = clf.get_params(deep=False)
    params["structure"] = None if clf.structure_ is None else clf.structure_.to_dict()
    params["pretrained_encoder"] = None  # its weights are in the state dict
    # Plain data only (the file is read with weights_only): the encoder as a name or
    # class path; optimiser, schedule and callbacks matter for training, not prediction.
    params["encoder"] = encoder_to_dict(clf.encoder, clf.encoder_params)
    params["encoder_params"] = None
    # Candidate feature sets: the chosen one is what the network takes (and what loads),
    # with the training settings it changed (they trained it).
    chosen = getattr(clf, "input_choice_", None)
    winner = None if chosen is None else feature_candidates(clf.features)[chosen.name]
    params.update({} if winner is None else winner.settings)
    if winner is not None:  # one extractor now: nothing left to rank or to compare on folds
        params["input_criterion"], params["input_folds"] = "sqcov", None
    # The weights a warm start shaped are in the state dict too: a clone fits as without it.
    params["encoder_shrink"], params["encoder_perturb"] = 1.0, 0.0
    columns = getattr(clf, "member_columns_", None)
    member_params = getattr(clf, "member_encoder_params_", None)
    if winner is not None and winner.encoder_params and columns is None:
        # Every member is the winner's: its encoder is what loads (and what a clone fits).
        params["encoder"] = encoder_to_dict(clf.encoder, merged_encoder_params(
            clf.encoder_params, winner.encoder_params))
        member_params = None
    params["optimizer"] = params["scheduler"] = params["callbacks"] = None
    params["features"] = features_to_spec(clf.features if winner is None else winner.extractor)
    if columns is not None:  # ensemble_inputs: the candidates side by side is what loads
        params["features"], params["ensemble_inputs"] = features_to_spec(clf.features_), False
    if isinstance(params["augment"], SignalAugment):
        params["augment"] = asdict(params["augment"])
    if isinstance(params["binding"], tuple):
        params["binding"] = list(params["binding"])
    choice = None if clf.choice_ is None else {
        "binding": list(clf.choice_.binding), "score": clf.choice_.score,
        "n_evaluations": clf.choice_.n_evaluations, "method": clf.choice_.method,
        "n_fits": clf.choice_.n_fits}
    path = Path(path)
    with atomic_path(path) as tmp:  # an interrupted save leaves no truncated checkpoint
        torch.save({"format": FORMAT, "params": params, "input_shape": list(clf.input_shape_),
                    "window_shape": list(clf.window_shape_),
                    "column_channels": None if getattr(clf, "column_channels_", None) is None
                    else clf.column_channels_.tolist(),  # None: fitted before the map was kept
                    "binding": None if clf.binding_ is None else list(clf.binding_),
                    "n_classes": len(clf.classes_), "state_dict": clf.network_.state_dict(),
                    "member_heads": list(clf.member_heads_), "choice": choice,
                    "member_columns": None if columns is None else [list(c) for c in columns],
                    "member_encoder_params": member_params,
                    "history": clf.history_, "best_epoch": clf.best_epoch_,
                    "stage_histories": clf.stage_histories_,
                    "final_epochs": clf.final_epochs_}, tmp)
    return path


def load_classifier(cls, path):
    """Rebuild a fitted ``cls`` written by :func:`save_classifier` (identical predictions)."""
    blob = read_checkpoint(path)
    found = blob.get("format") if isinstance(blob, dict) else type(blob).__name__
    if found not in READS:
        raise CheckpointError(f"{path}: format {found!r}, not {WHAT} (this ctxnet reads "
                              f"{', '.join(READS)})")
    try:
        return rebuild(cls, blob)
    except KeyError as exc:
        raise CheckpointError(f"{path}: damaged {FORMAT} file, key {exc.args[0]!r} missing; "
                              "save the classifier again") from None
    except (RuntimeError, TypeError, ValueError) as exc:  # weights that do not fit
        raise CheckpointError(f"{path}: damaged {FORMAT} file ({brief(exc)}); save the "
                              "classifier again") from None


def encoder_state(path) -> dict:
    """Encoder weights from ``path``: an encoder ``state_dict`` or a CtxNetClassifier file."""
    what = "an encoder state_dict (torch.save) or " + WHAT
    blob = read_checkpoint(path, what)
    if isinstance(blob, dict) and blob.get("format") in READS:
        prefix = "encoder."
        return {k[len(prefix):]: v for k, v in blob["state_dict"].items()
                if k.startswith(prefix)}
    if not isinstance(blob, dict) or not all(isinstance(v, torch.Tensor) for v in blob.values()):
        raise CheckpointError(f"{path}: not a state_dict of tensors; expected {what}")
    return blob


def load_encoder_weights(encoder, state, name: str, shrink: float = 1.0,
                         perturb: float = 0.0) -> None:
    """Load ``state`` (a ``state_dict`` or a path, see :func:`encoder_state`) into ``encoder``.

    ``shrink`` and ``perturb``: shrink-and-perturb (Ash & Adams 2020), every parameter
    ``shrink`` x the loaded value + ``perturb`` x the value ``encoder`` held before (its
    fresh initialisation); buffers (a BatchNorm's statistics) are loaded as they are.
    """
    source = state if isinstance(state, (str, Path)) else None
    warm_start = shrink != 1 or perturb != 0
    fresh = ({key: value.detach().clone() for key, value in encoder.named_parameters()}
             if warm_start else None)  # the initialisation, before the load replaces it
    try:
        encoder.load_state_dict(encoder_state(source) if source is not None else state)
    except RuntimeError as exc:  # another encoder or shape: name the file and the encoder
        raise CheckpointError(f"pretrained_encoder={source or '<state_dict>'}: does not fit "
                              f"encoder {name!r} ({brief(exc)})") from None
    if warm_start:
        with torch.no_grad():
            for key, value in encoder.named_parameters():
                value.mul_(shrink).add_(fresh[key], alpha=perturb)


def rebuild(cls, blob):
    """The classifier of a loaded :data:`FORMAT` ``blob``."""
    params = dict(blob["params"])
    params["features"] = features_from_spec(params.get("features"))
    params["encoder"], params["encoder_params"] = encoder_from_dict(params["encoder"])
    params["optimizer"] = TrainSettings().optimizer
    clf = cls(**params)
    n_classes = blob["n_classes"]
    clf.structure_ = None if clf.structure is None else as_structure(clf.structure)
    clf.classes_ = np.arange(n_classes)
    clf._bind(clf.structure_, blob["binding"])
    masks = box_masks([range(n_classes)] if clf.bound_ is None else clf.bound_.box_classes,
                      n_classes)
    clf.input_shape_ = tuple(blob["input_shape"])
    clf.window_shape_ = tuple(blob.get("window_shape", blob["input_shape"]))
    clf.n_features_in_ = int(np.prod(clf.window_shape_))
    clf.features_ = None
    if clf.features is not None:  # extractors learn only the window shape
        clf.features_ = clone(clf.features).fit(np.zeros((1, *clf.window_shape_)))
    clf.member_heads_ = list(blob["member_heads"])
    columns = blob.get("member_columns")
    clf.member_columns_ = None if columns is None else [tuple(c) for c in columns]
    clf.member_encoder_params_ = blob.get("member_encoder_params")
    channels = blob.get("column_channels")  # channelwise's map of the input columns
    clf.column_channels_ = None if channels is None else np.asarray(channels, dtype=bool)
    clf.network_ = build_network(clf.encoder, clf.encoder_params, clf.input_shape_,
                                  clf.member_heads_, masks, clf.member_columns_,
                                  clf.member_encoder_params_, clf.window_shape_,
                                  clf.column_channels_)
    clf.network_.load_state_dict(blob["state_dict"])
    clf.network_.eval()
    choice = blob["choice"]
    clf.choice_ = None if choice is None else BindingChoice(
        tuple(choice["binding"]), choice["score"], choice["n_evaluations"],
        choice["method"], choice["n_fits"])
    clf.history_, clf.best_epoch_ = blob["history"], blob["best_epoch"]
    clf.stage_histories_ = blob.get("stage_histories", {"final": clf.history_})
    clf.final_epochs_ = blob.get("final_epochs")
    clf.reset()
    return clf

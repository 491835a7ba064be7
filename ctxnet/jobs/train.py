"""The job of ``train.py``: per subject split, fit, score with the protocol, save.

Every model goes through the protocol's own factories (:func:`ctxnet_recognizer` for
networks, :func:`~ctxnet.jobs.factory.sklearn_recognizer` for the classical ones), so
``train.py`` trains exactly what ``evaluate.py`` compares. The held-out split is scored
like an outer fold: the movement sequences of the structure, ``n_repeats`` draws per
sequence, SqCov and ZO (Plain on the class sequences of RCtx's binding).
"""

from __future__ import annotations

import json
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import joblib
import numpy as np
import pandas as pd

from ctxnet.boxes import BoxStructure
from ctxnet.checks import is_real
from ctxnet.criteria import SequenceDraws, movement_sequences
from ctxnet.data import atomic_path, atomic_write, natural_key, stratified_split
from ctxnet.jobs.evaluate import (
    check_dense_windows,
    unused_network_settings,
    warn_overlapping_windows,
)
from ctxnet.jobs.factory import (
    check_network_methods,
    ctxnet_recognizer,
    network_params,
    protocol_config,
    recorded_settings,
    sklearn_recognizer,
)
from ctxnet.jobs.pretraining import (
    check_pretrainable,
    input_kinds,
    pretrain_network,
    pretrain_settings,
    pretraining_pool,
)
from ctxnet.protocol import (
    check_classes,
    check_method,
    choice_columns,
    fit_params,
    score_recognizer,
    subject_inputs,
)
from ctxnet.protocol.cells import subject_rctx_binding
from ctxnet.protocol.store import OutDirLock, guard_run_record
from ctxnet.recognizers import PlainRecognizer

MIN_TEST_WINDOWS = 5  # fewer held-out windows of a class: a warning (scores rest on few)


@dataclass
class ModelSpec:
    """Which model ``train.py`` trains.

    Attributes
    ----------
    name : str
        ``ctxnet`` (or another network name) or a classical base classifier (``svl``...).
    network : dict or None
        CtxNetClassifier parameters for a network; ``None`` for a classical model.
    pretrain : dict or None
        LOSO pretraining settings (CtxNetClassifier parameters overriding ``network``
        for the pretraining run); ``None``: no pretraining.
    """

    name: str
    network: dict | None = None
    pretrain: dict | None = field(default=None)


def held_out_scores(structure, recognizer, method, rctx_binding, X_test, y_test, n_repeats,
                    seed) -> dict:
    """SqCov, ZO and per-box window accuracy of a fitted recognizer on a held-out split."""
    draws = SequenceDraws(movement_sequences(structure), n_repeats, seed=[seed, 0])
    zo, sqcov, _, preds = score_recognizer(structure, recognizer, method, rctx_binding, draws,
                                           X_test, y_test)
    if method == "plain":
        return {"sqcov": sqcov, "zo": zo, "box_accuracy": float(np.mean(preds == y_test))}
    # Accuracy over (object, box) pairs whose box holds the object's class.
    hits = total = 0
    for b, classes in enumerate(recognizer.bound_.box_classes):
        inside = np.isin(y_test, classes)
        hits += int((preds[b][inside] == y_test[inside]).sum())
        total += int(inside.sum())
    return {"sqcov": sqcov, "zo": zo, "box_accuracy": hits / max(total, 1)}


def train_subject(structure, inputs: dict, y, subject: str, spec: ModelSpec, method: str,
                  protocol, out_dir, test_fraction: float = 0.2, pool=None,
                  groups=None, class_names=None, tag: str = "") -> dict:
    """Train and score one subject; write its artefacts to ``<out_dir>/<subject>/``.

    Parameters
    ----------
    inputs : dict
        ``{"features": (n, F), "windows": (n, T, C), "positions": (n, 2)}`` of the subject
        (:func:`ctxnet.protocol.subject_inputs`).
    pool : tuple or None
        ``(inputs, y, subjects)`` of all subjects of the dataset, for LOSO pretraining.
    groups : array-like or None
        Each window's repetition; used with ``protocol.cv=repetitions``.
    class_names : list of str or None
        For messages (a class missing from the held-out part is named).
    tag : str
        Put before every printed line (a sweep's job number, so parallel jobs' lines are
        told apart).
    """
    folder = Path(out_dir) / str(subject)
    folder.mkdir(parents=True, exist_ok=True)
    y = np.asarray(y)
    # Repetition-wise (protocol.cv=repetitions): whole repetitions are held out, and every
    # split inside the fit keeps repetitions together too.
    groups = None if protocol.cv == "windows" or groups is None else np.asarray(groups)
    train, test = stratified_split(y, test_fraction, protocol.seed, groups)
    if not len(test):
        raise ValueError(f"subject {subject}: test_fraction={test_fraction} holds nothing out "
                         "(too few windows or repetitions); raise it or select more data")
    absent = sorted(set(range(structure.n_classes)) - set(np.asarray(y[test]).tolist()))
    if absent:  # the sequences need every class: the scores would fail or lie
        names = [class_names[c] if class_names else str(c) for c in absent]
        raise ValueError(f"subject {subject}: the held-out part has no window of class "
                         f"{', '.join(repr(n) for n in names)} (repetition-wise splits hold "
                         "out whole repetitions); give the subject that class in every "
                         "repetition, or raise test_fraction")
    classes, counts = np.unique(y[test], return_counts=True)
    if counts.min() < MIN_TEST_WINDOWS:
        few = classes[counts.argmin()]
        warnings.warn(f"subject {subject}: test_fraction={test_fraction} leaves "
                      f"{counts.min()} held-out window(s) of class "
                      f"{class_names[few] if class_names else few!r}; "
                      "its SqCov and ZO rest on very few sequences", stacklevel=2)
    rctx_binding = subject_rctx_binding(structure, protocol.seed, subject)
    start = time.perf_counter()
    if spec.network is None:
        recognizer = sklearn_recognizer(spec.name, method, structure, protocol, rctx_binding)
        kind = "features"
    else:
        recognizer = ctxnet_recognizer(method, structure, protocol, rctx_binding, **spec.network)
        # One line per training stage, each naming the subject (no Lightning bars).
        recognizer.set_params(log_dir=str(folder / "logs"), verbose=f"{tag}{subject}")
        kind = recognizer.input_kind
        if spec.pretrain is not None:
            pre = pretrain_network(pool, subject, spec.network, spec.pretrain, protocol.seed,
                                   tag, log_dir=str(folder / "logs" / "pretrain"),
                                   verbose=f"{tag}{subject} pretraining")
            recognizer.set_params(pretrained_encoder=pre.encoder_state)
    print(f"{tag}{subject}: training {spec.name} ({method}) on {len(train)} windows",
          flush=True)
    X = inputs[kind]
    recognizer.fit(X[train], y[train], **fit_params(recognizer, inputs, train, groups))
    fit_seconds = time.perf_counter() - start
    scores = held_out_scores(structure, recognizer, method, rctx_binding, X[test], y[test],
                             protocol.n_repeats, protocol.seed)
    binding = getattr(recognizer, "binding_", None) if method != "plain" else rctx_binding
    row = {"subject": str(subject), "model": spec.name, "method": method,
           "encoder": recognizer.encoder_name if spec.network is not None else "",
           "pretrain": "loso" if spec.pretrain is not None else "none",
           **scores, "binding": "-".join(str(c) for c in binding),
           **choice_columns(recognizer),
           "n_train": int(len(train)), "n_test": int(len(test)), "fit_seconds": fit_seconds}
    if spec.network is not None:
        from ctxnet.models import plot_curve

        recognizer.set_params(pretrained_encoder=None)  # its weights are in the network now
        recognizer.save(folder / "model.ckpt")
        stages = dict(recognizer.stage_histories_)
        if spec.pretrain is not None:
            stages = {"pretrain": pre.classifier.history_, **stages}
        plot_curve(stages, folder / "curve.png",
                   f"{spec.name} ({recognizer.encoder_name}), subject {subject}",
                   recognizer.best_epoch_)
        row["best_epoch"] = recognizer.best_epoch_
    else:
        with atomic_path(folder / "model.joblib") as tmp:
            joblib.dump(recognizer, tmp)
    atomic_write(folder / "metrics.json", json.dumps(row, indent=2))
    atomic_write(folder / "metrics.csv", pd.DataFrame([row]).to_csv(index=False))
    return row


def train_subjects(source, structure, extractor, spec: ModelSpec, method: str, protocol,
                   out_dir, test_fraction: float = 0.2, pool_source=None,
                   tag: str = "", guard=None) -> pd.DataFrame:
    """:func:`train_subject` for every selected subject; writes ``<out_dir>/metrics.csv``
    with every subject trained in ``out_dir`` (its run record guarantees one setting):
    this run's, and those of earlier runs or parallel sweep jobs into it. Returns this
    run's rows.

    ``pool_source`` (all subjects of the dataset) is read only for LOSO pretraining;
    ``tag`` starts every printed line; ``guard`` (e.g. the out_dir's run record) is called
    once the windows are read and checked, before anything is written.
    """
    windows = source.windows()
    check_classes(windows, structure)
    if guard is not None:
        guard()
    pool = None
    if spec.pretrain is not None:
        pool = pretraining_pool((pool_source or source).windows(), extractor,
                                input_kinds([spec.network]))
    rows = []
    for subject in windows.subjects:
        part = windows.for_subject(subject)
        inputs = subject_inputs(extractor, part.X, part.positions())
        row = train_subject(structure, inputs, part.y, subject, spec, method, protocol,
                            out_dir, test_fraction, pool, groups=part.repetition,
                            class_names=part.class_names, tag=tag)
        print(f"{tag}{subject}: SqCov {row['sqcov']:.3f}  ZO {row['zo']:.3f}  "
              f"({row['fit_seconds']:.1f} s)", flush=True)
        rows.append(row)
    frame = pd.DataFrame(rows)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    trained = sorted(out.glob("*/metrics.json"), key=lambda p: natural_key(p.parent.name))
    every = pd.DataFrame([json.loads(p.read_text()) for p in trained]) if trained else frame
    atomic_write(out / "metrics.csv", every.to_csv(index=False))
    return frame


def model_spec(cfg, choice: str = "ctxnet") -> ModelSpec:
    """Classical model or network (with its encoder, trainer and pretraining settings).

    ``choice`` is the ``model`` group's option name (``ctxnet``, ``svl``...).
    """
    from hydra.utils import get_class

    if issubclass(get_class(cfg.model._target_), PlainRecognizer):
        if pretrain_settings(cfg.pretrain) is not None:
            raise ValueError(f"pretrain=loso pretrains a network's encoder; model={choice} "
                             "has none: use pretrain=none")
        extra = sorted(set(cfg.model) - {"_target_", "base_estimator"})
        if extra:  # +model.inner_folds=7 was accepted and read by nothing
            raise ValueError(f"model.{extra[0]} is not a setting of model={choice} (a "
                             "scikit-learn recognizer: the protocol group sets its fits, e.g. "
                             "protocol.inner_folds); drop it")
        unused = unused_network_settings()
        if unused:
            print(f"note: model={choice} is no network, so these change nothing: "
                  f"{', '.join(unused)}", flush=True)
        return ModelSpec(cfg.model.base_estimator)
    return ModelSpec(choice, network_params(cfg.model, cfg.encoder, cfg.trainer),
                     pretrain_settings(cfg.pretrain))


RECORDED = ("data", "structure", "features", "model", "encoder", "trainer", "pretrain",
            "protocol", "method", "seed", "test_fraction")


def guard_out_dir(cfg, out_dir, alone: bool = True) -> None:
    """Refuse an ``out_dir`` that holds a training of other settings; record these.

    ``<out_dir>/run.json`` holds the ctxnet version and every setting in :data:`RECORDED`
    (the subjects apart: each has its own folder), as ``evaluate.py``'s does, so a second
    training with other settings cannot overwrite part of the first one's subjects; nor can
    one started at the same time (``alone``: no other run holds the folder,
    :class:`ctxnet.protocol.store.OutDirLock`).
    """
    out = Path(out_dir)
    run_file = out / "run.json"
    if (out / "metrics.csv").exists() and not run_file.exists():
        raise ValueError(f"{out}: holds a metrics.csv but no run.json (a training of "
                         "unknown settings); choose another out_dir or delete it")
    guard_run_record(run_file, {"job": "train", **recorded_settings(cfg, RECORDED)},
                     empty=alone and not any(out.glob("*/metrics.json")))


def run_training(cfg, out_dir, model_choice: str = "ctxnet", tag: str = "") -> pd.DataFrame:
    """The job of ``train.py``: every selected subject of ``cfg``; returns the metrics.

    ``tag`` starts every printed line (``train.py`` gives a sweep's job number).
    """
    from hydra.utils import instantiate

    check_method(cfg.method)  # before any data is read
    fraction = cfg.test_fraction
    if not is_real(fraction) or not 0 < fraction < 1:
        raise ValueError(f"test_fraction={fraction!r}: must be in (0, 1), the share "
                         "of every class held out")
    spec = model_spec(cfg, model_choice)
    if spec.network is not None:
        settings = check_network_methods({"model": spec.network}, [cfg.method], group="",
                                         pretraining=spec.pretrain is not None,
                                         cv=cfg.protocol.get("cv"))["model"]
        if spec.pretrain is not None:
            check_pretrainable({"model": spec.network}, group="", candidates_too=False,
                               pretrain=spec.pretrain)
        check_dense_windows(cfg.data, {"model": spec.network}, group="")
        if settings.max_epochs < 1:  # the estimator allows it (a pretrained encoder as is)
            raise ValueError(f"trainer.max_epochs={settings.max_epochs}: must be >= 1, "
                             "train.py would save an untrained network")
    structure = BoxStructure.from_dict(cfg.structure)  # a bad one named before any folder
    protocol = protocol_config(cfg.protocol)
    source = instantiate(cfg.data)
    source.check_validation(protocol.cv)  # before any file is read
    warn_overlapping_windows(cfg.data, protocol.cv)
    # LOSO pretraining reads every subject of the dataset, whatever `subjects` selects.
    pool_source = instantiate(cfg.data, subjects=None) if spec.pretrain is not None else None
    extractor = instantiate(cfg.features)
    # The run record is written once every setting and the windows have been checked: a
    # refused run leaves no run.json behind to block its corrected rerun.
    with OutDirLock(out_dir) as lock:
        return train_subjects(source, structure, extractor, spec, cfg.method, protocol,
                              out_dir, cfg.test_fraction, pool_source, tag,
                              guard=lambda: lock.guard(
                                  lambda alone: guard_out_dir(cfg, out_dir, alone)))

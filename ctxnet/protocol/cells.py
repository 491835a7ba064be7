"""The paper's comparison for one subject: outer CV x base classifier x method.

Outer cross-validation: the paper's stratified 10-fold over windows (seeded), or one fold
per repetition (``cv=repetitions``, every inner split grouped the same way). In each fold
every method is scored on the same draws of test objects (common random numbers, see
:mod:`ctxnet.criteria.scoring`): Plain on the class sequences of RCtx's binding, as in the
paper. RCtx draws its feasible binding per subject from ``(seed, subject)``, so all folds
and base classifiers of a subject share it. One result row per (classifier, method, fold)
*cell*.

With ``reuse=True`` (the default) a fold's box classifiers are fitted once per class set
and shared by Plain, RCtx and OCtx, and the scaler/selector fits are shared by all base
classifiers; ``reuse=False`` refits for every binding. Both give identical rows.
"""

from __future__ import annotations

import time
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from joblib import Parallel, delayed
from threadpoolctl import threadpool_limits

from ctxnet.criteria import SequenceDraws, movement_sequences, score_binding, score_plain
from ctxnet.data import check_disjoint, kfold_splits, repetition_folds
from ctxnet.protocol.config import ProtocolConfig
from ctxnet.recognizers import ClassifierBank, PlainRecognizer, PrefixCache


def check_classes(windows, structure) -> None:
    """Clear error when the dataset's classes do not match the structure's, or a subject
    lacks a class (the movement sequences need every class of every subject)."""
    if len(windows.class_names) != structure.n_classes:
        raise ValueError(
            f"data and structure disagree: dataset {windows.dataset!r} has "
            f"{len(windows.class_names)} classes {windows.class_names}, structure "
            f"{structure.name!r} has {structure.n_classes}; select classes with data.classes=[...]"
        )
    names, expected = list(windows.class_names), list(structure.class_names)
    if set(names) == set(expected) and names != expected:  # the boxes would bind other classes
        raise ValueError(f"dataset {windows.dataset!r} has the classes of structure "
                         f"{structure.name!r} in another order, {names} against {expected}; "
                         "give data.classes=[...] in the structure's order")
    missing = windows.missing_classes()
    if missing:  # every movement sequence needs every class: the scores would fail or lie
        shown = "; ".join(f"subject {s} has no window of class "
                          f"{', '.join(repr(n) for n in names)}" for s, names in missing.items())
        raise ValueError(f"dataset {windows.dataset!r}: {shown}; the protocol needs every "
                         "class of every subject: leave such subjects out (subjects=[...]) or "
                         "select the classes they have (data.classes=[...])")


def subject_inputs(extractor, X: np.ndarray, positions=None) -> dict[str, np.ndarray]:
    """What the cells of one subject read, by ``input_kind``: features and raw windows.

    The feature extractor is fitted on the subject's own windows, as in the paper.
    ``positions`` (:meth:`ctxnet.data.Windows.positions`: recording and first sample of
    every window) go to recognizers that cut dense training windows (:func:`fit_params`).
    """
    inputs = {"features": extractor.fit_transform(X), "windows": X}
    if positions is not None:
        inputs["positions"] = np.asarray(positions)
    return inputs


def choice_columns(recognizer) -> dict:
    """What a fitted recognizer chose, as result columns: ``n_evaluations`` (OCtx's search;
    0 without one), ``inputs`` (the candidate feature set a CtxNet chose; "" without) and
    ``inner_sqcov`` (the mean inner-validation SqCov of OCtx's binding, the estimate the
    choice rests on, beside the outer fold's; None without a search) and ``input_scores``
    (every entered candidate's, ``"dwt_td=0.991234;td=0.993210"``, a stopped one's the score
    it could not beat; "" without candidates; with ``ensemble_inputs`` the joint ensemble's
    too, ``"td+dwt_td=..."``, and ``inputs`` names all its candidates when they joined) and
    ``input_criterion`` (what ranked the candidates: ``"sqcov"``, or ``"nll"``, whose scores
    are negative log-losses; "" without candidates)."""
    choice = getattr(recognizer, "choice_", None)
    inputs = getattr(recognizer, "input_choice_", None)
    return {"n_evaluations": choice.n_evaluations if choice is not None else 0,
            "inputs": "" if inputs is None else "+".join(
                inputs.joint if inputs.joined else (inputs.name,)),
            "inner_sqcov": float(choice.score) if choice is not None else None,
            "input_scores": "" if inputs is None else ";".join(
                f"{name}={score:.6f}" for name, score in joint_scores(inputs)),
            "input_criterion": getattr(recognizer, "input_criterion_", None) or ""}


def joint_scores(inputs):
    """Every candidate's score, then the joint ensemble's (``"td+dwt_td"``) if scored."""
    yield from inputs.scores.items()
    if inputs.joint_score is not None:
        yield "+".join(inputs.joint), inputs.joint_score


def fit_params(recognizer, X, index, groups=None) -> dict:
    """Keyword arguments of ``recognizer.fit`` for the objects ``index`` besides ``X, y``.

    ``groups`` (repetitions) where given; ``positions`` for a recognizer whose
    ``uses_positions`` is true (dense windows), from ``X["positions"]``, after checking
    that none of the subject's windows overlap (with overlapping windows a dense window
    cut between two training windows could copy the test window they overlap).
    """
    params = {} if groups is None else {"groups": np.asarray(groups)[index]}
    if getattr(recognizer, "uses_positions", False):
        if not isinstance(X, dict) or "positions" not in X:
            raise ValueError(f"{type(recognizer).__name__} cuts dense training windows and "
                             "needs the windows' positions, which this data has not given")
        check_disjoint(X["positions"], X["windows"].shape[1])  # all, the test part's too
        params["positions"] = X["positions"][index]
    return params


def outer_folds(y: np.ndarray, cfg: ProtocolConfig,
                groups=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """The outer folds of ``cfg.cv`` (error when a class is too small for them).

    ``windows`` (the paper's): ``n_folds`` seeded stratified folds of the windows.
    ``repetitions``: one fold per repetition in ``groups`` (each window's repetition), all
    its windows of every class and force level in the test part; ``n_folds`` is unused.
    """
    if cfg.cv == "repetitions":
        if groups is None:
            raise ValueError("protocol.cv=repetitions needs each window's repetition "
                             "(the source's trial); none was given")
        folds = repetition_folds(groups, y)
        if cfg.inner_folds >= 2:  # OCtx's inner folds, as its fits cut them, must be scorable
            for k, (train, _) in enumerate(folds):
                kfold_splits(y[train], cfg.inner_folds, cfg.seed,
                             f"repetition-wise inner cross-validation of outer fold {k + 1}",
                             np.asarray(groups)[train])
        return folds
    return kfold_splits(y, cfg.n_folds, cfg.seed, "outer cross-validation")


def subject_rctx_binding(structure, seed: int, subject) -> tuple[int, ...]:
    """RCtx's random binding of one subject: drawn from ``(seed, subject)``.

    The same for every fold and base classifier of the subject, different between
    subjects, so the RCtx result does not rest on a single draw.

    Examples
    --------
    >>> from ctxnet.boxes import BoxStructure
    >>> from ctxnet.conf import CONF_DIR
    >>> s = BoxStructure.from_yaml(CONF_DIR / "structure" / "signalset3.yaml")
    >>> subject_rctx_binding(s, 0, "S1") == subject_rctx_binding(s, 0, "S1")
    True
    """
    key = zlib.crc32(str(subject).encode())  # stable across runs (unlike hash())
    return tuple(int(c) for c in structure.sample_bindings(1, seed=[int(seed), key])[0])


def run_fold(structure, X, y, train, test, fold: int, cells: list[tuple[str, str]],
             cfg: ProtocolConfig, make_recognizer: Callable, rctx_binding,
             groups=None) -> list[dict]:
    """Score the requested (classifier, method) cells of one outer fold.

    ``groups`` (each window's repetition; with ``cv=repetitions``) makes every inner split
    of the fits repetition-wise. Runs with one BLAS/OpenMP thread: the models are small,
    so thread start-up costs more than it saves (1-NN prediction is about 8x faster), and
    folds run in parallel instead.
    """
    with threadpool_limits(limits=1):
        return _run_fold(structure, X, y, train, test, fold, cells, cfg, make_recognizer,
                         rctx_binding, groups)


def _run_fold(structure, X, y, train, test, fold, cells, cfg, make_recognizer, rctx_binding,
              groups) -> list[dict]:
    sequences = movement_sequences(structure)
    draws = SequenceDraws(sequences, cfg.n_repeats, seed=[cfg.seed, fold])
    y_train, y_test = y[train], y[test]
    cache = PrefixCache()
    banks: dict[str, ClassifierBank] = {}
    rows = []
    for classifier, method in cells:
        start = time.perf_counter()
        recognizer = make_recognizer(classifier, method, structure, cfg, rctx_binding)
        fit_groups = fit_params(recognizer, X, train, groups)
        # Inputs by kind: features for the classical models, raw windows for networks.
        inputs = X[getattr(recognizer, "input_kind", "features")] if isinstance(X, dict) else X
        X_train, X_test = inputs[train], inputs[test]
        if isinstance(recognizer, PlainRecognizer) and cfg.reuse:
            # Plain, RCtx and OCtx of one classifier share the fold's box classifiers.
            if classifier not in banks:
                banks[classifier] = ClassifierBank(
                    recognizer.base_estimator, X_train, y_train, prefix_cache=cache,
                    **recognizer.pipeline_params())
            recognizer.fit(X_train, y_train, bank=banks[classifier], prefix_cache=cache,
                           **fit_groups)
        else:
            recognizer.fit(X_train, y_train, **fit_groups)
        fit_seconds = time.perf_counter() - start
        zo, sqcov, binding, _ = score_recognizer(structure, recognizer, method, rctx_binding,
                                                 draws, X_test, y_test)
        rows.append({
            "classifier": classifier, "method": method, "fold": fold,
            "sqcov": sqcov, "zo": zo, "seed": cfg.seed,
            "binding": "-".join(str(c) for c in binding),
            "fit_seconds": fit_seconds, **choice_columns(recognizer),
        })
    return rows


def score_recognizer(structure, recognizer, method: str, rctx_binding, draws: SequenceDraws,
                     X_test, y_test):
    """ZO, SqCov, binding and predictions of a fitted recognizer on one test part.

    Plain is scored on the class sequences of RCtx's binding (as in the paper) from its
    predictions; RCtx and OCtx by lookup of their box predictions (a dict box -> array).

    Returns
    -------
    zo, sqcov : float
    binding : tuple of int
    predictions : ndarray (plain) or dict of ndarray (box predictions)
    """
    if method == "plain":
        preds = recognizer.predict(X_test)
        zo, sqcov = score_plain(structure, rctx_binding, draws, y_test, preds)
        return zo, sqcov, tuple(rctx_binding), preds
    boxes = recognizer.box_predictions(X_test)
    zo, sqcov = score_binding(structure, recognizer.binding_, draws, y_test, boxes.__getitem__)
    return zo, sqcov, tuple(recognizer.binding_), boxes


@dataclass(frozen=True)
class SubjectCells:
    """One subject's share of a pooled run (:func:`evaluate_subjects`).

    The arguments of :func:`evaluate_subject` but the protocol settings, the worker count
    and the callback, which a pooled run shares.
    """

    structure: object
    X: object
    y: np.ndarray
    cells: list
    make_recognizer: Callable
    subject: object = ""
    groups: object = None


def evaluate_subjects(parts: Sequence[SubjectCells], cfg: ProtocolConfig, n_jobs: int = 1, *,
                      on_rows: Callable[[int, list[dict]], None] | None = None,
                      ) -> list[list[dict]]:
    """Run the cells of several subjects in one worker pool; the rows of each part.

    The outer folds of every part are jobs of the same pool, so that a worker that has
    finished one subject's last fold takes the next subject's first instead of idling
    until the slowest fold of the subject is done. A fold's rows do not depend on the
    pool (each fold is seeded by itself): the rows of each part are those of
    :func:`evaluate_subject`, in fold order. ``on_rows(i, rows)`` receives the rows of a
    fold of ``parts[i]`` as soon as the fold is done (in the order folds finish).
    """
    jobs, slots = [], []
    for i, part in enumerate(parts):
        try:
            folds = outer_folds(part.y, cfg, part.groups)
        except ValueError as err:
            raise ValueError(f"subject {part.subject}: {err}") from None
        rctx = subject_rctx_binding(part.structure, cfg.seed, part.subject)
        fit_groups = part.groups if cfg.cv == "repetitions" else None
        by_fold: dict[int, list[tuple[str, str]]] = {}
        for classifier, method, fold in part.cells:
            by_fold.setdefault(fold, []).append((classifier, method))
        for f, todo in sorted(by_fold.items()):
            jobs.append(delayed(numbered_fold)(len(slots), part.structure, part.X, part.y,
                                               *folds[f], f, todo, cfg, part.make_recognizer,
                                               rctx, fit_groups))
            slots.append(i)
    done: dict[int, list[dict]] = {}
    for job, fold_rows in Parallel(n_jobs=n_jobs, return_as="generator_unordered")(jobs):
        done[job] = fold_rows
        if on_rows is not None:
            on_rows(slots[job], fold_rows)
    rows: list[list[dict]] = [[] for _ in parts]
    for job in range(len(slots)):  # jobs were made part by part, in fold order
        rows[slots[job]] += done[job]
    return rows


def numbered_fold(job: int, *args) -> tuple[int, list[dict]]:
    """``(job, run_fold(*args))``: a pool's rows with the job they belong to."""
    return job, run_fold(*args)


def evaluate_subject(structure, X, y, cells: list[tuple[str, str, int]], cfg: ProtocolConfig,
                     make_recognizer: Callable, n_jobs: int = 1, *, subject="",
                     groups=None,
                     on_rows: Callable[[list[dict]], None] | None = None) -> list[dict]:
    """Run the requested (classifier, method, fold) cells of one subject.

    ``make_recognizer(classifier, method, structure, cfg, rctx_binding)`` gives the
    unfitted recognizer of a cell (e.g. :class:`ctxnet.jobs.RecognizerFactory`); it must
    be picklable for ``n_jobs > 1``. The recognizer must offer ``fit(X, y)`` and
    ``predict(X)``; for ``rctx``/``octx`` also ``binding_`` and ``box_predictions(X)``
    after fitting (``choice_.n_evaluations`` where it searched), and ``input_kind``
    (``"features"`` or ``"windows"``) says which input it takes.

    ``X`` is the feature matrix, or a dict of inputs by kind (``{"features": F,
    "windows": W}``) when some recognizer takes raw windows. ``subject`` seeds RCtx's
    binding (:func:`subject_rctx_binding`); ``groups`` holds each window's repetition
    (needed for ``cfg.cv == "repetitions"``).

    Folds run in parallel with ``n_jobs`` (results identical for any ``n_jobs``);
    ``on_rows`` receives each fold's rows as soon as the fold is done, so that a caller can
    persist finished cells before the next fold ends. Several subjects: :func:`evaluate_subjects`.
    """
    part = SubjectCells(structure, X, y, cells, make_recognizer, subject, groups)
    hook = None if on_rows is None else (lambda _, rows: on_rows(rows))
    return evaluate_subjects([part], cfg, n_jobs, on_rows=hook)[0]

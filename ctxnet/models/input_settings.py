"""The input settings of a CtxNet fit checked before any training: ``input_folds``,
``input_criterion`` and ``ensemble_inputs`` over the candidate input sets
(:mod:`ctxnet.models.inputs`), and :func:`checked_inputs`, which checks them all with the
candidates themselves and returns those the fit's validation enters."""

from __future__ import annotations

from collections.abc import Mapping

from sklearn.pipeline import FeatureUnion

from ctxnet.checks import is_integer
from ctxnet.models.inputs import (
    INNER,
    INPUT_CRITERIA,
    check_candidates,
    entered_candidates,
    fit_validation,
)
from ctxnet.models.settings import TrainSettings


def check_input_folds(input_folds, candidates, n_select: int) -> int | None:
    """``input_folds`` checked: None, or 1..``n_select`` (the selection folds) with candidates."""
    if input_folds is None:
        return None
    if candidates is None:
        raise ValueError(f"input_folds={input_folds!r} compares candidate feature sets, but "
                         "features is not a mapping of them: set input_folds=null")
    if not is_integer(input_folds) or not 1 <= input_folds <= n_select:
        raise ValueError(f"input_folds must be null or an integer from 1 to OCtx's {n_select} "
                         f"selection fold(s), not {input_folds!r}")
    return int(input_folds)


def check_input_criterion(input_criterion, features) -> str:
    """``input_criterion`` checked: one of :data:`INPUT_CRITERIA`; other than the default
    only with candidate feature sets (``features`` a mapping), which it ranks."""
    if input_criterion not in INPUT_CRITERIA:
        raise ValueError(f"input_criterion must be one of {list(INPUT_CRITERIA)}, "
                         f"not {input_criterion!r}")
    if input_criterion != INPUT_CRITERIA[0] and not isinstance(features, Mapping):
        raise ValueError(f"input_criterion={input_criterion!r} ranks candidate feature sets, "
                         "but features is not a mapping of them: set input_criterion=sqcov")
    return input_criterion


def check_ensemble_inputs(ensemble_inputs, candidates, input_folds=None,
                          reuse_selection: bool = True) -> None:
    """``ensemble_inputs`` checked: false, true or :data:`INNER`; not false only with
    candidates whose names can name the parts of the joint extractor (a
    :class:`sklearn.pipeline.FeatureUnion`), :data:`INNER` only with every selection fold
    compared (``input_folds=None``) and with ``reuse_selection`` (its score counts the
    winner's selection networks, which the final ensemble then holds)."""
    if not (isinstance(ensemble_inputs, bool) or ensemble_inputs == INNER):
        raise ValueError(f"ensemble_inputs must be true, false or {INNER!r}, "
                         f"not {ensemble_inputs!r}")
    partners = [name for name, c in (candidates or {}).items() if c.partner]
    if partners and ensemble_inputs == INNER:
        raise ValueError(f"features: partner(s) {partners} always join the ensemble, which "
                         f"ensemble_inputs={INNER!r} weighs: set ensemble_inputs to true or false")
    if ensemble_inputs is False and not partners:
        return
    if candidates is None:
        raise ValueError(f"ensemble_inputs={ensemble_inputs} joins the candidate input sets' "
                         "networks, but features is not a mapping of them: set "
                         "ensemble_inputs=false")
    if ensemble_inputs == INNER and input_folds is not None:
        raise ValueError(f"ensemble_inputs={INNER!r} scores the joint ensemble on every "
                         f"selection fold, which input_folds={input_folds} leaves untrained "
                         "for the losing candidates: set input_folds=null")
    if ensemble_inputs == INNER and not reuse_selection:
        raise ValueError(f"ensemble_inputs={INNER!r} scores the winner's selection networks "
                         "in the joint ensemble, which reuse_selection=false leaves out of "
                         "it: set reuse_selection=true or ensemble_inputs=true")
    reserved = set(FeatureUnion([]).get_params(deep=False))
    for name in candidates:
        if "__" in name or name in reserved:
            raise ValueError(f"features.{name}: with ensemble_inputs={ensemble_inputs} or a "
                             "partner a candidate name names a FeatureUnion part: no '__', none of "
                             f"{sorted(reserved)}")


def checked_inputs(estimator, settings: TrainSettings, n_select: int, groups):
    """A fit's input settings checked before training: its candidate ``features``
    (:func:`check_candidates`), ``input_folds`` and ``ensemble_inputs`` over all of them,
    then the candidates entered under the fit's validation (:func:`entered_candidates`).

    ``estimator`` is the :class:`ctxnet.models.CtxNetClassifier` (its parameters are read),
    ``settings`` its validated training settings, ``n_select`` OCtx's selection folds.

    Returns
    -------
    (dict of str to Candidate or None, int or None)
        The entered candidates and ``input_folds``.
    """
    candidates = check_candidates(estimator.features, estimator.binding, settings,
                                  encoder=estimator.encoder,
                                  pretrained_encoder=estimator.pretrained_encoder,
                                  validation=fit_validation(groups))
    input_folds = check_input_folds(estimator.input_folds, candidates, n_select)
    check_ensemble_inputs(estimator.ensemble_inputs, candidates, input_folds,
                          bool(estimator.reuse_selection))
    return entered_candidates(candidates, groups), input_folds

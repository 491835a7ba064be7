"""CtxNet's input feature set chosen by inner validation, as OCtx chooses the binding.

``CtxNetClassifier(features={"dwt_td": ..., "td": ...}, binding="optimised")`` runs OCtx's
selection (the selection trainings on the inner folds, then the binding search) once per
candidate feature set, each from the same random state, and keeps the candidate whose best
binding has the highest mean inner SqCov (ties: the first listed). The final networks are
trained on that set only, exactly as if it had been the only one given (the random state
after its selection is restored). Only the training part is split: no test object takes
part. Cost: the selection trainings times the number of candidates; with ``input_folds=k``
the candidates are compared on the first k selection folds only and the winner then trains
its other folds (its selection, and what follows, unchanged from a fit with it alone).
A later candidate stops training as soon as it cannot beat the best score so far any more
(:func:`ctxnet.models.octx.best_reachable`): the choice is the one the full comparison
makes, at fewer trainings (``InputChoice.stopped``).

A candidate may also change training settings: ``{"features": extractor, "mixup": 0.2}``
is the extractor trained with those settings (any :class:`ctxnet.models.settings.TrainSettings`
field but ``seed`` and ``log_dir``), its selection and, if it wins, its final networks. So a
regulariser that helps across recordings but blurs neighbouring windows is chosen where the
inner folds say it helps: they follow the outer validation (repetition-wise inner folds
under ``cv=repetitions``).

A candidate may start from its own encoder weights: ``{"features": extractor,
"pretrained_encoder": state_dict_or_path}`` (its width is the candidate's). The value
``"loso"`` asks the jobs to fill them in (``pretrain=loso`` in ``evaluate.py`` and
``benchmarks/ctxnet.py``: the encoder pretrained on the other subjects,
:mod:`ctxnet.jobs.pretraining`),
so that the inner validation chooses, fit by fit, whether the pretraining helps.

A candidate may change the encoder's architecture: ``{"features": extractor,
"encoder_params": {"hidden": []}}`` trains its networks with those keyword arguments over
the estimator's ``encoder_params`` (here no hidden layer: every box head is a linear model
of the standardised features, the linear SVM's kind of model beside the MLPs). And
``"prune": False`` trains all its selection folds even where it cannot win, so that
``ensemble_inputs="inner"`` weighs its networks in the joint ensemble (a pruned candidate
never joins it).

A candidate may be entered under one kind of validation only: ``"validation":
"repetitions"`` enters it where the fit's splits hold out whole repetitions (``groups``
given: OCtx's inner folds, and the early-stopping splits unless ``val_split`` makes them
splits of windows), ``"windows"`` where they are splits of windows, ``"any"`` (the
default) in both. Why: where neighbouring windows of one recording sit on both sides of
the inner folds, their SqCov cannot see what a regulariser such as mixup costs on the test
fold (docs/ctxnet-benchmark.md, "A margin for the mixup candidate"); without it the fit is
exactly the one of the other candidates alone (:func:`entered_candidates`).

What ranks the candidates (``input_criterion``, :data:`INPUT_CRITERIA`): ``"sqcov"`` (the
default) as above; ``"nll"`` the held-out windows' log-loss over every class set that can
decide them (:func:`ctxnet.models.octx.held_out_log_loss`; ``InputChoice.scores`` holds
its negative; the binding stays SqCov's, nothing stops early), smoother than the best of
hundreds of bindings over a few inner sequences; ``"auto"`` ``"nll"`` where an inner fold
trains on fewer than three whole repetitions, else ``"sqcov"`` (``input_criterion_``).

A candidate may need repetitions (``"min_repetitions": k``): it is entered only where every
OCtx inner fold of the fit trains on at least k whole repetitions
(:func:`ctxnet.models.octx.fewest_training_repetitions`; splits of windows: entered), so
that where an inner fold's SqCov rests on too few repetitions to tell the sets apart, the
fit is exactly that of the other candidates (:func:`with_enough_repetitions`).

A candidate may be a partner (``"partner": True``): never ranked nor chosen, it trains its
selection networks on every inner fold (before the others, from the same random state, so
their fits are unchanged) and they join every final ensemble, each reading its own
features, as ``ensemble_inputs`` joins the losers' (a linear model beside the MLPs).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, replace

import lightning as L

from ctxnet.checks import is_integer
from ctxnet.features import RawWindow
from ctxnet.models.encoders import check_encoder_params
from ctxnet.models.settings import SettingError, TrainSettings, read_setting
from ctxnet.models.training import rng_states, set_rng_states

#: Training settings a candidate may change (TrainSettings fields; the seed and the log
#: folder belong to the fit).
CANDIDATE_SETTINGS = tuple(f.name for f in fields(TrainSettings)
                           if f.name not in ("seed", "log_dir"))
#: ``pretrained_encoder`` of a candidate the jobs' LOSO pretraining fills in.
LOSO = "loso"
#: ``ensemble_inputs`` that lets OCtx's inner validation decide whether the other
#: candidates' selection networks join the winner's ensemble.
INNER = "inner"


#: What ranks candidate input sets: the best binding's inner SqCov, the held-out windows'
#: negative log-likelihood, or ``auto`` (:mod:`ctxnet.models.selection`: nll where an inner
#: fold trains on fewer than ``MIN_SPLIT_REPETITIONS`` repetitions).
INPUT_CRITERIA = ("sqcov", "nll", "auto")


#: Keys of a candidate mapping beside its training settings.
CANDIDATE_KEYS = ("features", "pretrained_encoder", "encoder_params", "prune", "validation",
                  "partner", "min_repetitions")
#: ``validation`` of a candidate: entered in every fit, only where the splits hold out whole
#: repetitions (``groups`` given), or only where they are splits of windows.
VALIDATIONS = ("any", "repetitions", "windows")


@dataclass(frozen=True)
class Candidate:
    """One candidate input set: its feature extractor, the training settings it changes,
    the encoder weights it starts from (None: the estimator's ``pretrained_encoder``), the
    encoder arguments it changes, whether it may stop once it cannot win, the
    validation it is entered under (one of :data:`VALIDATIONS`), whether it is a partner
    (its selection networks join every ensemble; never chosen) and the whole repetitions
    every inner fold must train on for it to be entered (None: any)."""

    extractor: object
    settings: dict = field(default_factory=dict)
    pretrained_encoder: object = None
    encoder_params: dict = field(default_factory=dict)
    prune: bool = True
    validation: str = "any"
    partner: bool = False
    min_repetitions: int | None = None


@dataclass
class InputChoice:
    """The chosen feature set and every candidate's inner-validation SqCov.

    Attributes
    ----------
    name : str
    scores : dict of str to float
        Mean inner SqCov of each candidate's best binding, in the order given; for a
        stopped candidate the score it had to beat (it could not exceed it). Under
        ``input_criterion="nll"`` the negative held-out log-loss (higher is better).
    stopped : tuple of str
        Candidates stopped before all their selection folds, as they could not win.
    joint : tuple of str
        ``ensemble_inputs`` or partners: the candidates whose selection networks form the
        joint ensemble, the winner first (``()``: none).
    joint_score : float or None
        ``ensemble_inputs="inner"``: the joint ensemble's mean inner SqCov (best binding).
    joined : bool
        Whether the others' networks joined the winner's final ensemble.
    """

    name: str
    scores: dict[str, float]
    stopped: tuple[str, ...] = ()
    joint: tuple[str, ...] = ()
    joint_score: float | None = None
    joined: bool = False


def feature_candidates(features) -> dict[str, Candidate] | None:
    """The :class:`Candidate` of each name, or ``None`` for one extractor (or none).

    A candidate is an extractor, or a mapping ``{"features": extractor, <setting>: value}``.
    """
    if not isinstance(features, Mapping):
        return None
    if not features:
        raise ValueError("features: an empty mapping; give one extractor, or a mapping of "
                         "names to extractors for OCtx to choose from")
    candidates = {name: _candidate(name, value) for name, value in features.items()}
    missing = [name for name, c in candidates.items() if c.extractor is None]
    if missing:
        raise ValueError(f"features: candidate(s) {missing} are null; every candidate must "
                         "be a feature extractor")
    return candidates


def check_window_last(features, encoder: str) -> None:
    """Refuse input sets an encoder reading the raw window beside the features (``hybrid``,
    named ``encoder``) cannot read: feature vectors as ``X`` (``features`` None), or an
    extractor (of any candidate) that is not a FeatureUnion ending with a ``RawWindow``."""
    if features is None:
        raise ValueError(f"model.encoder {encoder} reads the raw window beside the features: "
                         "give CtxNet raw windows and its extractor as model.features, "
                         "ctxnet.features.RawWindow last (e.g. model=ctxnet_hybrid)")
    candidates = feature_candidates(features) or {"": Candidate(features)}
    for name, candidate in candidates.items():
        parts = getattr(candidate.extractor, "transformer_list", None)  # a FeatureUnion's
        if not parts or not isinstance(parts[-1][1], RawWindow):
            where = f"features.{name}" if name else "features"
            raise ValueError(f"model.encoder {encoder} takes the last columns as the raw window, "
                             f"but model.{where} does not end with it: make it a FeatureUnion "
                             "of the features, then ctxnet.features.RawWindow "
                             "(conf/model/ctxnet_hybrid.yaml)")


def _candidate(name, value) -> Candidate:
    if not isinstance(value, Mapping):
        return Candidate(value)
    settings = {k: v for k, v in value.items() if k not in CANDIDATE_KEYS}
    unknown = sorted(set(settings) - set(CANDIDATE_SETTINGS))
    if "features" not in value or unknown:
        known = [*CANDIDATE_SETTINGS, *CANDIDATE_KEYS[1:]]
        raise ValueError(f"features.{name}: a candidate is an extractor or "
                         f"{{features: extractor, <setting>: value}}; "
                         + (f"unknown setting(s) {unknown}, known: {known}"
                            if unknown else "its features key is missing"))
    encoder_params = value.get("encoder_params") or {}
    if not isinstance(encoder_params, Mapping):
        raise ValueError(f"features.{name}.encoder_params must be a mapping of encoder "
                         f"arguments (e.g. {{hidden: []}}), not {encoder_params!r}")
    prune, partner = value.get("prune", True), value.get("partner", False)
    for key, flag in (("prune", prune), ("partner", partner)):
        if not isinstance(flag, bool):
            raise ValueError(f"features.{name}.{key} must be true or false, not {flag!r}")
    validation = value.get("validation", "any")
    if validation not in VALIDATIONS:
        raise ValueError(f"features.{name}.validation={validation!r}: must be one of "
                         f"{list(VALIDATIONS)}")
    least = value.get("min_repetitions")
    if least is not None and (not is_integer(least) or least < 1):
        raise ValueError(f"features.{name}.min_repetitions must be null or a whole number "
                         f">= 1 (of repetitions each inner fold trains on), not {least!r}")
    return Candidate(value["features"], settings, value.get("pretrained_encoder"),
                     dict(encoder_params), prune, validation, partner, least)


def fit_validation(groups) -> str:
    """The validation of a fit with ``groups``: ``"repetitions"``, or ``"windows"`` (None)."""
    return "windows" if groups is None else "repetitions"


def enters(candidate: Candidate, validation: str | None) -> bool:
    """Whether ``candidate`` is entered in the fits of a ``validation`` (``"windows"``: splits
    of windows, ``"repetitions"``: splits holding out whole repetitions; ``protocol.cv``;
    ``None``: not known, so it may be)."""
    return validation is None or candidate.validation in ("any", validation)


def entered_candidates(candidates: dict[str, Candidate] | None, groups) -> dict | None:
    """The candidates entered in a fit with ``groups`` (None: splits of windows), in order.

    Raises a ValueError naming the candidates if none is entered.
    """
    if candidates is None:
        return None
    kind = fit_validation(groups)
    entered = {name: c for name, c in candidates.items() if enters(c, kind)}
    if not entered:
        raise ValueError(f"features: no candidate is entered under {kind} validation (groups "
                         f"{'not ' if groups is None else ''}given): "
                         f"{ {n: c.validation for n, c in candidates.items()} }; give one "
                         "candidate validation: any")
    if all(c.partner for c in entered.values()):
        raise ValueError(f"features: only partner(s) {list(entered)} are entered under {kind} "
                         "validation, and a partner is never chosen: add a candidate that is "
                         "no partner")
    return entered


def with_enough_repetitions(candidates: dict[str, Candidate], fewest: int | None) -> dict:
    """The candidates whose ``min_repetitions`` a fit meets whose inner folds each train on
    at least ``fewest`` whole repetitions (None: splits of windows, all are), in order.

    Raises a ValueError naming them if no candidate but partners is left.
    """
    kept = {name: c for name, c in candidates.items()
            if fewest is None or c.min_repetitions is None or fewest >= c.min_repetitions}
    if all(c.partner for c in kept.values()):
        raise ValueError(f"features: an inner fold trains on only {fewest} repetition(s), "
                         "fewer than min_repetitions of every candidate that is no partner "
                         f"({ {n: c.min_repetitions for n, c in candidates.items()} }): give "
                         "one candidate min_repetitions: null")
    return kept


def warm_start_error(where: str, settings: TrainSettings) -> str:
    """Why shrink-and-perturb settings are refused where no encoder weights are loaded."""
    return (f"{where}: encoder_shrink={settings.encoder_shrink}, encoder_perturb="
            f"{settings.encoder_perturb} shrink and perturb pretrained encoder weights, and "
            "none are loaded: give pretrained_encoder (a candidate's may be loso, with "
            "pretrain=loso), or leave them at 1 and 0")


def check_candidates(features, binding, settings: TrainSettings,
                     pretraining: bool = False, encoder=None,
                     pretrained_encoder=None, validation: str | None = None) -> dict | None:
    """:func:`feature_candidates`, refused unless OCtx's selection runs to choose among them;
    each candidate's settings checked over the fit's ``settings`` (the error names it), its
    ``encoder_params`` against ``encoder`` (if given) and against the estimator's
    ``pretrained_encoder`` weights, which a changed encoder cannot take; shrink-and-perturb
    settings (the estimator's or a candidate's) where no encoder weights would be loaded.
    ``pretraining``: a job that fills in ``pretrained_encoder="loso"`` checks them; with the
    fit's ``validation`` (:func:`enters`), an unfilled ``"loso"`` is refused only in the
    candidates the fit enters (the jobs pretrain no other)."""
    candidates = feature_candidates(features)
    filled_in = pretraining and candidates is None  # the jobs give the estimator its weights
    if (settings.warm_start and pretrained_encoder is None and not filled_in
            and not any(c.pretrained_encoder is not None for c in (candidates or {}).values())):
        raise ValueError(warm_start_error("model", settings))
    if candidates is not None and binding != "optimised":
        raise ValueError(f"features: candidates {list(candidates)} are chosen by OCtx's inner "
                         f"validation, which needs binding='optimised' (got {binding!r}); "
                         "give one extractor for the other modes")
    for name, candidate in (candidates or {}).items():
        try:
            for key, value in candidate.settings.items():
                read_setting(key, value)  # its kind; the range below, with the value as given
            own = replace(settings, **candidate.settings)  # its settings, range-checked
        except SettingError as err:  # the candidate's own key, not the estimator's
            raise ValueError(f"features.{name}.{err.setting}={err.value!r}: must be "
                             f"{err.must}") from None
        except (TypeError, ValueError) as err:
            raise ValueError(f"features.{name}: {err}") from None
        if own.warm_start and candidate.pretrained_encoder is None and pretrained_encoder is None:
            raise ValueError(warm_start_error(f"features.{name}", own))
        if encoder is not None:
            check_encoder_params(encoder, candidate.encoder_params,
                                 f"features.{name}.encoder_params")
        if (candidate.encoder_params and candidate.pretrained_encoder is None
                and pretrained_encoder is not None):
            raise ValueError(f"features.{name}: its encoder_params {candidate.encoder_params} "
                             "change the encoder that the estimator's pretrained_encoder "
                             "weights are for: give the candidate its own pretrained_encoder")
        if is_loso(candidate) and candidate.encoder_params:
            raise ValueError(f"features.{name}: pretrained_encoder={LOSO!r} pretrains the "
                             "estimator's encoder, which its encoder_params "
                             f"{candidate.encoder_params} change: drop one of the two")
        if not pretraining and is_loso(candidate) and enters(candidate, validation):
            raise ValueError(f"features.{name}: pretrained_encoder={LOSO!r} is filled in by LOSO "
                             "pretraining (evaluate.py or benchmarks/ctxnet.py with "
                             "pretrain=loso); to fit the estimator directly give an encoder "
                             "state_dict or file")
    return candidates


def is_loso(candidate: Candidate) -> bool:
    """Whether the jobs' LOSO pretraining is to fill in the candidate's encoder weights."""
    return isinstance(candidate.pretrained_encoder, str) and candidate.pretrained_encoder == LOSO


def choose_inputs(candidates: dict, select: Callable, seed: int):
    """Run ``select(name, candidate, to_beat) -> (score, state)`` for every candidate; keep
    the best.

    ``to_beat`` is the best score so far (None for the first candidate); ``select`` may
    return None once it knows its candidate cannot exceed it (ties keep the earlier
    candidate). Each candidate starts from the random state ``seed`` gives; the winner's
    random state after its selection is restored, so what follows (the final training)
    runs as it would have with that candidate alone.

    Returns
    -------
    (InputChoice, state)
        ``state`` is the winner's (what ``select`` returned beside its score).
    """
    scores, states, stopped = {}, {}, []
    for name, candidate in candidates.items():
        L.seed_everything(seed, workers=True, verbose=False)  # as reproducible(seed) does
        to_beat = max((scores[n] for n in states), default=None)
        result = select(name, candidate, to_beat)
        if result is None:
            scores[name] = to_beat
            stopped.append(name)
            continue
        scores[name], states[name] = float(result[0]), (result[1], rng_states())
    order = list(scores)
    best = max(states, key=lambda name: (scores[name], -order.index(name)))
    state, rng = states[best]
    set_rng_states(rng)
    return InputChoice(best, scores, tuple(stopped)), state

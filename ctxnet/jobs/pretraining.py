"""LOSO pretraining in the jobs: the pool of every subject, and each target's networks.

``train.py`` and ``evaluate.py`` (and ``benchmarks/ctxnet.py``) share it: with
``pretrain=loso`` (``conf/pretrain/loso.yaml``) every network's encoder is pretrained, for
each target subject, on the windows of every *other* subject of the dataset (whatever
``subjects`` selects) by :func:`ctxnet.models.loso_pretrain`, and every network the target's
cells or training build starts from it; a network with candidate input sets (evaluate.py
and the benchmark only) gets one for each candidate marked ``pretrained_encoder: loso``,
the others start from random weights. The pretraining depends on the target alone, not
on its folds, so it runs once per subject, in the main process, before the subject's cells
go to the worker pool; a target's own windows, least of all a test fold, are never seen by it.
"""

from __future__ import annotations

import numpy as np

from ctxnet.jobs.factory import RecognizerFactory
from ctxnet.protocol import subject_inputs


def pretrain_settings(node) -> dict | None:
    """The ``pretrain`` group as settings: ``None`` for ``name: none``, else the
    CtxNetClassifier parameters the pretraining run overrides (``name`` removed)."""
    from omegaconf import OmegaConf

    settings = dict(OmegaConf.to_container(node, resolve=True)) if node is not None else {}
    kind = settings.pop("name", "none")
    if kind not in ("none", "loso"):
        raise ValueError(f"pretrain={kind!r} is unknown; choose pretrain=none or pretrain=loso")
    return settings if kind == "loso" else None


def check_pretrainable(networks: dict[str, dict], group: str = "networks.",
                       candidates_too: bool = True, cv: str | None = None,
                       pretrain: dict | None = None) -> None:
    """Refuse LOSO pretraining for a network with candidate feature sets none of which asks
    for it (``pretrained_encoder: loso``): the candidates' inputs differ in width, so each
    pretrained one names itself; with the run's ``cv`` (``protocol.cv``), none of those
    entered under it (``validation``). ``candidates_too=False`` (``train.py``, which
    pretrains one input set) refuses candidate sets altogether. ``pretrain``
    (:func:`pretrain_settings`) is checked too: each pretraining network's settings as
    :func:`ctxnet.models.pretrain.loso_pretrain` will build them, a bad value named as
    the ``pretrain.<key>`` that set it."""
    from ctxnet.models.encoders import WINDOW_SHAPE, data_arguments, encoder_name
    from ctxnet.models.inputs import enters, feature_candidates, is_loso

    for name, params in networks.items():
        encoder = params.get("encoder", "mlp")
        reads = data_arguments(encoder)  # the pool's encoder sees feature vectors alone
        if reads:
            needs = ("reads the raw window beside them" if WINDOW_SHAPE in reads
                     else "needs the electrode of every column")
            raise ValueError(f"pretrain=loso pretrains the encoder on the other subjects' "
                             f"feature vectors, but {group}{name}.encoder "
                             f"{encoder_name(encoder)} {needs}; use pretrain=none")
        candidates = feature_candidates(params.get("features"))
        if candidates is not None and not candidates_too:
            raise ValueError(f"pretrain=loso in train.py pretrains one input set, but "
                             f"{group}{name}.features has candidate sets {list(candidates)}; "
                             "give it one (model=ctxnet_td), or compare the candidates with "
                             "evaluate.py pretrain=loso")
        pretrained = [c for c in (candidates or {}).values() if is_loso(c) and enters(c, cv)]
        if candidates is not None and not pretrained:
            # A loso candidate left out by the run's validation: say so, it is what to change.
            under = (f" entered under protocol.cv={cv}"
                     if any(map(is_loso, candidates.values())) else "")
            raise ValueError(f"pretrain=loso pretrains one encoder per input set, but "
                             f"{group}{name}.features has candidate sets {list(candidates)} "
                             f"and none{under} asks for it; mark one {{features: ..., "
                             "pretrained_encoder: loso} (model option ctxnet_loso), give one "
                             "input set (ctxnet_td) or use pretrain=none")
        if pretrain is not None:  # each network the pretraining will train
            for own in [candidate_network(params, c) for c in pretrained] or [params]:
                check_pretraining_settings(own, pretrain, f"{group}{name}")


def candidate_network(params: dict, candidate) -> dict:
    """The CtxNetClassifier parameters of one candidate input set of a network: the
    network's ``params``, the candidate's own settings over them, its extractor as
    ``features`` (what its LOSO pretraining trains)."""
    return {**params, **candidate.settings, "features": candidate.extractor}


def check_pretraining_settings(params: dict, pretrain: dict, network: str) -> None:
    """Refuse a ``pretrain`` group that the pretraining network of ``params`` (one network's
    CtxNetClassifier parameters, or one candidate's) would refuse, before any data is read:
    a key that is no CtxNet setting, or a value out of range, named as ``pretrain.<key>``
    (a bad value of the network's own, kept by the pretraining, as ``network``'s)."""
    from ctxnet.models import CtxNetClassifier
    from ctxnet.models.pretrain import pretraining_classifier
    from ctxnet.models.settings import SettingError

    known = CtxNetClassifier().get_params()
    unknown = sorted(set(pretrain) - set(known))
    if unknown:
        raise ValueError(f"pretrain.{unknown[0]} is not a CtxNet setting; the pretrain group "
                         "takes CtxNetClassifier parameters (max_epochs, patience, "
                         "batch_size, lr, ...)")
    try:
        pretraining_classifier({**params, "random_state": 0, **pretrain}).check_settings()
    except SettingError as err:
        if err.setting not in pretrain:
            raise ValueError(f"{network} (its LOSO pretraining): {err}") from None
        raise ValueError(f"pretrain.{err.setting}={err.value!r}: must be {err.must}") from None


def input_kinds(networks) -> set[str]:
    """What the networks (CtxNetClassifier parameters) read: ``features`` and/or ``windows``."""
    from ctxnet.models import CtxNetClassifier

    return {CtxNetClassifier(**params).input_kind for params in networks}


def pretraining_pool(windows, extractor, kinds=("features", "windows")
                     ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """``(inputs by kind, y, subject of every window)`` of every subject of ``windows``.

    The raw windows, and where ``kinds`` asks for them the features of
    :func:`ctxnet.protocol.subject_inputs` (the extractor fitted on each subject's own
    windows, as the cells do; not computed for networks that read windows), concatenated
    over the subjects.
    """
    parts = [windows.for_subject(s) for s in windows.subjects]
    inputs = {"windows": np.concatenate([p.X for p in parts])}
    if "features" in kinds:
        inputs["features"] = np.concatenate([subject_inputs(extractor, p.X)["features"]
                                             for p in parts])
    return (inputs, np.concatenate([p.y for p in parts]),
            np.concatenate([p.subject for p in parts]).astype(str))


def pretrain_network(pool, subject, params: dict, pretrain: dict, seed: int, tag: str = "",
                     announce: bool = True, **run):
    """The LOSO pretraining of one network for ``subject``: a
    :class:`ctxnet.models.pretrain.Pretrained`.

    ``pool`` is :func:`pretraining_pool`'s; ``params`` the network's CtxNetClassifier
    parameters, overridden by the ``pretrain`` settings and then by ``run`` (the
    pretraining run's own ``log_dir``, ``verbose``); ``seed`` its random state (the
    protocol's). ``announce``: one line, after ``tag``, saying on how many subjects.
    """
    from ctxnet.models import CtxNetClassifier, loso_pretrain

    inputs, y, subjects = pool
    if announce:
        others = len(set(subjects.tolist()) - {str(subject)})
        print(f"{tag}{subject}: LOSO pretraining on {others} other subject(s)", flush=True)
    return loso_pretrain(inputs[CtxNetClassifier(**params).input_kind], y, subjects, subject,
                         **{**params, "random_state": seed, **pretrain, **run})


class LosoFactories:
    """The ``make_recognizer`` of each target subject: networks LOSO-pretrained for it.

    Parameters
    ----------
    factory : RecognizerFactory
        Every subject's factory without pretraining; its networks get
        ``pretrained_encoder`` set per target (the scikit-learn models are unchanged).
    pretrain : dict
        :func:`pretrain_settings`: CtxNetClassifier parameters overriding a network's for
        its pretraining run (``max_epochs``, ``patience``, ``batch_size``, ``lr``).
    pool_source : source
        All subjects of the dataset (read once, at the first target).
    extractor
        The job's feature extractor (for networks that read features, not raw windows).
    seed : int
        The pretraining's random state (the protocol's seed).
    verbose : bool
        One line per target subject.
    cv : {"windows", "repetitions"}
        The run's ``protocol.cv``: a candidate input set entered only under the other
        validation (``validation``) is never fitted, so it is not pretrained.
    """

    def __init__(self, factory: RecognizerFactory, pretrain: dict, pool_source, extractor,
                 seed: int = 0, verbose: bool = True, cv: str = "windows"):
        check_pretrainable(factory.networks, cv=cv, pretrain=pretrain)
        self.factory, self.pretrain, self.pool_source = factory, dict(pretrain), pool_source
        self.extractor, self.seed, self.verbose, self.cv = extractor, seed, verbose, cv
        self.pool_ = None

    def encoder_state(self, params: dict, subject) -> dict:
        """The encoder of one network (its CtxNetClassifier ``params``) pretrained on every
        subject but ``subject``."""
        if self.pool_ is None:
            self.pool_ = pretraining_pool(self.pool_source.windows(), self.extractor,
                                          input_kinds(self.factory.networks.values()))
        return pretrain_network(self.pool_, subject, params, self.pretrain, self.seed,
                                announce=self.verbose, verbose=False).encoder_state

    def pretrained(self, params: dict, subject) -> dict:
        """One network's ``params`` for ``subject``: its ``pretrained_encoder`` set, or with
        candidate input sets that of every candidate asking for it (``"loso"``) and entered
        under the run's ``cv``."""
        from ctxnet.models.inputs import enters, feature_candidates, is_loso

        candidates = feature_candidates(params.get("features"))
        if candidates is None:
            return {**params, "pretrained_encoder": self.encoder_state(params, subject)}
        features = dict(params["features"])
        for name, candidate in candidates.items():
            if is_loso(candidate) and enters(candidate, self.cv):
                own = candidate_network(params, candidate)
                features[name] = {**params["features"][name],
                                  "pretrained_encoder": self.encoder_state(own, subject)}
        return {**params, "features": features}

    def __call__(self, subject, classifiers=None) -> RecognizerFactory:
        """``subject``'s factory; only the networks among ``classifiers`` (None: all) are
        pretrained, so a resume that runs scikit-learn cells alone pretrains nothing."""
        wanted = self.factory.networks if classifiers is None else set(classifiers)
        return RecognizerFactory({
            name: self.pretrained(params, subject) if name in wanted else params
            for name, params in self.factory.networks.items()})

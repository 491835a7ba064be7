"""The recognizer of a protocol cell, from its names: the factory ``evaluate.py`` passes down.

``ctxnet.protocol`` asks ``make_recognizer(classifier, method, structure, cfg,
rctx_binding)`` for the unfitted recognizer of a cell and never needs to know which kind
it scores. :func:`sklearn_recognizer` answers for the paper's base classifiers (Plain,
RCtx, OCtx over ``svl``, ``svr``, ``nb``, ``nn``, ``rf``); :func:`ctxnet_recognizer` for
CtxNet (``plain`` -> one head over all classes with the same encoder, ``rctx`` -> the
subject's RCtx binding, ``octx`` -> ``binding="optimised"`` with the protocol's
``n_repeats``, ``max_exhaustive``, search parameters, seed and, unless the model config
sets its own, ``inner_folds``). :class:`RecognizerFactory` is the picklable
``make_recognizer`` that sends network names to the latter and the rest to the former, so
parallel folds (``n_jobs > 1``) work too; :attr:`RecognizerFactory.names` are the names it
knows, checked before any work starts. torch is imported only when a network is built.
"""

from __future__ import annotations

from ctxnet.protocol import ProtocolConfig, check_method
from ctxnet.recognizers import CLASSIFIERS, ContextRecognizer, PlainRecognizer

#: CtxNetClassifier parameters that may be given as Hydra ``_target_`` nodes.
_INSTANTIATED = ("encoder", "optimizer", "scheduler", "callbacks", "features", "augment")


def sklearn_recognizer(classifier, method: str, structure, cfg: ProtocolConfig, rctx_binding):
    """The recognizer of a cell: Plain, RCtx or OCtx over a scikit-learn base classifier."""
    check_method(method)
    common = {"base_estimator": classifier, "selection_ratio": cfg.selection_ratio,
              "standardize": cfg.standardize, "random_state": cfg.seed}
    if method == "plain":
        return PlainRecognizer(**common)
    binding = tuple(rctx_binding) if method == "rctx" else "optimised"
    return ContextRecognizer(structure, binding=binding, inner_folds=cfg.inner_folds,
                             n_repeats=cfg.n_repeats, max_exhaustive=cfg.max_exhaustive,
                             search_params=cfg.search_params or None, reuse_fits=cfg.reuse,
                             **common)


def ctxnet_recognizer(method: str, structure, cfg: ProtocolConfig, rctx_binding, **params):
    """The CtxNet recognizer of one protocol cell (``params``: CtxNetClassifier's)."""
    from ctxnet.models import CtxNetClassifier

    check_method(method)
    if method == "rctx":
        binding = tuple(int(c) for c in rctx_binding)
    else:
        binding = "plain" if method == "plain" else "optimised"
    params = dict(params)
    if params.get("inner_folds") is None:
        params["inner_folds"] = cfg.inner_folds
    return CtxNetClassifier(structure=structure, binding=binding, n_repeats=cfg.n_repeats,
                            max_exhaustive=cfg.max_exhaustive,
                            search_params=dict(cfg.search_params or {}) or None,
                            random_state=cfg.seed, **params)


class RecognizerFactory:
    """``make_recognizer`` for the protocol: networks by name, the rest to scikit-learn.

    Parameters
    ----------
    networks : dict or None
        Name (as used in ``classifiers=[...]``) -> CtxNetClassifier parameters
        (:func:`network_params`).
    """

    def __init__(self, networks: dict[str, dict] | None = None):
        self.networks = {name: dict(params) for name, params in (networks or {}).items()}

    @property
    def names(self) -> tuple[str, ...]:
        """Every classifier name this factory answers for."""
        return (*CLASSIFIERS, *self.networks)

    def __call__(self, classifier, method, structure, cfg, rctx_binding):
        if isinstance(classifier, str) and classifier in self.networks:
            return ctxnet_recognizer(method, structure, cfg, rctx_binding,
                                     **self.networks[classifier])
        return sklearn_recognizer(classifier, method, structure, cfg, rctx_binding)


def check_network_methods(networks: dict[str, dict], methods, group: str = "networks.",
                          pretraining: bool = False, cv: str | None = None) -> dict:
    """Refuse candidate feature sets (:mod:`ctxnet.models.inputs`) for methods but OCtx,
    training settings (a candidate's too), encoder arguments and ``ensemble_inputs`` (with
    partners) that a fit would refuse,
    and with ``cv`` (``protocol.cv``) candidates none of which that validation enters;
    each network's validated :class:`ctxnet.models.settings.TrainSettings` by name.

    ``networks``: each network's CtxNetClassifier parameters by name; checked before any
    data is read, since only OCtx's inner validation can choose among the candidates.
    ``group`` is the config path above the names (``networks.`` in ``evaluate.py``; ``""``
    in ``train.py``, whose network is the ``model`` group itself); ``pretraining``: the
    job's LOSO pretraining fills in candidates' ``pretrained_encoder: loso``.
    """
    if not networks:
        return {}  # nothing to check, and no torch import for a scikit-learn-only run
    from ctxnet.models import CtxNetClassifier
    from ctxnet.models.encoders import check_encoder
    from ctxnet.models.input_settings import check_ensemble_inputs
    from ctxnet.models.inputs import check_candidates, entered_candidates, feature_candidates

    others, checked = [m for m in methods if m != "octx"], {}
    for name, params in networks.items():
        candidates = feature_candidates(params.get("features"))
        if candidates is not None and others:
            raise ValueError(f"{group}{name}.features: candidate feature sets "
                             f"{list(candidates)} are chosen by OCtx's inner "
                             f"validation; use method(s) octx only, not {others}")
        try:
            clf = CtxNetClassifier(**params)  # its defaults for the keys params leaves out
            checked[name] = clf.check_settings()
            check_encoder(clf.encoder, clf.encoder_params)
            given = check_candidates(clf.features, "optimised", checked[name], pretraining,
                                     clf.encoder, clf.pretrained_encoder)
            check_ensemble_inputs(clf.ensemble_inputs, given, clf.input_folds,
                                  bool(clf.reuse_selection))
            if cv is not None:
                entered_candidates(candidates, [0] if cv == "repetitions" else None)
        except ValueError as err:
            raise ValueError(f"{group}{name}: {err}" if group else str(err)) from None
    return checked


#: CtxNetClassifier parameters that another config group, the method or the protocol sets
#: (where to set them): a ``model`` key of that name would be overridden without a word, or
#: collide with the value passed for the cell.
OWNED_KEYS = {
    "structure": "the structure group (structure=<name>)",
    "binding": "the method (method=... in train.py, methods=[...] in evaluate.py)",
    "n_repeats": "protocol.n_repeats", "max_exhaustive": "protocol.max_exhaustive",
    "search_params": "protocol.search_params", "random_state": "the protocol's seed"}
#: The same, where the ``encoder`` and ``trainer`` groups are given (every Hydra job).
GROUP_KEYS = {"encoder": "the encoder group (encoder=<name>, encoder.params.<key>=...)",
              "encoder_params": "the encoder group (encoder.params.<key>=...)",
              "max_epochs": "trainer.max_epochs",
              "trainer_params": "the trainer group (trainer.<argument>=..., "
                                "+trainer.<argument>=... for a new one)"}


#: The class every network option builds (``network_params`` passes its keys to it).
NETWORK_TARGET = "ctxnet.models.CtxNetClassifier"


def network_params(model_cfg, encoder_cfg=None, trainer_cfg=None, group: str = "model.") -> dict:
    """CtxNetClassifier parameters from the Hydra groups ``model``, ``encoder``, ``trainer``.

    ``model`` holds the classifier's own keys (``_target_`` dropped; ``optimizer``,
    ``scheduler`` and ``callbacks`` may be ``_target_``/``_partial_`` nodes, instantiated
    here); ``encoder`` is a ``_target_`` node (an ``nn.Module`` class taking the object
    shape first, as a partial) or a registry ``name`` with ``params``; ``trainer`` gives
    ``max_epochs`` and the other :class:`lightning.Trainer` arguments. A ``model`` key
    that another group, the method or the protocol sets (:data:`OWNED_KEYS`,
    :data:`GROUP_KEYS` where those groups are given) is refused, named as ``group`` +
    key (``networks.<name>.`` in ``evaluate.py``), with where to set it instead.
    """
    model = _plain(model_cfg)
    target = model.get("_target_", NETWORK_TARGET)
    if target != NETWORK_TARGET:  # it was dropped: a CtxNetClassifier was built whatever it named
        raise ValueError(f"{group}_target_={target}: a network option builds "
                         f"{NETWORK_TARGET}; a scikit-learn model (svl, nb, ...) goes in "
                         "classifiers (evaluate.py) or model= (train.py), not under networks")
    encoder, trainer = _plain(encoder_cfg), _plain(trainer_cfg)
    owned = {**OWNED_KEYS, **{k: v for k, v in GROUP_KEYS.items()
                              if (encoder if k.startswith("encoder") else trainer)}}
    clash = [k for k in model if k in owned]
    if clash:
        raise ValueError(f"{group}{clash[0]} is set by {owned[clash[0]]}: set it there, "
                         "not in the model config")
    params = {k: _instantiated(v) if k in _INSTANTIATED else v
              for k, v in model.items() if k != "_target_"}
    if encoder:
        if "_target_" in encoder:
            params["encoder"] = _instantiated(encoder)
            params["encoder_params"] = None
        else:
            params["encoder"] = encoder["name"]
            params["encoder_params"] = encoder.get("params") or None
    if trainer:
        if "max_epochs" in trainer:
            params["max_epochs"] = trainer.pop("max_epochs")
        params["trainer_params"] = {**(params.get("trainer_params") or {}), **trainer} or None
    return params


def protocol_config(node) -> ProtocolConfig:
    """The :class:`ctxnet.protocol.ProtocolConfig` of a ``protocol`` config node."""
    from hydra.utils import instantiate

    return instantiate(node, search_params=_plain(node.search_params))


def _as_data(value):
    """An OmegaConf node as plain (resolved) containers; anything else as it is."""
    from omegaconf import OmegaConf

    return OmegaConf.to_container(value, resolve=True) if OmegaConf.is_config(value) else value


def _plain(node) -> dict:
    return {} if node is None else dict(_as_data(node))


def _is_node(value) -> bool:
    return isinstance(value, dict) and "_target_" in value


def _instantiated(value):
    """A ``_target_`` node (or a list, or a name -> node mapping, of them) as Hydra builds it."""
    if isinstance(value, list):
        return [_instantiated(v) for v in value] or None
    if (isinstance(value, dict) and value and "_target_" not in value
            and all(_is_node(v) or (isinstance(v, dict) and _is_node(v.get("features")))
                    for v in value.values())):
        # feature candidates: nodes, or {features: node, <training setting>: value}
        return {name: _instantiated(v) if _is_node(v)
                else {**v, "features": _instantiated(v["features"])}
                for name, v in value.items()}
    if isinstance(value, dict) and "_target_" in value:
        from hydra.utils import instantiate

        return instantiate(value, _convert_="all")
    return value


def recorded_settings(cfg, keys) -> dict:
    """``cfg[key]`` for each of ``keys`` present, as plain data, without ``data.subjects``:
    the settings a job's ``run.json`` records (subjects may change between runs, each has
    its own cells or folder)."""
    settings = {key: _as_data(cfg[key]) for key in keys if key in cfg}
    if isinstance(settings.get("data"), dict):
        settings["data"].pop("subjects", None)
    return settings

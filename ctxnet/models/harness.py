"""CtxNet in the paper's protocol: the recognizer factory of ``evaluate.py``.

``ctxnet.protocol.runner`` asks ``factory(method, structure, cfg, rctx_binding)`` for the
recognizer of a cell. :func:`ctxnet_recognizer` answers for CtxNet: ``plain`` -> one head
over all classes (same encoder), ``rctx`` -> the subject's RCtx binding, ``octx`` ->
``binding="optimised"`` with the protocol's ``n_repeats``, ``max_exhaustive``, search
parameters, seed and (unless the model config sets its own) ``inner_folds``.
:class:`RecognizerFactory` is the picklable ``make_recognizer`` that sends network names
to it and the rest to the scikit-learn factory, so parallel folds (``n_jobs > 1``, whose
worker processes do not see this process's registry) work too.
"""

from __future__ import annotations

from functools import partial

from ctxnet.models.wrapper import CtxNetClassifier
from ctxnet.protocol.runner import register_recognizer, sklearn_recognizer


def ctxnet_recognizer(method, structure, cfg, rctx_binding, **params) -> CtxNetClassifier:
    """The CtxNet recognizer of one protocol cell (``params``: CtxNetClassifier's)."""
    if method not in ("plain", "rctx", "octx"):
        raise ValueError(f"unknown method {method!r}")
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
    networks : dict
        Name (as used in ``classifiers=[...]``) -> CtxNetClassifier parameters.
    """

    def __init__(self, networks: dict[str, dict]):
        self.networks = {name: dict(params) for name, params in networks.items()}

    def __call__(self, classifier, method, structure, cfg, rctx_binding):
        if isinstance(classifier, str) and classifier in self.networks:
            return ctxnet_recognizer(method, structure, cfg, rctx_binding,
                                     **self.networks[classifier])
        return sklearn_recognizer(classifier, method, structure, cfg, rctx_binding)

    def register(self) -> RecognizerFactory:
        """Also register every network with :func:`ctxnet.protocol.runner.register_recognizer`."""
        for name, params in self.networks.items():
            register_recognizer(name, partial(ctxnet_recognizer, **params))
        return self


def network_params(model_cfg, encoder_cfg=None, trainer_cfg=None) -> dict:
    """CtxNetClassifier parameters from the Hydra groups ``model``, ``encoder``, ``trainer``.

    ``model`` holds the classifier's own keys (``_target_`` and ``structure`` dropped);
    ``encoder`` gives ``name`` and ``params``; ``trainer`` gives ``max_epochs`` and the
    other :class:`lightning.Trainer` arguments.
    """
    from omegaconf import OmegaConf

    def plain(node):
        if node is None:
            return {}
        if OmegaConf.is_config(node):
            return OmegaConf.to_container(node, resolve=True)
        return dict(node)

    params = {k: v for k, v in plain(model_cfg).items() if k not in ("_target_", "structure")}
    encoder = plain(encoder_cfg)
    if encoder:
        params["encoder"] = encoder["name"]
        params["encoder_params"] = encoder.get("params") or None
    trainer = plain(trainer_cfg)
    if trainer:
        params["max_epochs"] = trainer.pop("max_epochs", params.get("max_epochs", 150))
        params["trainer_params"] = {**(params.get("trainer_params") or {}), **trainer} or None
    return params

"""The job of ``evaluate.py``: the paper's comparison from a composed config."""

from __future__ import annotations

import warnings

import pandas as pd
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from omegaconf import OmegaConf

from ctxnet.boxes import BoxStructure
from ctxnet.checks import is_integer
from ctxnet.jobs.factory import (
    RecognizerFactory,
    check_network_methods,
    network_params,
    protocol_config,
    recorded_settings,
)
from ctxnet.jobs.pretraining import LosoFactories, check_pretrainable, pretrain_settings
from ctxnet.protocol.experiment import describe_missing, report, run_experiment


def name_list(cfg, key: str) -> list[str]:
    """``cfg[key]`` as a non-empty list of names, or a ValueError saying how to write it."""
    value = cfg.get(key)
    if isinstance(value, str) or not OmegaConf.is_list(value):
        raise ValueError(f"{key}={value!r} must be a list of names, e.g. {key}=[{value}]"
                         if isinstance(value, str) else f"{key}={value!r} must be a list")
    if not len(value):
        raise ValueError(f"{key}=[] selects nothing: name at least one")
    names = [str(v) for v in value]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:  # each cell would be fitted twice, and results.csv hold it twice
        raise ValueError(f"{key}={names}: {', '.join(twice)} named twice; name each once")
    return names


def check_job_settings(cfg) -> None:
    """``report_only`` a boolean and ``n_jobs`` a whole number other than 0, before any
    work (``report_only=no`` read as true; ``n_jobs=abc`` failed in joblib, after the
    features and the run record were written)."""
    report_only = cfg.get("report_only", False)
    if not isinstance(report_only, bool):
        raise ValueError(f"report_only={report_only!r}: must be true or false")
    n_jobs = cfg.get("n_jobs", 1)
    if n_jobs is not None and (not is_integer(n_jobs) or n_jobs == 0):
        raise ValueError(f"n_jobs={n_jobs!r}: give a number of workers (1, 2, ...; -1 for "
                         "every core)")


#: Top-level config keys that only a network in ``classifiers`` reads.
NETWORK_GROUPS = ("encoder", "trainer", "networks")


def override_key(override: str) -> str:
    """The top-level config key a Hydra override sets: ``networks`` for
    ``+model@networks.ctxnet=x`` and ``networks.ctxnet.lr=5``, ``encoder`` for ``encoder=x``."""
    return override.lstrip("+~").split("=", 1)[0].split("@")[-1].split(".")[0]


def unused_network_overrides(overrides) -> list[str]:
    """The command-line ``overrides`` (Hydra's ``key=value`` strings) that set what only a
    network reads: said, not refused, since a sweep may vary ``classifiers`` beside them."""
    return [o.lstrip("+~").split("=", 1)[0] for o in overrides
            if override_key(o) in NETWORK_GROUPS]


def unused_network_settings() -> list[str]:
    """:func:`unused_network_overrides` of the running Hydra job's command line (none
    outside one): what a job without a network says it ignores."""
    if not HydraConfig.initialized():
        return []
    return unused_network_overrides(HydraConfig.get().overrides.task)


def check_dense_windows(data_cfg, params: dict, group: str = "networks.") -> None:
    """Refuse, before any data is read, a network cutting dense windows
    (``dense_step``) from overlapping protocol windows (``data.step_ms`` below
    ``data.window_ms``), as every fit would (:func:`ctxnet.data.check_disjoint`).
    ``group`` starts the key named (train.py: ``""``, its network is ``model``)."""
    step, window = data_cfg.get("step_ms"), data_cfg.get("window_ms")
    if step is None or window is None or step >= window:
        return
    for name, network in params.items():
        if network.get("dense_step") is not None:
            raise ValueError(f"data.step_ms={step} is below data.window_ms={window}, so the "
                             f"windows overlap, and {group}{name}.dense_step would cut dense "
                             "windows that could copy a test window; use data.step_ms: null "
                             "or dense_step: null")


def warn_overlapping_windows(data_cfg, cv: str) -> None:
    """Warn, before any data is read, that window-level validation of overlapping windows
    (``data.step_ms`` below ``data.window_ms``) puts samples of a test window in training
    windows too: an optimistic estimate beyond the paper's neighbouring windows."""
    step, window = data_cfg.get("step_ms"), data_cfg.get("window_ms")
    if cv == "windows" and step is not None and window is not None and step < window:
        warnings.warn(f"data.step_ms={step} is below data.window_ms={window}: the windows "
                      "overlap, so under protocol.cv=windows a test window shares samples "
                      "with training windows (an optimistic estimate); use "
                      "protocol.cv=repetitions or data.step_ms: null", stacklevel=2)


def run_evaluation(cfg) -> pd.DataFrame:
    """Every selected subject x classifier x method x fold of ``cfg`` (``conf/evaluate.yaml``).

    Networks named in ``classifiers`` (``ctxnet``: ``networks.ctxnet`` in the config, with
    the ``encoder`` and ``trainer`` groups) join the scikit-learn models in the same cells;
    torch is imported only then. ``pretrain=loso`` pretrains their encoders for every
    subject on the other subjects (:mod:`ctxnet.jobs.pretraining`). With
    ``report_only=true`` nothing is fitted: results.csv, the tables and plots are built
    from the cells in ``out_dir`` (e.g. after a sweep over subjects) and the cells still
    missing are listed.
    """
    classifiers, methods = name_list(cfg, "classifiers"), name_list(cfg, "methods")
    check_job_settings(cfg)
    source = instantiate(cfg.data)
    structure = BoxStructure.from_dict(cfg.structure)
    extractor = instantiate(cfg.features)
    protocol = protocol_config(cfg.protocol)
    # What determines the numbers of a cell; subjects, classifiers and methods may change
    # between resumed runs (cells are kept per subject, classifier and method).
    settings = recorded_settings(cfg, ("data", "structure", "features"))
    networks = {name: node for name, node in (cfg.get("networks") or {}).items()
                if name in classifiers}
    params = {name: network_params(node, cfg.encoder, cfg.trainer, f"networks.{name}.")
              for name, node in networks.items()}
    pretrain = pretrain_settings(cfg.get("pretrain"))
    check_dense_windows(cfg.data, params)
    warn_overlapping_windows(cfg.data, protocol.cv)
    if not networks:
        unused = unused_network_settings()
        if unused:
            print(f"note: classifiers={classifiers} names no network, so {', '.join(unused)} "
                  "change nothing; add ctxnet to classifiers to use them", flush=True)
    check_network_methods(params, methods, pretraining=pretrain is not None, cv=protocol.cv)
    if pretrain is not None:
        if not networks:
            raise ValueError(f"pretrain=loso pretrains networks, but classifiers="
                             f"{classifiers} names none; add ctxnet, or use pretrain=none "
                             "(it changes nothing for scikit-learn cells)")
        check_pretrainable(params, cv=protocol.cv, pretrain=pretrain)
    factory = RecognizerFactory(params)
    if networks:
        # Pretraining is a network's setting: recorded with it (only when on, so earlier
        # runs resume as they were), and scikit-learn cells join its out_dir as before.
        settings["networks"] = {
            name: OmegaConf.to_container(OmegaConf.create(
                {"model": node, "encoder": cfg.encoder, "trainer": cfg.trainer,
                 **({} if pretrain is None else {"pretrain": pretrain})}), resolve=True)
            for name, node in networks.items()}
    if cfg.get("report_only", False):
        results, missing = report(source, structure, classifiers=classifiers,
                                  methods=methods, out_dir=cfg.out_dir,
                                  protocol=protocol, correction=cfg.correction, alpha=cfg.alpha,
                                  settings=settings)
        if missing:
            print(f"{len(missing)} planned cell(s) missing from {cfg.out_dir} (the tables "
                  f"cover the {len(results)} that exist):\n{describe_missing(missing)}")
        return results
    return run_experiment(
        source, structure, extractor, classifiers=classifiers,
        methods=methods, out_dir=cfg.out_dir, protocol=protocol,
        make_recognizer=factory, known_classifiers=factory.names, correction=cfg.correction,
        alpha=cfg.alpha, n_jobs=cfg.n_jobs, settings=settings,
        # LOSO pretraining reads every subject of the dataset, whatever `subjects` selects.
        subject_recognizer=None if pretrain is None else LosoFactories(
            factory, pretrain, instantiate(cfg.data, subjects=None), extractor, protocol.seed,
            cv=protocol.cv),
    )

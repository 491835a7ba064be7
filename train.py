"""Train one model per subject and score it with the paper's protocol: ``python train.py``.

A thin Hydra entry point (``conf/train.yaml``): it instantiates the data source, the
structure and the feature extractor, and hands them with the model settings to
:func:`ctxnet.models.runs.train_subjects`. ``model=ctxnet`` (default) trains CtxNet with
the encoder of ``encoder=...`` and the Lightning Trainer of ``trainer=...``;
``model=svl|svr|nb|nn|rf`` trains the classical recognizers through the same path.
``pretrain=loso`` pretrains CtxNet's encoder on every other subject first.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from ctxnet.boxes import BoxStructure
from ctxnet.models.harness import network_params
from ctxnet.models.runs import ModelSpec, train_subjects
from ctxnet.recognizers import PlainRecognizer


def model_spec(cfg: DictConfig) -> ModelSpec:
    """Classical model or network (with its encoder, trainer and pretraining settings)."""
    name = HydraConfig.get().runtime.choices.get("model", "ctxnet")
    if issubclass(get_class(cfg.model._target_), PlainRecognizer):
        return ModelSpec(cfg.model.base_estimator)
    pretrain = OmegaConf.to_container(cfg.pretrain, resolve=True)
    kind = pretrain.pop("name", "none")
    if kind not in ("none", "loso"):
        raise ValueError(f"unknown pretrain {kind!r}; choose none or loso")
    return ModelSpec(name, network_params(cfg.model, cfg.encoder, cfg.trainer),
                     pretrain if kind == "loso" else None)


def output_dir(cfg: DictConfig) -> Path:
    """``out_dir``, except in a sweep where each job writes into its own sweep folder."""
    hydra_cfg = HydraConfig.get()
    explicit = any(o.split("=", 1)[0].lstrip("+~") == "out_dir"
                   for o in hydra_cfg.overrides.task)
    if hydra_cfg.mode == RunMode.MULTIRUN and not explicit:
        return Path(hydra_cfg.runtime.output_dir)
    return Path(cfg.out_dir)


@hydra.main(version_base="1.3", config_path="conf", config_name="train")
def main(cfg: DictConfig) -> None:
    spec = model_spec(cfg)
    source = instantiate(cfg.data)
    # LOSO pretraining reads every subject of the dataset, whatever `subjects` selects.
    pool_source = instantiate(cfg.data, subjects=None) if spec.pretrain is not None else None
    structure = BoxStructure.from_dict(cfg.structure)
    extractor = instantiate(cfg.features)
    protocol = instantiate(cfg.protocol,
                           search_params=OmegaConf.to_container(cfg.protocol.search_params))
    out = output_dir(cfg)
    frame = train_subjects(source, structure, extractor, spec, cfg.method, protocol, out,
                           cfg.test_fraction, pool_source)
    print(f"mean SqCov {frame.sqcov.mean():.3f}  ZO {frame.zo.mean():.3f} over "
          f"{len(frame)} subject(s)\nmetrics: {out}/metrics.csv, per subject: "
          f"{out}/<subject>/(model.ckpt|model.joblib, metrics.json, curve.png)")


if __name__ == "__main__":
    main()

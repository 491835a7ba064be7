"""Train one model per subject and score it with the paper's protocol: ``python train.py``.

A thin Hydra entry point (``conf/train.yaml``) over :func:`ctxnet.jobs.train.run_training`.
``model=ctxnet`` (default) trains CtxNet with the encoder of ``encoder=...`` and the
Lightning Trainer of ``trainer=...``; ``model=svl|svr|nb|nn|rf`` trains the classical
recognizers through the same path. ``pretrain=loso`` pretrains CtxNet's encoder on every
other subject first. ``main`` returns the mean held-out SqCov, so Hydra sweepers (e.g.
Optuna) can optimise it.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from ctxnet.jobs.errors import entry_point, report_user_errors
from ctxnet.jobs.train import run_training


def output_dir(cfg: DictConfig) -> Path:
    """``out_dir``, except in a sweep where each job writes into its own sweep folder."""
    hydra_cfg = HydraConfig.get()
    explicit = any(o.split("=", 1)[0].lstrip("+~") == "out_dir"
                   for o in hydra_cfg.overrides.task)
    if hydra_cfg.mode == RunMode.MULTIRUN and not explicit:
        return Path(hydra_cfg.runtime.output_dir)
    return Path(cfg.out_dir)


@hydra.main(version_base="1.3", config_path="pkg://ctxnet.conf", config_name="train")
@report_user_errors
def main(cfg: DictConfig) -> float:
    out = output_dir(cfg)
    hydra_cfg = HydraConfig.get()
    choice = hydra_cfg.runtime.choices.get("model", "ctxnet")
    # Jobs of a local sweep print side by side: each line says its job.
    tag = f"[job {hydra_cfg.job.num}] " if hydra_cfg.mode == RunMode.MULTIRUN else ""
    frame = run_training(cfg, out, choice, tag)
    print(f"mean SqCov {frame.sqcov.mean():.3f}  ZO {frame.zo.mean():.3f} over "
          f"{len(frame)} subject(s)\nmetrics: {out}/metrics.csv, per subject: "
          f"{out}/<subject>/(model.ckpt|model.joblib, metrics.json, curve.png)")
    return float(frame.sqcov.mean())


if __name__ == "__main__":
    entry_point(main, "train")()

"""Compare Plain, RCtx and OCtx with the paper's protocol: ``python evaluate.py [overrides]``.

A thin Hydra entry point (``conf/evaluate.yaml``) over
:func:`ctxnet.jobs.evaluate.run_evaluation`: it instantiates the data source, the
structure and the feature extractor from the config and runs every subject x classifier x
method x fold cell. Networks named in ``classifiers`` (``ctxnet``: ``networks.ctxnet`` in
the config, with the ``encoder`` and ``trainer`` groups) join the scikit-learn models in
the same cells.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig

from ctxnet.jobs.errors import entry_point, report_user_errors
from ctxnet.jobs.evaluate import run_evaluation


@hydra.main(version_base="1.3", config_path="pkg://ctxnet.conf", config_name="evaluate")
@report_user_errors
def main(cfg: DictConfig) -> None:
    run_evaluation(cfg)
    drawn = [n for n in ("scores.png", "ranks.png", "structure.png")
             if (Path(cfg.out_dir) / n).exists()]  # ranks.png needs two methods
    print(f"results: {cfg.out_dir}/results.csv\ntables:  {cfg.out_dir}/tables.md "
          f"(LaTeX: tables.tex), plots: {', '.join(drawn) or 'none'}")


if __name__ == "__main__":
    entry_point(main, "evaluate")()

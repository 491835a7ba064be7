"""Compare Plain, RCtx and OCtx with the paper's protocol: ``python evaluate.py [overrides]``.

A thin Hydra entry point: it instantiates the data source, the structure and the feature
extractor from ``conf/`` and hands them to :func:`ctxnet.protocol.experiment.run_experiment`.
Networks named in ``classifiers`` (``ctxnet``: ``networks.ctxnet`` in the config, with the
``encoder`` and ``trainer`` groups) join the scikit-learn models in the same cells.
"""

from __future__ import annotations

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from ctxnet.boxes import BoxStructure
from ctxnet.protocol.experiment import run_experiment


@hydra.main(version_base="1.3", config_path="conf", config_name="evaluate")
def main(cfg: DictConfig) -> None:
    source = instantiate(cfg.data)
    structure = BoxStructure.from_dict(cfg.structure)
    extractor = instantiate(cfg.features)
    protocol = instantiate(cfg.protocol, search_params=OmegaConf.to_container(cfg.protocol.search_params))
    # What determines the numbers of a cell; subjects, classifiers and methods may change
    # between resumed runs (cells are kept per subject, classifier and method).
    settings = {key: OmegaConf.to_container(cfg[key], resolve=True)
                for key in ("data", "structure", "features")}
    settings["data"].pop("subjects", None)
    extra = {}
    networks = {name: node for name, node in (cfg.get("networks") or {}).items()
                if name in cfg.classifiers}
    if networks:  # torch is imported only when a network is compared
        from ctxnet.models.harness import RecognizerFactory, network_params

        factory = RecognizerFactory({name: network_params(node, cfg.encoder, cfg.trainer)
                                     for name, node in networks.items()}).register()
        extra["make_recognizer"] = factory
        settings["networks"] = factory.networks
    run_experiment(
        source, structure, extractor, classifiers=list(cfg.classifiers), methods=list(cfg.methods),
        out_dir=cfg.out_dir, protocol=protocol, correction=cfg.correction, alpha=cfg.alpha,
        n_jobs=cfg.n_jobs, settings=settings, **extra,
    )
    print(f"results: {cfg.out_dir}/results.csv\ntables:  {cfg.out_dir}/tables.md "
          f"(LaTeX: tables.tex), plots: ranks.png, structure.png")


if __name__ == "__main__":
    main()

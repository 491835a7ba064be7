"""CtxNet OCtx against the best scikit-learn OCtx, on the same cells, in five settings.

Settings (``--settings``): contraction_intensity (10 subjects, the 6 active classes) and 3DC
(participants 1-14, the same 6 movements), each under the paper's window CV (``-windows``)
and repetition-wise CV (``-reps``), all with ``structure=signalset3``; and the synthetic
demo subjects A1, A9 (``synthetic``). The baseline is the best of the five base classifiers
over every feature set (``--feature-sets``: the paper's DWT set, the time-domain set, both
side by side, Khushaba's TD-PSD set, alone and beside the time-domain set, and the
time-domain set beside the spatial pattern; by default every option of ``conf/features/``,
:func:`offered_feature_sets`): the best (classifier, features) pair by its mean SqCov over
the setting's cells (``--baselines-only``: that ranking alone, no CtxNet cells). CtxNet runs
with a shipped configuration: ``--model`` (default since session 35
``ctxnet_auto_pattern_min3``: ``ctxnet_auto_pattern_only``, the default of sessions 31-34,
with the DWT + time-domain candidate entered only where every inner fold trains on three or
more whole repetitions, else the time-domain set alone; ``ctxnet_auto_pattern_only``: under
window CV Hudgins' set beside the spatial pattern alone, under repetition-wise CV
``ctxnet_auto``'s fits; ``ctxnet_auto_pattern_windows``, the default
of session 30: the spatial pattern as a third input candidate under window CV only, at
about 1.2x the fit time; ``ctxnet_auto``, ``conf/model/ctxnet_auto.yaml``, the default of sessions
19-29: ``ctxnet_inputs``, CtxNet's input set, DWT + time-domain features or the time-domain
set alone, chosen in every fit by OCtx's inner validation, dense training windows, three
fixed-schedule final networks averaged with the selection networks, with early stopping on
``val_acc`` where the split holds out repetitions; ``ctxnet_inputs``: the default until
session 18, the same fits under window CV; ``ctxnet_ensemble``: the fused set only, about
1.5x faster), ``conf/encoder/mlp.yaml``, ``conf/trainer/default.yaml``;
``--override`` takes Hydra overrides of ``conf/evaluate.yaml``, e.g.
``networks.ctxnet.final_epochs=selected``, or ``pretrain=loso`` (with one input set,
``--model ctxnet_td``: every subject's encoder pretrained on the other subjects,
:mod:`ctxnet.jobs.pretraining`); one of a key the benchmark never reads (``classifiers``,
``methods``, ``n_jobs``, ``out_dir``, ``report_only``, ``correction``, ``alpha``:
:data:`NOT_READ`) is refused, and one of ``features`` is noted (it does not change the
baselines' ``--feature-sets``). Goal: mean (1 - SqCov) of CtxNet <= 0.7 x that of the best
baseline.

Part (a) times one MLP training on the first outer fold of contraction_intensity S1
(target <= 30 s on 2 cores). Every finished (setting, subject, model) is cached under
``--cache``, so an interrupted run resumes; ``--folds N`` scores only the first N outer
folds of every subject (the same for every model).

    python -m benchmarks.ctxnet [--settings ci-windows,...] [--folds N] [--n-jobs 2]
    python -m benchmarks.ctxnet --model ctxnet_dense    # one network, early stopping
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf
from tqdm.auto import tqdm

# Run as a script, this file (benchmarks/ctxnet.py) would shadow the package `ctxnet`.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from ctxnet.boxes import BoxStructure
from ctxnet.conf import CONF_DIR
from ctxnet.data import atomic_write
from ctxnet.jobs import RecognizerFactory, ctxnet_recognizer, network_params, protocol_config
from ctxnet.jobs.errors import report_user_errors
from ctxnet.jobs.evaluate import override_key
from ctxnet.jobs.pretraining import LosoFactories, pretrain_settings
from ctxnet.models import CtxNetClassifier
from ctxnet.models.inputs import entered_candidates, feature_candidates
from ctxnet.protocol import SubjectCells, evaluate_subjects, fit_params, outer_folds, subject_inputs

REPO = Path(__file__).resolve().parents[1]
SETTINGS = {
    "ci-windows": ["data=contraction_intensity", "data.classes=[2,3,4,5,6,7]",
                   "protocol.cv=windows"],
    "ci-reps": ["data=contraction_intensity", "data.classes=[2,3,4,5,6,7]",
                "protocol.cv=repetitions"],
    "3dc-windows": ["data=threedc", "data.classes=[2,4,6,5,9,8]", "protocol.cv=windows"],
    "3dc-reps": ["data=threedc", "data.classes=[2,4,6,5,9,8]", "protocol.cv=repetitions"],
    "synthetic": ["data=synthetic", "subjects=[A1,A9]", "protocol.cv=windows"],
}
ROOTS = {"ci": "contraction_intensity", "3dc": "3dc"}  # under --data (../shared/data)


def compose_setting(setting: str, overrides: list[str], data: Path = REPO.parent / "shared/data"):
    """The evaluate.py configuration of one setting (real data under ``data``)."""
    extra = list(SETTINGS[setting])
    prefix = setting.split("-")[0]
    if prefix in ROOTS:
        extra.append(f"data.root={Path(data) / ROOTS[prefix]}")
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("evaluate", [*extra, *overrides])


def feature_config(name: str):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("evaluate", [f"features={name}"]).features


def tag_of(obj) -> str:
    text = json.dumps(obj, sort_keys=True, default=str)
    return hashlib.blake2b(text.encode(), digest_size=6).hexdigest()


def context_tag(cfg) -> str:
    """A tag of what a setting's cells depend on besides their file names: the data (its
    root too), the structure, the protocol and the seed (not the code version: clear the
    cache after a change that moves results)."""
    data = {k: v for k, v in OmegaConf.to_container(cfg.data, resolve=True).items()
            if k != "subjects"}  # the cells' files are per subject
    return tag_of([data, *(OmegaConf.to_container(cfg[key], resolve=True)
                           for key in ("structure", "protocol")), cfg.get("seed")])


def setting_folder(setting: str, cfg, data) -> str:
    """The cache folder of a setting: its name, with ``@<tag>`` where ``--override`` changed
    its data, structure, protocol or seed (cells of another context never mix)."""
    tag = context_tag(cfg)
    return setting if tag == context_tag(compose_setting(setting, [], data)) else f"{setting}@{tag}"


@functools.cache
def network_defaults() -> dict:
    """``conf/model/ctxnet.yaml`` composed: every network key at the estimator's default."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        node = compose("evaluate", ["model@networks.ctxnet=ctxnet"]).networks.ctxnet
    return OmegaConf.to_container(node, resolve=True)


def ctxnet_cache_tag(cfg, params: dict, pretrain: dict | None, first_features: str) -> str:
    """The tag of CtxNet's cache files: its network's keys that differ from
    :func:`network_defaults`, its encoder and trainer configs, the pretraining where on,
    and the feature set it reads where it reads the features computed by the benchmark
    (``model.features: null``: the first ``--feature-sets``).

    A key at its default does not count, so a key added to ``conf/model/ctxnet.yaml``
    keeps every cache (a default changed is a code change that moves results: clear the
    cache, as :func:`context_tag` says). A network that computes its own features reads
    the windows, the same for every set, and its tag does not name a set."""
    reads_features = CtxNetClassifier(**params).input_kind == "features"
    defaults = network_defaults()
    network = {key: value for key, value
               in OmegaConf.to_container(cfg.networks.ctxnet, resolve=True).items()
               if key not in defaults or defaults[key] != value}
    return tag_of([network,
                   OmegaConf.to_container(cfg.encoder, resolve=True),
                   OmegaConf.to_container(cfg.trainer, resolve=True)]
                  + ([] if pretrain is None else [pretrain])  # earlier tags unchanged
                  + ([{"inputs": first_features}] if reads_features else []))


def run_setting(setting, cfg, args, cache: Path) -> tuple[pd.DataFrame, float]:
    """Every cell of one setting (its composed configuration ``cfg``): the baselines per
    feature set and CtxNet, for every subject; and its wall time.

    One cache file per (model, subject), read where written (runs share them); the cells
    still to run go into one worker pool, CtxNet's first (the longest) and the baselines'
    after them (short folds that fill the end), so that no worker idles while another
    finishes a subject.
    """
    start = time.perf_counter()
    structure = BoxStructure.from_dict(cfg.structure)
    protocol = protocol_config(cfg.protocol)
    params = network_params(cfg.networks.ctxnet, cfg.encoder, cfg.trainer, "networks.ctxnet.")
    pretrain = pretrain_settings(cfg.get("pretrain"))
    ctxnet_tag = ctxnet_cache_tag(cfg, params, pretrain, args.feature_sets[0])
    folder = cache / setting_folder(setting, cfg, args.data)
    windows = instantiate(cfg.data, subjects=cfg.subjects).windows()
    extractors = {name: feature_config(name) for name in args.feature_sets}
    factory = RecognizerFactory({"ctxnet": params})
    # LOSO pretraining (--override pretrain=loso) on every other subject of the dataset,
    # only for the subjects whose CtxNet cells are not in the cache yet.
    loso = None if pretrain is None else LosoFactories(
        factory, pretrain, instantiate(cfg.data, subjects=None),
        instantiate(extractors[args.feature_sets[0]]), protocol.seed, cv=protocol.cv)
    nets, baselines = [], []  # (cache file, features label, SubjectCells)
    for subject in tqdm(windows.subjects, desc=f"{setting}: features", leave=False):
        part = windows.for_subject(subject)
        n_folds = len(outer_folds(part.y, protocol, part.repetition))
        n = min(n_folds, args.folds or n_folds)
        by_features = {name: subject_inputs(instantiate(node), part.X, part.positions())
                       for name, node in extractors.items()}
        for name, inputs in by_features.items():
            baselines += [(folder / f"sklearn_{name}_{classifier}_{n}_{subject}.csv",
                           name, SubjectCells(structure, inputs, part.y,
                                              [(classifier, "octx", f) for f in range(n)],
                                              RecognizerFactory(), subject, part.repetition))
                          for classifier in args.classifiers]
        if args.baselines_only:  # no CtxNet unit, so no pretraining either
            continue
        # CtxNet reads its windows (or these features) from the first feature set's inputs.
        file = folder / f"ctxnet_{ctxnet_tag}_{n}_{subject}.csv"
        nets.append((file, "ctxnet",
                     SubjectCells(structure, by_features[args.feature_sets[0]], part.y,
                                  [("ctxnet", "octx", f) for f in range(n)],
                                  factory if loso is None or file.exists() else loso(subject),
                                  subject, part.repetition)))
    units = nets + baselines
    todo = [u for u in units if not u[0].exists()]
    bar = tqdm(total=sum(len(u[2].cells) for u in units), desc=setting, unit="cell",
               initial=sum(len(u[2].cells) for u in units if u[0].exists()), leave=False)
    found: dict[int, list[dict]] = {i: [] for i in range(len(todo))}

    def persist(i, rows):  # a unit's cache file once all its folds are done
        found[i] += rows
        bar.update(len(rows))
        file, label, part = todo[i]
        model = part.cells[0][0]
        bar.set_postfix_str(f"{model if model == label else f'{model} on {label}'}, "
                            f"{part.subject}")
        if len(found[i]) == len(part.cells):
            frame = pd.DataFrame(sorted(found[i], key=lambda r: r["fold"]))
            atomic_write(file, frame.assign(features=label).to_csv(index=False))
            if label == "ctxnet":
                print(f"  {setting} {part.subject}: CtxNet SqCov "
                      f"{np.mean([r['sqcov'] for r in found[i]]):.3f} "
                      f"({len(part.cells)} folds)", flush=True)

    evaluate_subjects([u[2] for u in todo], protocol, args.n_jobs, on_rows=persist)
    bar.close()
    frames = [pd.read_csv(file).assign(subject=part.subject) for file, _, part in units]
    cells = pd.concat(frames, ignore_index=True).assign(setting=setting)
    return cells, time.perf_counter() - start


def summarise(cells: pd.DataFrame) -> dict:
    """CtxNet against the best (classifier, features) baseline of one setting."""
    net = cells[cells.classifier == "ctxnet"]
    base = cells[cells.classifier != "ctxnet"]
    means = base.groupby(["classifier", "features"])[["sqcov", "zo"]].mean()
    best = means.sqcov.idxmax()
    best_cells = base[(base.classifier == best[0]) & (base.features == best[1])]
    if net.empty:  # --baselines-only
        return {"ranking": means.sort_values("sqcov", ascending=False), "best": best,
                "per_subject": best_cells.groupby("subject").sqcov.mean().rename(
                    f"{best[0].upper()} ({best[1]})").to_frame()}
    errors = 1 - net.sqcov.mean(), 1 - best_cells.sqcov.mean()
    ratio = errors[0] / errors[1] if errors[1] > 0 else (np.inf if errors[0] > 0 else 1.0)
    per_subject = pd.DataFrame({
        "CtxNet": net.groupby("subject").sqcov.mean(),
        f"{best[0].upper()} ({best[1]})": best_cells.groupby("subject").sqcov.mean()})
    return {"cells": len(net), "subjects": net.subject.nunique(),
            "ctxnet": (net.sqcov.mean(), net.zo.mean()), "best": best,
            "baseline": (best_cells.sqcov.mean(), best_cells.zo.mean()), "ratio": ratio,
            "ranking": means.sort_values("sqcov", ascending=False), "per_subject": per_subject,
            "fit_s": net.fit_seconds.mean()}


def timed_params(params: dict) -> dict:
    """The CtxNet parameters of (a): with candidate input sets (``ctxnet_inputs``), which
    only OCtx's inner validation chooses among, the first candidate a window CV enters
    that is no partner (one MLP training)."""
    candidates = entered_candidates(feature_candidates(params.get("features")), None)
    if candidates is None:
        return params
    first = next(c for c in candidates.values() if not c.partner)  # a partner never fits alone
    return {**params, **first.settings, "features": first.extractor, "input_folds": None,
            "input_criterion": "sqcov", "ensemble_inputs": False}


def timing(args) -> float:
    """(a): one MLP network (RCtx binding) on the first outer fold of contraction_intensity S1."""
    cfg = compose_setting("ci-windows", [*args.override, "subjects=[S1]"], args.data)
    structure = BoxStructure.from_dict(cfg.structure)
    protocol = protocol_config(cfg.protocol)
    params = timed_params(network_params(cfg.networks.ctxnet, cfg.encoder, cfg.trainer,
                                         "networks.ctxnet."))
    part = instantiate(cfg.data, subjects=cfg.subjects).windows()
    inputs = subject_inputs(instantiate(cfg.features), part.X, part.positions())
    train, _ = outer_folds(part.y, protocol)[0]
    binding = structure.sample_bindings(1, seed=protocol.seed)[0]
    clf = ctxnet_recognizer("rctx", structure, protocol, binding, **params)
    seconds = []
    for _ in range(3):  # median of 3: the machine is shared
        begin = time.perf_counter()
        clf.fit(inputs[clf.input_kind][train], part.y[train],
                **fit_params(clf, inputs, train))
        seconds.append(time.perf_counter() - begin)
    return float(np.median(seconds))


#: Keys of conf/evaluate.yaml the benchmark never reads, and what takes their place here.
NOT_READ = {"classifiers": "the baselines are --classifiers", "methods": "every cell is OCtx",
            "n_jobs": "the parallel folds are --n-jobs", "out_dir": "the cells go to --cache",
            "report_only": "every run reports from its cache, computing what is missing",
            "correction": "it runs no significance test",
            "alpha": "it runs no significance test"}


def check_overrides(overrides: list[str]) -> list[str]:
    """Refuse overrides of keys the benchmark never reads (they would change nothing);
    the notes to print for ``features`` ones, which reach part (a) and any
    ``${features}`` in a network config but not the baselines' ``--feature-sets``."""
    for override in overrides:
        key = override_key(override)
        if key in NOT_READ:
            raise ValueError(f"--override {override}: the benchmark does not read {key} "
                             f"({NOT_READ[key]}); drop it")
    return [f"note: --override {o} does not change the baselines' feature sets "
            "(--feature-sets, each as conf/features/<name>.yaml); it reaches part (a) and a "
            "network config's ${features} only"
            for o in overrides if override_key(o) == "features"]


def offered_feature_sets() -> list[str]:
    """Every feature set the project offers (``conf/features/``): the goal's baseline is the
    best classifier over all of them, so a set added there joins the default at once."""
    from importlib.resources import files

    return sorted(path.stem for path in Path(str(files("ctxnet.conf"))).glob("features/*.yaml"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settings", default=",".join(SETTINGS))
    parser.add_argument("--feature-sets", default=",".join(offered_feature_sets()),
                        help="the baseline's feature sets (default: all of conf/features/)")
    parser.add_argument("--classifiers", default="svl,svr,nb,nn,rf")
    parser.add_argument("--subjects", default="",
                        help="only these subjects (comma-separated; e.g. development subjects)")
    parser.add_argument("--folds", type=int, default=None, help="first N outer folds only")
    parser.add_argument("--model", default="ctxnet_auto_pattern_min3",
                        help="CtxNet's option of the model group (conf/model/)")
    parser.add_argument("--override", action="append", default=[],
                        help="Hydra override of conf/evaluate.yaml (repeatable)")
    parser.add_argument("--n-jobs", type=int, default=1, help="outer folds in parallel")
    parser.add_argument("--data", default=str(REPO.parent / "shared/data"),
                        help="folder holding contraction_intensity/ and 3dc/")
    parser.add_argument("--cache", default=str(REPO / "outputs/benchmarks/ctxnet"))
    parser.add_argument("--skip-timing", action="store_true")
    parser.add_argument("--baselines-only", action="store_true",
                        help="rank the baselines alone, no CtxNet cells (e.g. a new feature set)")
    args = parser.parse_args()
    args.feature_sets = args.feature_sets.split(",")
    args.classifiers = args.classifiers.split(",")
    args.subjects = [s for s in args.subjects.split(",") if s]
    args.override = [f"model@networks.ctxnet={args.model}", *args.override]
    if args.subjects:  # after the setting's own list (synthetic: A1, A9), so any subject works
        args.override.append(f"subjects=[{','.join(args.subjects)}]")
    if args.folds is not None and args.folds < 1:
        parser.error(f"--folds {args.folds}: give a number of outer folds >= 1, or leave it out "
                     "for all")
    unknown = set(args.settings.split(",")) - set(SETTINGS)
    if unknown:
        parser.error(f"unknown settings {sorted(unknown)}; choose from {sorted(SETTINGS)}")
    try:
        notes = check_overrides(args.override)
    except ValueError as err:
        parser.error(str(err))
    for note in notes:
        print(note, flush=True)
    # Every setting composed before any work: a bad --override fails now, not hours in.
    configs = {setting: compose_setting(setting, args.override, args.data)
               for setting in args.settings.split(",")}
    for cfg in configs.values():
        network_params(cfg.networks.ctxnet, cfg.encoder, cfg.trainer, "networks.ctxnet.")
    cache = Path(args.cache)
    print(f"load average at start: {os.getloadavg()[0]:.1f}", flush=True)
    if not args.skip_timing and not args.baselines_only:
        seconds = timing(args)
        print(f"(a) one MLP training, contraction_intensity S1 fold 0: {seconds:.1f} s "
              f"(<= 30 s: {'met' if seconds <= 30 else 'MISSED'})\n", flush=True)
    rows, all_cells = [], []
    for setting, cfg in configs.items():
        cells, wall = run_setting(setting, cfg, args, cache)
        all_cells.append(cells)
        s = summarise(cells)
        rows.append((setting, s, wall))
        print(f"\n{setting}: baselines by mean OCtx SqCov\n{s['ranking'].round(4).to_string()}")
        print(f"\nper-subject SqCov ({setting})\n{s['per_subject'].round(3).to_string()}\n",
              flush=True)
    # A baselines-only or subset run keeps its own file: cells.csv stays the last full run's.
    name = ("baseline_cells.csv" if args.baselines_only
            else "subset_cells.csv" if args.folds or args.subjects else "cells.csv")
    pd.concat(all_cells, ignore_index=True).to_csv(cache / name, index=False)
    print(f"load average at the end: {os.getloadavg()[0]:.1f}\n")
    if args.baselines_only:
        for setting, s, wall in rows:
            print(f"{setting}: best baseline {s['best'][0].upper()} on {s['best'][1]}, "
                  f"SqCov {s['ranking'].sqcov.iloc[0]:.4f}, {wall / 60:.1f} min")
        return
    print("| setting | cells (subjects) | CtxNet OCtx SqCov / ZO | best scikit-learn OCtx | "
          "SqCov / ZO | error ratio (goal <= 0.7) | CtxNet fit s/cell | wall time |")
    print("|---|---|---|---|---|---|---|---|")
    for setting, s, wall in rows:
        clf, feats = s["best"]
        print(f"| {setting} | {s['cells']} ({s['subjects']}) | {s['ctxnet'][0]:.4f} / "
              f"{s['ctxnet'][1]:.4f} | {clf.upper()} on {feats} | {s['baseline'][0]:.4f} / "
              f"{s['baseline'][1]:.4f} | {s['ratio']:.2f} "
              f"({'met' if s['ratio'] <= 0.7 else 'not met'}) | {s['fit_s']:.1f} | "
              f"{wall / 60:.1f} min |")


if __name__ == "__main__":
    report_user_errors(main)()  # a user's mistake: one line (HYDRA_FULL_ERROR=1: traceback)

"""CtxNet on contraction_intensity: training time per encoder, and OCtx against the baselines.

(a) Training time: subject S1 (6 active classes, all force levels), the first outer fold
    of the protocol (about 380 training windows): one network (RCtx binding, median of 3
    fits) and a whole OCtx fit (selection trainings + the final network), per encoder.
    Target: one MLP training <= 30 s on 2 CPU cores.
(b) All 10 subjects, structure ``signalset3``, the paper's protocol (10 outer folds, 20
    draws, 3 inner folds): CtxNet OCtx mean SqCov / ZO per encoder, with and without LOSO
    pretraining, beside the best scikit-learn OCtx. The scikit-learn numbers come from a
    ``results.csv`` of ``evaluate.py`` (``--baseline``) or are computed here. Goal: CtxNet
    >= best baseline + 0.01 mean SqCov.

CtxNet settings are those of ``conf/`` (``model/ctxnet.yaml``, ``encoder/*.yaml``,
``trainer/default.yaml``); ``--override`` takes Hydra overrides of ``conf/evaluate.yaml``
(e.g. ``networks.ctxnet.n_members=3``). Finished (encoder, pretrain, subject) results are
cached under ``--cache``, so an interrupted run resumes.

    .venv/bin/python -m benchmarks.ctxnet [--quick] [--baseline results.csv] [--n-jobs 2]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

# Run as a script, this file (benchmarks/ctxnet.py) would shadow the package `ctxnet`.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from ctxnet.boxes import BoxStructure
from ctxnet.conf import CONF_DIR
from ctxnet.data import ContractionIntensity
from ctxnet.features import DWTFeatures
from ctxnet.jobs import (
    RecognizerFactory,
    ctxnet_recognizer,
    network_params,
    protocol_config,
)
from ctxnet.models import CtxNetClassifier, loso_pretrain
from ctxnet.protocol import evaluate_subject, outer_folds, subject_inputs

REPO = Path(__file__).resolve().parents[1]
CLASSES = [2, 3, 4, 5, 6, 7]


def settings(encoder: str, overrides: list[str]):
    """CtxNet parameters, LOSO settings and the protocol, composed from ``conf/``."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose("evaluate", [f"encoder={encoder}", *overrides])
        pretrain = compose("train", ["pretrain=loso"]).pretrain
    protocol = protocol_config(cfg.protocol)
    loso = {k: v for k, v in OmegaConf.to_container(pretrain).items() if k != "name"}
    return network_params(cfg.networks.ctxnet, cfg.encoder, cfg.trainer), loso, protocol


def load(root: str, subjects=None):
    windows = ContractionIntensity(root=root, classes=CLASSES, subjects=subjects).windows()
    parts = {s: windows.for_subject(s) for s in windows.subjects}
    inputs = {s: subject_inputs(DWTFeatures(), p.X) for s, p in parts.items()}
    return parts, inputs


def timing(structure, parts, inputs, encoders, overrides) -> list[dict]:
    """(a): one network and one OCtx fit on the first outer fold of the first subject."""
    subject = next(iter(parts))
    y = parts[subject].y
    rows = []
    for encoder in encoders:
        params, _, protocol = settings(encoder, overrides)
        train, _ = outer_folds(y, protocol)[0]
        rctx = structure.sample_bindings(1, seed=protocol.seed)[0]
        row = {"encoder": encoder, "subject": subject, "train_windows": len(train)}
        for method, repeats in (("rctx", 3), ("octx", 1)):
            clf = ctxnet_recognizer(method, structure, protocol, rctx, **params)
            X = inputs[subject][clf.input_kind][train]
            seconds = []
            for _ in range(repeats):  # median of 3: the machine is shared
                start = time.perf_counter()
                clf.fit(X, y[train])
                seconds.append(time.perf_counter() - start)
            row[f"{method}_seconds"] = float(np.median(seconds))
            if method == "rctx":
                row["epochs"] = len(clf.history_)
                row["input"] = "x".join(map(str, X.shape[1:]))
        rows.append(row)
        print(f"  {encoder}: one network {row['rctx_seconds']:.1f} s ({row['epochs']} epochs), "
              f"OCtx fit {row['octx_seconds']:.1f} s", flush=True)
    return rows


def ctxnet_rows(structure, parts, targets, inputs, encoder, pretrain, overrides, folds, n_jobs,
                cache: Path) -> pd.DataFrame:
    """(b): CtxNet OCtx cells of the ``targets`` (cached per subject); ``parts``: LOSO's pool."""
    params, loso, protocol = settings(encoder, overrides)
    # Keyed by what differs from the wrapper's defaults: a new option left at its default
    # does not invalidate earlier results.
    defaults = CtxNetClassifier().get_params()
    changed = {k: v for k, v in params.items() if k not in defaults or defaults[k] != v}
    key = json.dumps([changed, loso if pretrain else None, folds], sort_keys=True, default=str)
    tag = hashlib.blake2b(key.encode(), digest_size=6).hexdigest()
    frames = []
    all_y = np.concatenate([p.y for p in parts.values()])
    all_subjects = np.concatenate([p.subject for p in parts.values()]).astype(str)
    for subject, part in targets.items():
        path = cache / f"ctxnet_{encoder}_{'loso' if pretrain else 'none'}_{tag}_{subject}.csv"
        if path.exists():
            frames.append(pd.read_csv(path))
            continue
        start = time.perf_counter()
        subject_params = dict(params)
        if pretrain:
            kind = CtxNetClassifier(encoder=params["encoder"]).input_kind
            pool = np.concatenate([inputs[s][kind] for s in parts])
            # The target's own windows are in the pool array; loso_pretrain drops them first.
            pre = loso_pretrain(pool, all_y, all_subjects, subject, **{**params, **loso})
            subject_params["pretrained_encoder"] = pre.encoder_state
        cells = [("ctxnet", "octx", f) for f in folds]
        rows = evaluate_subject(structure, inputs[subject], part.y, cells, protocol,
                                RecognizerFactory({"ctxnet": subject_params}), n_jobs=n_jobs,
                                subject=subject, groups=part.repetition)
        frame = pd.DataFrame(rows).assign(subject=subject, encoder=encoder,
                                          pretrain="loso" if pretrain else "none")
        cache.mkdir(parents=True, exist_ok=True)
        frame.to_csv(path, index=False)
        frames.append(frame)
        print(f"  {encoder} pretrain={'loso' if pretrain else 'none'} {subject}: SqCov "
              f"{frame.sqcov.mean():.3f} ZO {frame.zo.mean():.3f} "
              f"({time.perf_counter() - start:.0f} s)", flush=True)
    return pd.concat(frames, ignore_index=True)


def baseline_rows(structure, parts, inputs, classifiers, folds, n_jobs, path,
                  cache) -> pd.DataFrame:
    """scikit-learn OCtx cells: from an evaluate.py results.csv, or computed (cached)."""
    if path:
        frame = pd.read_csv(path)
        frame = frame[(frame.method == "octx") & frame.subject.isin(list(parts))
                      & frame.fold.isin(list(folds))]
        return frame[frame.classifier.isin(classifiers)]
    _, _, protocol = settings("mlp", [])
    frames = []
    for subject, part in parts.items():
        file = cache / f"sklearn_{'-'.join(classifiers)}_{len(folds)}_{subject}.csv"
        if not file.exists():
            cells = [(c, "octx", f) for c in classifiers for f in folds]
            rows = evaluate_subject(structure, inputs[subject]["features"], part.y, cells,
                                    protocol, RecognizerFactory(), n_jobs=n_jobs,
                                    subject=subject, groups=part.repetition)
            cache.mkdir(parents=True, exist_ok=True)
            pd.DataFrame(rows).assign(subject=subject).to_csv(file, index=False)
        frames.append(pd.read_csv(file))
    return pd.concat(frames, ignore_index=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=str(REPO.parent / "shared/data/contraction_intensity"))
    parser.add_argument("--encoders", default="mlp,cnn1d,tcn")
    parser.add_argument("--pretrain", default="none,loso", help="none, loso or both")
    parser.add_argument("--subjects", default=None, help="comma-separated (default: all 10)")
    parser.add_argument("--folds", type=int, default=10, help="outer folds scored (of 10)")
    parser.add_argument("--baseline", default=None, help="results.csv of evaluate.py")
    parser.add_argument("--baseline-classifiers", default="svl,svr,nb,nn,rf")
    parser.add_argument("--override", action="append", default=[],
                        help="Hydra override of conf/evaluate.yaml (repeatable)")
    parser.add_argument("--n-jobs", type=int, default=1, help="outer folds in parallel")
    parser.add_argument("--cache", default=str(REPO / "outputs/benchmarks/ctxnet"))
    parser.add_argument("--skip-timing", action="store_true")
    parser.add_argument("--quick", action="store_true",
                        help="subjects S1,S2, 3 folds, MLP only, no pretraining")
    args = parser.parse_args()
    if args.quick:
        args.subjects, args.folds, args.encoders, args.pretrain = "S1,S2", 3, "mlp", "none"

    structure = BoxStructure.from_yaml(CONF_DIR / "structure" / "signalset3.yaml")
    encoders = args.encoders.split(",")
    subjects = args.subjects.split(",") if args.subjects else None
    # LOSO pretraining needs every subject; the comparison covers the selected ones.
    parts, inputs = load(args.root, None if "loso" in args.pretrain else subjects)
    targets = {s: parts[s] for s in (subjects or parts)}
    folds = list(range(args.folds))
    cache = Path(args.cache)

    if not args.skip_timing:
        print("(a) training time, one outer fold of", next(iter(targets)))
        times = timing(structure, {s: targets[s] for s in list(targets)[:1]}, inputs, encoders,
                       args.override)
        print("\n| encoder | input | train windows | epochs | one network (s) | OCtx fit (s) |")
        print("|---|---|---|---|---|---|")
        for r in times:
            print(f"| {r['encoder']} | {r['input']} | {r['train_windows']} | {r['epochs']} | "
                  f"{r['rctx_seconds']:.1f} | {r['octx_seconds']:.1f} |")
        mlp = [r for r in times if r["encoder"] == "mlp"]
        if mlp:
            verdict = "met" if mlp[0]["rctx_seconds"] <= 30 else "MISSED"
            print(f"\nMLP one fold <= 30 s: {verdict} ({mlp[0]['rctx_seconds']:.1f} s)\n")

    print(f"(b) OCtx on {len(targets)} subject(s), {len(folds)} fold(s) each")
    base = baseline_rows(structure, targets, inputs, args.baseline_classifiers.split(","), folds,
                         args.n_jobs, args.baseline, cache)
    means = base.groupby("classifier")[["sqcov", "zo"]].mean()
    best = means.sqcov.idxmax()
    results = []
    for encoder in encoders:
        for pretrain in args.pretrain.split(","):
            frame = ctxnet_rows(structure, parts, targets, inputs, encoder, pretrain == "loso",
                                args.override, folds, args.n_jobs, cache)
            results.append({"encoder": encoder, "pretrain": pretrain, "sqcov": frame.sqcov.mean(),
                            "zo": frame.zo.mean(), "fit_s": frame.fit_seconds.mean(),
                            "per_subject": frame.groupby("subject").sqcov.mean()})
    print("\nbaseline OCtx means: " + ", ".join(
        f"{c} {r.sqcov:.4f}/{r.zo:.4f}" for c, r in means.sort_values("sqcov").iterrows()))
    print("\n| encoder | pretrain | CtxNet SqCov | CtxNet ZO | best sklearn (" + best.upper()
          + ") SqCov | ZO | delta SqCov | goal (+0.01) | fit s/cell |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in results:
        delta = r["sqcov"] - means.sqcov[best]
        print(f"| {r['encoder']} | {r['pretrain']} | {r['sqcov']:.4f} | {r['zo']:.4f} | "
              f"{means.sqcov[best]:.4f} | {means.zo[best]:.4f} | {delta:+.4f} | "
              f"{'met' if delta >= 0.01 else 'not met'} | {r['fit_s']:.1f} |")
    per = pd.DataFrame({f"{r['encoder']}/{r['pretrain']}": r["per_subject"] for r in results})
    per[best.upper()] = base[base.classifier == best].groupby("subject").sqcov.mean()
    print("\nper-subject SqCov\n")
    print(per.round(3).to_string())


if __name__ == "__main__":
    main()

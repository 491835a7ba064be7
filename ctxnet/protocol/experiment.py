"""The whole comparison behind ``evaluate.py``: every subject x classifier x method x fold.

Results are kept per *cell* (subject, classifier, method, fold), one small JSON file each,
written atomically (temporary file + rename), so an interrupted run loses no finished cell
and a rerun with the same ``out_dir`` skips them. ``run.json`` records the settings that
determine the numbers; resuming with other settings is refused rather than mixing results.
At the end ``results.csv`` (tidy), ``tables.md``, ``tables.tex``, ``ranks.png`` and
``structure.png`` are (re)written from all cells.
"""

from __future__ import annotations

import json
import os
import tempfile
import warnings
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from ctxnet.protocol.cells import check_classes, evaluate_subject, subject_inputs
from ctxnet.protocol.config import ProtocolConfig, check_methods
from ctxnet.protocol.report import rank_plot, render_tables, score_plot
from ctxnet.protocol.stats import check_statistics

COLUMNS = ["dataset", "subject", "classifier", "method", "fold", "sqcov", "zo", "seed",
           "binding", "fit_seconds", "n_evaluations"]


def current_umask() -> int:
    """The process's umask: from /proc on Linux (no race), else by setting it back."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see either nothing or the whole file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(text)
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp makes 0600: give the user's umask
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def flatten(tree, prefix: str = "") -> dict:
    """Nested mappings as ``{"a.b": value}``."""
    if not isinstance(tree, dict):
        return {prefix: tree}
    out = {}
    for key, value in tree.items():
        out.update(flatten(value, f"{prefix}.{key}" if prefix else str(key)))
    return out


def settings_diff(run_file: Path, new: dict, limit: int = 3) -> str:
    """What differs between the settings in ``run_file`` and ``new``: key, old -> new."""
    try:
        old = flatten(json.loads(run_file.read_text()))
    except (OSError, json.JSONDecodeError):
        return "its run.json is unreadable"
    new = flatten(new)
    unset = "<unset>"
    keys = sorted(k for k in old.keys() | new.keys() if old.get(k, unset) != new.get(k, unset))
    shown = [f"{k}: {old.get(k, unset)!r} -> {new.get(k, unset)!r}" for k in keys[:limit]]
    return "; ".join(shown) + (f"; and {len(keys) - limit} more" if len(keys) > limit else "")


class CellStore:
    """Finished cells of one output folder."""

    def __init__(self, out_dir: Path, settings: dict, write: bool = True):
        self.root = Path(out_dir) / "cells"
        run_file = Path(out_dir) / "run.json"
        text = json.dumps(settings, indent=2, sort_keys=True, default=str)
        if run_file.exists() and run_file.read_text() != text:
            raise ValueError(
                f"{run_file}: this out_dir holds results of other settings "
                f"({settings_diff(run_file, json.loads(text))}); choose another out_dir or "
                "delete it to start again"
            )
        if write:  # concurrent jobs of one sweep write the same text: atomic, either wins
            atomic_write(run_file, text)

    def path(self, subject: str, classifier: str, method: str, fold: int) -> Path:
        return self.root / str(subject) / f"{classifier}__{method}__{fold:02d}.json"

    def done(self, subject, classifier, method, fold) -> bool:
        """Whether the cell is finished: a damaged cell file is said, removed, not done."""
        path = self.path(subject, classifier, method, fold)
        if not path.exists():
            return False
        if self.read(path) is None:
            path.unlink(missing_ok=True)
            return False
        return True

    @staticmethod
    def read(path: Path) -> dict | None:
        """The row of a cell file, or None (with a warning naming it) if it is damaged."""
        try:
            row = json.loads(path.read_text())
            problem = (None if isinstance(row, dict) and not set(COLUMNS) - set(row) else
                       f"keys {sorted(set(COLUMNS) - set(row))} missing" if isinstance(row, dict)
                       else "not a JSON object")
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            problem = f"unreadable ({exc})"
        if problem is None:
            return row
        warnings.warn(f"{path}: damaged cell, {problem}; it is not used (a run computes it "
                      "again)", stacklevel=3)
        return None

    def write(self, row: dict) -> None:
        atomic_write(self.path(row["subject"], row["classifier"], row["method"], row["fold"]),
                     json.dumps(row, sort_keys=True))

    def collect(self) -> pd.DataFrame:
        rows = [self.read(p) for p in sorted(self.root.glob("*/*.json"))]
        return pd.DataFrame([r for r in rows if r is not None], columns=COLUMNS)


def planned_folds(protocol: ProtocolConfig, part) -> list[int]:
    """The outer folds of one subject's windows ``part``."""
    return list(range(protocol.n_outer_folds(part.repetition, part.y)))


def run_experiment(source, structure, extractor, *, classifiers, methods, out_dir,
                   protocol: ProtocolConfig, make_recognizer: Callable, known_classifiers,
                   correction="holm", alpha=0.05, n_jobs=1, settings: dict | None = None,
                   progress=True) -> pd.DataFrame:
    """Run (or resume) the comparison and write every output; returns the results frame.

    ``make_recognizer`` gives the recognizer of a cell (see
    :func:`ctxnet.protocol.cells.evaluate_subject`); ``known_classifiers`` are the names it
    answers for, checked with the methods before any work starts. Several processes may
    run disjoint subjects into one ``out_dir`` at once (cells and ``run.json`` are written
    atomically); :func:`report` then builds the outputs from every cell there.
    """
    check_methods(methods, classifiers, known_classifiers)
    check_statistics(correction, alpha)
    windows = source.windows()
    check_classes(windows, structure)
    out = Path(out_dir)
    store = CellStore(out, {**(settings or {}), "protocol": asdict(protocol)})
    folds = {s: planned_folds(protocol, windows.for_subject(s)) for s in windows.subjects}
    plan = {s: [(c, m, f) for c in classifiers for m in methods for f in folds[s]
                if not store.done(s, c, m, f)] for s in windows.subjects}
    total = len(classifiers) * len(methods) * sum(len(f) for f in folds.values())
    # Resumed cells count as done from the start (initial=), not into the rate.
    bar = tqdm(total=total, initial=total - sum(len(todo) for todo in plan.values()),
               desc="cells", unit="cell", disable=not progress)
    for subject, todo in plan.items():
        if not todo:
            continue
        part = windows.for_subject(subject)
        X = subject_inputs(extractor, part.X, part.positions())
        bar.set_postfix(subject=subject)

        def persist(rows, subject=subject):
            for row in rows:
                store.write({"dataset": windows.dataset, "subject": subject, **row})
            bar.update(len(rows))

        evaluate_subject(structure, X, np.asarray(part.y), todo, protocol, make_recognizer,
                         n_jobs=n_jobs, on_rows=persist, subject=subject,
                         groups=np.asarray(part.repetition))
    bar.close()
    results = ordered(store.collect(), windows.subjects, classifiers, methods)
    write_outputs(results, structure, methods, out, correction, alpha, windows.dataset)
    return results


def report(source, structure, *, classifiers, methods, out_dir, protocol: ProtocolConfig,
           correction="holm", alpha=0.05, settings: dict | None = None) -> tuple[pd.DataFrame,
                                                                                 list]:
    """Build results.csv, the tables and plots from the cells in ``out_dir`` (no fitting).

    For a run sharded over processes or cluster jobs. ``run.json`` must hold the same
    settings; the cells the selection plans but ``out_dir`` lacks are returned (and
    printed), the outputs are written from the cells that exist.
    """
    check_statistics(correction, alpha)
    out = Path(out_dir)
    if not (out / "run.json").exists():
        raise ValueError(f"{out}: no run.json, so no comparison was run into this out_dir")
    store = CellStore(out, {**(settings or {}), "protocol": asdict(protocol)}, write=False)
    windows = source.windows()  # the fold plan needs the windows (no features are computed)
    subjects = windows.subjects
    missing = [(s, c, m, f) for s in subjects
               for f in planned_folds(protocol, windows.for_subject(s))
               for c in classifiers for m in methods if not store.done(s, c, m, f)]
    results = store.collect()
    results = results[results.classifier.isin(classifiers) & results.method.isin(methods)]
    if results.empty:
        raise ValueError(f"{out}: no finished cell of classifiers {list(classifiers)} and "
                         f"methods {list(methods)}")
    results = ordered(results.reset_index(drop=True), subjects, classifiers, methods)
    write_outputs(results, structure, methods, out, correction, alpha, source.name)
    return results, missing


def describe_missing(missing: list) -> str:
    """One line per subject with missing cells (``S3: 30 of the planned cells``)."""
    by_subject: dict[str, list] = {}
    for s, c, m, f in missing:
        by_subject.setdefault(s, []).append(f"{c}/{m}/{f}")
    return "\n".join(f"  {s}: {len(cells)} missing ({', '.join(cells[:6])}"
                     f"{', ...' if len(cells) > 6 else ''})" for s, cells in by_subject.items())


def ordered(results: pd.DataFrame, subjects, classifiers, methods) -> pd.DataFrame:
    """Rows in the order of the run: subjects as the source lists them, then the
    configured classifiers and methods (cells of others found in out_dir follow), folds."""
    def rank(values, first):
        order = {v: i for i, v in enumerate(dict.fromkeys([*first, *sorted(set(values))]))}
        return values.map(order)

    key = pd.DataFrame({
        "s": rank(results.subject, subjects), "c": rank(results.classifier, classifiers),
        "m": rank(results.method, methods), "f": results.fold,
    })
    order = key.sort_values(["s", "c", "m", "f"], kind="stable").index
    return results.loc[order].reset_index(drop=True)


def write_outputs(results: pd.DataFrame, structure, methods, out: Path, correction, alpha,
                  dataset: str) -> None:
    """results.csv, tables.md, tables.tex, scores.png, ranks.png and structure.png.

    With one method there is nothing to rank: ranks.png is not drawn (a stale one is
    removed) and a note says so.
    """
    atomic_write(out / "results.csv", results.to_csv(index=False))
    present = [m for m in methods if m in set(results.method)]
    md, tex, ranks = render_tables(results, present, correction, alpha, dataset)
    atomic_write(out / "tables.md", md)
    atomic_write(out / "tables.tex", tex)
    score_plot(results, present, out / "scores.png")
    if len(present) > 1:
        rank_plot(ranks, present, out / "ranks.png")
    else:
        (out / "ranks.png").unlink(missing_ok=True)
        print(f"ranks.png not drawn: one method ({', '.join(present)}), nothing to rank")
    structure.plot(out / "structure.png")

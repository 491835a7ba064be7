"""The whole comparison behind ``evaluate.py``: every subject x classifier x method x fold.

Results are kept per *cell* (subject, classifier, method, fold), one small JSON file each,
written atomically (temporary file + rename), so an interrupted run loses no finished cell
and a rerun with the same ``out_dir`` skips them. ``run.json`` records the ctxnet version
and the settings that determine the numbers, ``cells/<subject>/inputs.json`` a digest of the
subject's windows; resuming with other settings, code or data is refused rather than mixing
results (:mod:`ctxnet.protocol.store`).
At the end ``results.csv`` (tidy), ``tables.md``, ``tables.tex``, ``ranks.png`` and
``structure.png`` are (re)written from all cells.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from ctxnet.data import atomic_write
from ctxnet.protocol.cells import SubjectCells, check_classes, evaluate_subjects, subject_inputs
from ctxnet.protocol.config import ProtocolConfig, check_methods
from ctxnet.protocol.report import rank_plot, render_tables, score_plot
from ctxnet.protocol.stats import check_statistics
from ctxnet.protocol.store import RESULT_COLUMNS, CellStore, OutDirLock, windows_digest


def check_inputs(store: CellStore, windows, write: bool = True) -> None:
    """Every subject's windows against the digest its cells were computed from."""
    for subject in windows.subjects:
        part = windows.for_subject(subject)
        store.check_inputs(subject, windows_digest(part.X, part.y, part.repetition), write)


def planned_folds(protocol: ProtocolConfig, part) -> list[int]:
    """The outer folds of one subject's windows ``part``."""
    return list(range(protocol.n_outer_folds(part.repetition, part.y)))


def plan_cells(store: CellStore, windows, classifiers, methods,
               protocol: ProtocolConfig) -> tuple[dict, int]:
    """The cells still to run, ``{subject: [(classifier, method, fold), ...]}``, and the
    number of cells in the selection (done or not)."""
    folds = {s: planned_folds(protocol, windows.for_subject(s)) for s in windows.subjects}
    plan = {s: [(c, m, f) for c in classifiers for m in methods for f in folds[s]
                if not store.done(s, c, m, f)] for s in windows.subjects}
    return plan, len(classifiers) * len(methods) * sum(len(f) for f in folds.values())


def run_experiment(source, structure, extractor, *, classifiers, methods, out_dir,
                   protocol: ProtocolConfig, make_recognizer: Callable, known_classifiers,
                   correction="holm", alpha=0.05, n_jobs=1, settings: dict | None = None,
                   progress=True, subject_recognizer: Callable | None = None) -> pd.DataFrame:
    """Run (or resume) the comparison and write every output; returns the results frame.

    ``make_recognizer`` gives the recognizer of a cell (see
    :func:`ctxnet.protocol.cells.evaluate_subject`); ``known_classifiers`` are the names it
    answers for, checked with the methods before any work starts.
    ``subject_recognizer(subject, classifiers)``, where given, is the ``make_recognizer`` of
    one subject's cells of those classifiers instead (e.g. networks pretrained on the other
    subjects: ``evaluate.py pretrain=loso``); it is asked only for subjects with cells to
    run, with the classifiers of those cells, in the main process, before the pool starts.
    Several processes may
    run disjoint subjects into one ``out_dir`` at once (cells and ``run.json`` are written
    atomically); :func:`report` then builds the outputs from every cell there.
    """
    check_methods(methods, classifiers, known_classifiers)
    check_statistics(correction, alpha)
    if hasattr(source, "check_validation"):  # a source without the Source base has none
        source.check_validation(protocol.cv)
    windows = source.windows()
    check_classes(windows, structure)
    out = Path(out_dir)
    with OutDirLock(out) as lock:  # held until the outputs are written
        store = lock.guard(lambda alone: CellStore(
            out, {**(settings or {}), "protocol": asdict(protocol)}, alone=alone))
        check_inputs(store, windows)
        plan, total = plan_cells(store, windows, classifiers, methods, protocol)
        if progress:
            print(f"{windows.dataset}: {len(windows.subjects)} subject(s), {len(windows)} "
                  f"windows; {total} cells ({len(classifiers)} classifier(s) x {len(methods)} "
                  f"method(s) x outer folds) -> {out}", flush=True)
        # Resumed cells count as done from the start (initial=), not into the rate.
        bar = tqdm(total=total, initial=total - sum(len(todo) for todo in plan.values()),
                   desc="cells", unit="cell", disable=not progress)
        parts = []
        for subject, todo in plan.items():
            if not todo:
                continue
            part = windows.for_subject(subject)
            # The first call compiles the feature kernels (seconds): the bar says so.
            bar.set_postfix_str(f"subject={subject}, computing features")
            X = subject_inputs(extractor, part.X, part.positions())
            if subject_recognizer is not None:
                bar.set_postfix_str(f"subject={subject}, preparing its recognizers")
            make = (make_recognizer if subject_recognizer is None else
                    subject_recognizer(subject, sorted({c for c, _, _ in todo})))
            parts.append(SubjectCells(structure, X, np.asarray(part.y), todo, make,
                                      subject, np.asarray(part.repetition)))

        def persist(i, rows):
            for row in rows:
                store.write({"dataset": windows.dataset, "subject": parts[i].subject, **row})
            bar.set_postfix(subject=parts[i].subject)
            bar.update(len(rows))

        if parts:  # all subjects' folds in one pool: no worker idles at each subject's end
            bar.set_postfix_str(f"fitting {len(parts)} subject(s)")
            evaluate_subjects(parts, protocol, n_jobs, on_rows=persist)
        bar.close()
        results = ordered(store.collect(), windows.subjects, classifiers, methods)
        write_outputs(results, structure, methods, out, correction, alpha, windows.dataset,
                      protocol)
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
    check_inputs(store, windows, write=False)
    subjects = windows.subjects
    missing = [(s, c, m, f) for s in subjects
               for f in planned_folds(protocol, windows.for_subject(s))
               for c in classifiers for m in methods if not store.done(s, c, m, f)]
    results = store.collect()
    results = results[results.classifier.isin(classifiers) & results.method.isin(methods)
                      & results.subject.astype(str).isin(subjects)]  # the run's selection only
    if results.empty:
        raise ValueError(f"{out}: no finished cell of classifiers {list(classifiers)} and "
                         f"methods {list(methods)}")
    results = ordered(results.reset_index(drop=True), subjects, classifiers, methods)
    write_outputs(results, structure, methods, out, correction, alpha, source.name, protocol)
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
                  dataset: str, protocol: ProtocolConfig) -> None:
    """results.csv, tables.md, tables.tex, scores.png, ranks.png and structure.png.

    results.csv holds the cells' columns with ``cv`` (``protocol.cv``) after ``dataset``, and
    every caption names the validation: a window-CV and a repetition-wise folder side by
    side can be told apart.

    With one method there is nothing to rank: ranks.png is not drawn (a stale one is
    removed) and a note says so.
    """
    present = [m for m in methods if m in set(results.method)]
    # The tables first: a report they refuse leaves the folder's outputs as they were.
    md, tex, ranks = render_tables(results, present, correction, alpha, dataset,
                                   protocol.validation)
    atomic_write(out / "results.csv",
                 results.assign(cv=protocol.cv)[RESULT_COLUMNS].to_csv(index=False))
    atomic_write(out / "tables.md", md)
    atomic_write(out / "tables.tex", tex)
    score_plot(results, present, out / "scores.png")
    if len(present) > 1:
        rank_plot(ranks, present, out / "ranks.png")
    else:
        (out / "ranks.png").unlink(missing_ok=True)
        print(f"ranks.png not drawn: one method ({', '.join(present)}), nothing to rank")
    structure.plot(out / "structure.png")

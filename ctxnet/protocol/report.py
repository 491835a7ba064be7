"""Tables in the paper's format (Markdown and LaTeX) and the rank plot.

Per subject: for each base classifier, mean +- std over folds of SqCov and ZO per method,
with the numbers of the methods it is significantly better than (pairwise Wilcoxon over the
folds, FWER-corrected) or a hyphen. Average ranks: per base classifier, ranks of the
methods' means within each subject (M = best) averaged over subjects, significance from
Wilcoxon tests over the subjects' means; "all" pools every (subject, classifier) block.
Methods are numbered in the order given (1 Plain, 2 RCtx, 3 OCtx, as in the paper).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ctxnet.data import save_png
from ctxnet.protocol.stats import block_ranks, pairwise_tests, significance_marks

CRITERIA = ("sqcov", "zo")
LABELS = {"sqcov": "SqCov", "zo": "ZO", "plain": "Plain", "rctx": "RCtx", "octx": "OCtx",
          "all": "All", "ctxnet": "CtxNet"}


def paper_number(x: float) -> str:
    """``.998`` style: three decimals, the leading zero dropped as in the paper."""
    text = f"{x:.3f}"
    return text[1:] if text.startswith("0") else text


def _label(name: str) -> str:
    return LABELS.get(name, name.upper() if len(name) <= 4 else name)


def subject_cells(results: pd.DataFrame, methods, correction="holm", alpha=0.05) -> pd.DataFrame:
    """One row per (subject, classifier, criterion, method): mean, std, marks.

    The tests are paired over folds: where some cells are missing (a partial report), a
    block uses the folds that every present method has; a block where the present methods
    share no fold is left out with a warning that names it.
    """
    rows = []
    for (subject, clf), part in results.groupby(["subject", "classifier"], sort=False):
        present = {m: set(part.fold[part.method == m]) for m in methods}
        present = {m: f for m, f in present.items() if f}
        common = set.intersection(*present.values()) if present else set()
        if not common:
            warnings.warn(f"subject {subject}, classifier {clf}: its methods share no fold ("
                          + "; ".join(f"{m}: {sorted(f)}" for m, f in present.items())
                          + "), so the tables leave it out; compute the missing cells",
                          stacklevel=2)
            continue
        part = part[part.fold.isin(common)]
        for crit in CRITERIA:
            values = {m: part[part.method == m].sort_values("fold")[crit].to_numpy()
                      for m in methods}
            values = {m: v for m, v in values.items() if len(v)}
            # Numbered as the table's header (1 Plain, 2 RCtx, 3 OCtx), present or not.
            marks = significance_marks(list(methods), pairwise_tests(values, correction, alpha))
            for m, v in values.items():
                rows.append({"subject": subject, "classifier": clf, "criterion": crit,
                             "method": m, "mean": float(v.mean()),
                             "std": float(v.std(ddof=0)), "marks": marks[m]})
    return pd.DataFrame(rows, columns=["subject", "classifier", "criterion", "method", "mean",
                                       "std", "marks"])


def rank_cells(cells: pd.DataFrame, methods, correction="holm", alpha=0.05) -> pd.DataFrame:
    """Average ranks over subjects per classifier, and over all blocks (``classifier='all'``).

    Only blocks (subject, classifier) that hold every method ranked in the row count, as
    in the paired tests; ``n_blocks`` and ``n_subjects`` are the blocks and subjects used
    (a partial report's incomplete blocks are left out, not ranked among fewer methods).
    """
    rows = []
    groups = [(clf, part) for clf, part in cells.groupby("classifier", sort=False)]
    groups.append(("all", cells))
    for clf, part in groups:
        for crit in CRITERIA:
            means = part[part.criterion == crit].pivot_table(
                index=["subject", "classifier"], columns="method", values="mean", sort=False)
            # Ranks over the table's methods (M = best): a classifier lacking one has no row.
            means = means.reindex(columns=list(methods)).dropna()
            if means.empty:
                continue
            ranks = block_ranks(means).mean()
            tests = pairwise_tests({m: means[m].to_numpy() for m in means.columns},
                                   correction, alpha)
            marks = significance_marks(list(methods), tests)
            for m in means.columns:
                rows.append({"classifier": clf, "criterion": crit, "method": m,
                             "rank": float(ranks[m]), "marks": marks[m], "n_blocks": len(means),
                             "n_subjects": means.index.get_level_values("subject").nunique()})
    return pd.DataFrame(rows)


def _grid(frame: pd.DataFrame, methods, cell, extra=None) -> tuple[list[str], list[list[str]]]:
    """Header and rows: one row per classifier, one column per criterion and method, and
    ``extra`` = ``(name, row -> text)`` a last column (e.g. how many subjects a row covers)."""
    header = ["classifier"] + [f"{i + 1} {_label(m)}" for _ in CRITERIA
                               for i, m in enumerate(methods)]
    header += [extra[0]] if extra else []
    body = []
    for clf, part in frame.groupby("classifier", sort=False):
        row = [_label(clf)]
        for crit in CRITERIA:
            for m in methods:
                hit = part[(part.criterion == crit) & (part.method == m)]
                row.append(cell(hit.iloc[0]) if len(hit) else "")
        body.append(row + ([extra[1](part.iloc[0])] if extra else []))
    return header, body


def covered(row) -> str:
    """How many subjects a rank row covers (and blocks, where a row pools classifiers)."""
    n, blocks = int(row["n_subjects"]), int(row["n_blocks"])
    return str(n) if blocks == n else f"{n} ({blocks} blocks)"


def _markdown(title: str, header, body, methods) -> str:
    n = len(methods)
    extra = len(header) - 1 - n * len(CRITERIA)
    top = ("| | " + " | ".join([f"**{_label(c)}**" + " |" * (n - 1) for c in CRITERIA]) + " |"
           + " |" * extra)
    lines = [f"**{title}**", "", top, "|" + "---|" * len(header),
             "| " + " | ".join(header) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines)


LATEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
                 "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
                 "^": r"\textasciicircum{}"}


def latex_text(text: str) -> str:
    """``text`` with LaTeX's special characters escaped (``contraction_intensity``)."""
    return "".join(LATEX_SPECIAL.get(char, char) for char in str(text))


def _latex(title: str, header, body, methods) -> str:
    """The LaTeX table; ``body`` rows hold a text label first, then math-mode cells."""
    title, header = latex_text(title), [latex_text(h) for h in header]
    body = [[latex_text(r[0]), *r[1:]] for r in body]
    n = len(methods)
    extra = len(header) - 1 - n * len(CRITERIA)
    cols = "l" + "l" * (n * len(CRITERIA)) + "r" * extra
    multi = " & ".join([rf"\multicolumn{{{n}}}{{c}}{{{_label(c)}}}" for c in CRITERIA]
                       + [""] * extra)
    lines = [r"\begin{table}[htb]", r"\centering", r"\footnotesize",
             rf"\caption{{{title}}}", rf"\begin{{tabular}}{{{cols}}}",
             rf" & {multi} \\", " & ".join(header) + r" \\", r"\hline"]
    lines += [" & ".join(r) + r" \\" for r in body]
    lines += [r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines)


def render_tables(results: pd.DataFrame, methods, correction="holm", alpha=0.05,
                  dataset: str = "", validation: str = "") -> tuple[str, str, pd.DataFrame]:
    """Markdown and LaTeX tables of a results frame, and the rank frame (for the plot).

    ``validation`` names the validation in every caption (e.g.
    :attr:`ctxnet.protocol.ProtocolConfig.validation`): window CV and repetition-wise
    tables look alike otherwise.
    """
    cells = subject_cells(results, methods, correction, alpha)
    if cells.empty:
        raise ValueError(f"no (subject, classifier) block of {dataset or 'the results'} has a "
                         "fold that every method has: no table can be paired; compute the "
                         "missing cells")
    ranks = rank_cells(cells, methods, correction, alpha)
    md, tex = [], []
    numbering = ", ".join(f"{i + 1} {_label(m)}" for i, m in enumerate(methods))
    under = f", {validation}" if validation else ""
    for subject, part in cells.groupby("subject", sort=False):
        title = (f"Classification quality for {dataset} subject {subject}{under} "
                 f"(methods: {numbering})")
        header, body = _grid(part, methods, lambda r: f"{paper_number(r['mean'])} ± "
                             f"{paper_number(r['std'])}<sub>{r['marks']}</sub>")
        md.append(_markdown(title, header, body, methods))
        _, body_tex = _grid(part, methods, lambda r: f"${paper_number(r['mean'])} \\pm "
                            f"{paper_number(r['std'])}_{{{r['marks']}}}$")
        tex.append(_latex(title, header, body_tex, methods))
    title = (f"Average ranks over {cells.subject.nunique()} subject(s) of {dataset}{under} "
             f"({len(methods)} = best; {correction} correction, alpha {alpha})")
    subjects = ("subjects", covered)  # per row: classifiers may cover different subjects
    header, body = _grid(ranks, methods, lambda r: f"{r['rank']:.3f}<sub>{r['marks']}</sub>",
                         subjects)
    md.append(_markdown(title, header, body, methods))
    _, body_tex = _grid(ranks, methods, lambda r: f"${r['rank']:.3f}_{{{r['marks']}}}$",
                        subjects)
    tex.append(_latex(title, header, body_tex, methods))
    return "\n\n".join(md) + "\n", "\n\n".join(tex) + "\n", ranks


def rank_plot(ranks: pd.DataFrame, methods, path: str | Path) -> Path:
    """Average rank per classifier and method, one panel per criterion (PNG)."""
    fig = Figure(figsize=(10, 3.8))  # no pyplot: no global backend, nothing to close
    axes = fig.subplots(1, len(CRITERIA), sharey=True)
    classifiers = list(dict.fromkeys(ranks.classifier))
    x = np.arange(len(classifiers))
    width = 0.8 / len(methods)
    for ax, crit in zip(np.atleast_1d(axes), CRITERIA, strict=True):
        part = ranks[ranks.criterion == crit]
        for i, m in enumerate(methods):
            values = [part[(part.classifier == c) & (part.method == m)]["rank"].mean()
                      for c in classifiers]
            ax.bar(x + (i - (len(methods) - 1) / 2) * width, values, width, label=_label(m))
        ax.set_xticks(x, [_label(c) for c in classifiers])
        ax.set_title(f"average rank, {_label(crit)}")
        ax.set_ylim(0, len(methods) + 0.3)
        ax.axhline(len(methods), color="grey", lw=0.5)
    np.atleast_1d(axes)[0].set_ylabel(f"rank ({len(methods)} = best)")
    np.atleast_1d(axes)[-1].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    save_png(fig, path, dpi=120)
    return path


def score_plot(results: pd.DataFrame, methods, path: str | Path) -> Path:
    """Mean SqCov and ZO per classifier and method, bars with the spread over folds (PNG).

    The picture to look at first: ranks say little with few subjects (with two, every
    rank is 1, 1.5 or 2), the scores themselves do. Bars: the mean of every subject's folds
    pooled, so under repetition-wise CV a subject with more usable repetitions weighs more
    (the tables average per subject); error bars: one standard deviation of those values.
    """
    fig = Figure(figsize=(10, 3.8))
    axes = fig.subplots(1, len(CRITERIA), sharey=True)
    classifiers = list(dict.fromkeys(results.classifier))
    x = np.arange(len(classifiers))
    width = 0.8 / len(methods)
    for ax, crit in zip(np.atleast_1d(axes), CRITERIA, strict=True):
        for i, m in enumerate(methods):
            part = [results[(results.classifier == c) & (results.method == m)][crit]
                    for c in classifiers]
            ax.bar(x + (i - (len(methods) - 1) / 2) * width, [v.mean() for v in part], width,
                   yerr=[v.std(ddof=0) for v in part], capsize=2, label=_label(m))
        ax.set_xticks(x, [_label(c) for c in classifiers])
        ax.set_title(f"mean {_label(crit)} (bars: SD over folds)")
        ax.set_ylim(0, 1.05)
    np.atleast_1d(axes)[0].set_ylabel("score")
    np.atleast_1d(axes)[-1].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    save_png(fig, path, dpi=120)
    return path

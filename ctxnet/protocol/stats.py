"""Statistics of the paper's comparison: pairwise Wilcoxon tests, FWER correction, ranks.

Tests come from SciPy (``scipy.stats.wilcoxon``) and corrections from statsmodels
(``multipletests``): Holm by default, as the paper says; the authors' experiments used
Hommel, so the method is a parameter. Holm's step-down is computed here
(:func:`holm`, the same values as statsmodels', tested): statsmodels' Holm branch runs a
full garbage collection on every call, about 0.1 s in a process that holds torch, and a
report makes one call per table cell.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pandas as pd
from scipy.stats import rankdata, wilcoxon
from statsmodels.stats.multitest import multipletests

from ctxnet.checks import is_real

#: Decimals the paired values are rounded to before testing and ranking: scores such as ZO
#: are multiples of 1/K, whose floating-point differences and means would otherwise
#: break their ties (and count a zero difference) by the last bit.
DECIMALS = 12

CORRECTIONS = ("holm", "hommel", "bonferroni", "sidak", "holm-sidak", "simes-hochberg",
               "fdr_bh", "fdr_by", "fdr_tsbh", "fdr_tsbky", "fdr_gbs")


def check_statistics(correction, alpha) -> None:
    """Refuse a correction statsmodels does not know and an alpha outside (0, 1).

    Run before any cell is computed, so that a typo never costs a whole comparison.

    >>> check_statistics("holm", 0.05)
    >>> check_statistics("holm", 2)
    Traceback (most recent call last):
    ...
    ValueError: alpha=2: the significance level must be in (0, 1), e.g. 0.05
    """
    if not is_real(alpha) or not 0 < alpha < 1:
        raise ValueError(f"alpha={alpha!r}: the significance level must be in (0, 1), e.g. 0.05")
    if correction not in CORRECTIONS:
        raise ValueError(f"correction={correction!r}: not a multiple-testing correction; "
                         f"choose from {', '.join(CORRECTIONS)}")


def wilcoxon_p(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p-value; 1.0 when the paired values are identical.

    The differences are rounded to :data:`DECIMALS` first, so that equal differences of
    scores (multiples of 1/K) tie and equal scores drop out, as the exact values would.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.shape} vs {b.shape}")
    if np.isnan(a).any() or np.isnan(b).any():
        raise ValueError("a paired value is NaN (a method lacks a fold or block that the "
                         "others have, or a score is missing): pair only finite values")
    d = rounded_differences(a, b)
    if not d.any():
        return 1.0
    return float(wilcoxon(d, zero_method="wilcox", alternative="two-sided").pvalue)


def rounded_differences(a, b) -> np.ndarray:
    """``a - b`` rounded to :data:`DECIMALS`: what the test and its direction rank."""
    return np.round(np.asarray(a, float) - np.asarray(b, float), DECIMALS)


def signed_rank_direction(a: np.ndarray, b: np.ndarray) -> int:
    """Which side the Wilcoxon test leans to: +1 where ``a`` holds the larger sum of signed
    ranks, -1 where ``b`` does, 0 on a tie (zero differences dropped, as in the test).

    The test's direction, not the means': one outlier can lift the mean of the method the
    ranks put below (19 subjects a little ahead, one far behind).

    >>> signed_rank_direction([0.51] * 19 + [0.0], [0.50] * 19 + [1.0])
    1
    """
    d = rounded_differences(a, b)
    d = d[d != 0]
    ranks = rankdata(np.abs(d))
    return int(np.sign(ranks[d > 0].sum() - ranks[d < 0].sum()))


def holm(p: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Holm's step-down correction: rejections at FWER ``alpha`` and adjusted p-values.

    The k-th smallest of m p-values is compared with alpha / (m - k + 1) until the first
    that exceeds it; its adjusted value is the running maximum of (m - k + 1) p, at most 1.

    >>> reject, adjusted = holm(np.array([0.01, 0.04, 0.03]), 0.05)
    >>> reject.tolist(), adjusted.round(2).tolist()
    ([True, False, False], [0.03, 0.06, 0.06])
    """
    p = np.asarray(p, float)
    m = len(p)
    order = np.argsort(p, kind="stable")
    factors = np.arange(m, 0, -1)
    ranked = p[order]
    above = ranked > alpha / factors
    first = int(np.argmax(above)) if above.any() else m
    reject, adjusted = np.empty(m, bool), np.empty(m)
    reject[order] = np.arange(m) < first
    adjusted[order] = np.minimum(np.maximum.accumulate(ranked * factors), 1.0)
    return reject, adjusted


def corrected(p: np.ndarray, alpha: float, correction: str) -> tuple[np.ndarray, np.ndarray]:
    """Rejections and adjusted p-values of ``correction`` (:data:`CORRECTIONS`)."""
    if correction == "holm":
        return holm(p, alpha)
    reject, adjusted, _, _ = multipletests(p, alpha=alpha, method=correction)
    return reject, adjusted


def pairwise_tests(
    values: dict[str, np.ndarray], correction: str = "holm", alpha: float = 0.05
) -> pd.DataFrame:
    """All pairwise Wilcoxon tests between methods, with FWER-corrected p-values.

    Parameters
    ----------
    values : dict method -> paired values (folds, or subjects for aggregated tables)
    correction : a ``statsmodels.stats.multitest.multipletests`` method ("holm", "hommel", ...)
    alpha : significance level

    Returns
    -------
    DataFrame with columns a, b, p, p_adj, significant, better (where significant, the
    method the signed ranks favour, :func:`signed_rank_direction`; else None).
    """
    rows = []
    for a, b in combinations(values, 2):
        rows.append({"a": a, "b": b, "p": wilcoxon_p(values[a], values[b])})
    frame = pd.DataFrame(rows, columns=["a", "b", "p"])
    if frame.empty:
        return frame.assign(p_adj=[], significant=[], better=[])
    reject, p_adj = corrected(frame["p"].to_numpy(), alpha, correction)
    frame["p_adj"] = p_adj
    frame["significant"] = reject
    sides = {1: "a", -1: "b"}
    frame["better"] = [
        getattr(r, sides[side]) if r.significant and (
            side := signed_rank_direction(values[r.a], values[r.b])) else None
        for r in frame.itertuples()
    ]
    return frame


def significance_marks(methods: list[str], tests: pd.DataFrame) -> dict[str, str]:
    """The paper's subscripts: numbers (1-based, in ``methods`` order) of the methods a
    method is significantly better than, or ``-``."""
    number = {m: i + 1 for i, m in enumerate(methods)}
    marks = {}
    for m in methods:
        beaten = sorted(
            number[r.b if r.a == m else r.a]
            for r in tests.itertuples()
            if r.better == m and m in (r.a, r.b)
        )
        marks[m] = ",".join(map(str, beaten)) if beaten else "-"
    return marks


def block_ranks(means: pd.DataFrame) -> pd.DataFrame:
    """Ranks of the methods (columns) within each block (row): M = best, ties averaged
    (means equal to :data:`DECIMALS` tie: the same fold values in another order)."""
    return pd.DataFrame(
        np.vstack([rankdata(np.round(row, DECIMALS)) for row in means.to_numpy()]),
        index=means.index, columns=means.columns,
    )

"""Statistics of the paper's comparison: pairwise Wilcoxon tests, FWER correction, ranks.

Tests come from SciPy (``scipy.stats.wilcoxon``) and corrections from statsmodels
(``multipletests``): Holm by default, as the paper says; the authors' experiments used
Hommel, so the method is a parameter.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pandas as pd
from scipy.stats import rankdata, wilcoxon
from statsmodels.stats.multitest import multipletests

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
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not 0 < alpha < 1:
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
        raise ValueError("paired values hold NaN: a method lacks a fold or block that the "
                         "others have; pair only the ones every method has")
    d = np.round(a - b, DECIMALS)
    if not d.any():
        return 1.0
    return float(wilcoxon(d, zero_method="wilcox", alternative="two-sided").pvalue)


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
    DataFrame with columns a, b, p, p_adj, significant, better (the method with the higher
    mean where significant, else None).
    """
    rows = []
    for a, b in combinations(values, 2):
        rows.append({"a": a, "b": b, "p": wilcoxon_p(values[a], values[b])})
    frame = pd.DataFrame(rows, columns=["a", "b", "p"])
    if frame.empty:
        return frame.assign(p_adj=[], significant=[], better=[])
    reject, p_adj, _, _ = multipletests(frame["p"].to_numpy(), alpha=alpha, method=correction)
    frame["p_adj"] = p_adj
    frame["significant"] = reject
    means = {m: float(np.mean(v)) for m, v in values.items()}
    frame["better"] = [
        (r.a if means[r.a] > means[r.b] else r.b if means[r.b] > means[r.a] else None)
        if r.significant else None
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

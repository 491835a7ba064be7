"""What a user of the prosthesis asks of a replay: success, misses, movements at rest.

:func:`summary_table` turns the per-sequence rows of a replay
(:func:`ctxnet.online.simulate.score_outcome`) into one row per force level and overall:

- task success: sequences performed exactly as intended;
- missed contractions: attempts the prosthesis did not act on (no onset, vetoed or
  rejected), with the one-sided 95 % Clopper-Pearson upper bound; the detector's own
  misses (no onset) beside them;
- false movements per minute of rest: state changes whose segment overlaps no contraction,
  with the one-sided 95 % Poisson upper bound (0 events in 6 minutes of rest still allows
  about 0.5 per minute); vetoed onsets at rest per minute (the veto's work);
- decision latency (median and 99th percentile) and detection delay.

:func:`plot_tradeoff` draws a sensitivity sweep: missed Light contractions against false
movements per minute, the shipped setting marked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from ctxnet.data import save_png

CONFIDENCE = 0.95


def poisson_upper(count: int, exposure: float, confidence: float = CONFIDENCE) -> float:
    """One-sided upper bound of a Poisson rate (``count`` events in ``exposure`` units)."""
    if exposure <= 0:
        return float("nan")
    return float(stats.chi2.ppf(confidence, 2 * (count + 1)) / 2 / exposure)


def binomial_upper(count: int, n: int, confidence: float = CONFIDENCE) -> float:
    """One-sided Clopper-Pearson upper bound of a proportion (``count`` of ``n``)."""
    if n <= 0:
        return float("nan")
    if count >= n:
        return 1.0
    return float(stats.beta.ppf(confidence, count + 1, n - count))


def summarise_rows(part: pd.DataFrame, latencies: pd.Series) -> dict:
    """The report of one group of per-sequence rows (see the module docstring)."""
    attempts = int(part.n_contractions.sum())
    missed = int(part.not_acted.sum())
    minutes = float(part.rest_seconds.sum()) / 60.0
    false = int(part.false_movements.sum())
    return {
        "sequences": len(part),
        "task_success": float(part.success.mean()),
        "contractions": attempts,
        "missed": missed / attempts if attempts else float("nan"),
        "missed_upper95": binomial_upper(missed, attempts),
        "no_onset": float(part.missed.sum()) / attempts if attempts else float("nan"),
        "rest_minutes": minutes,
        "false_movements": false,
        "false_per_min": false / minutes if minutes else float("nan"),
        "false_per_min_upper95": poisson_upper(false, minutes),
        "vetoed_rest_per_min": float(part.vetoed_rest.sum()) / minutes if minutes else np.nan,
        "latency_median_ms": float(latencies.median()) if len(latencies) else float("nan"),
        "latency_p99_ms": float(latencies.quantile(0.99)) if len(latencies) else float("nan"),
        # The median over sequences of each sequence's median (every sequence weighs the same).
        "detection_delay_ms": float(part.median_detection_delay_ms.median()),
    }


def summary_table(results: pd.DataFrame, events: pd.DataFrame) -> pd.DataFrame:
    """One row per force level (in the order they appear) and ``all``."""
    timed = events[events.kind.isin(["decision", "rejected", "vetoed"])
                   & events.latency_ms.notna()] if len(events) else events
    rows = []
    forces = list(dict.fromkeys(results.force))
    for force in [*forces, "all"] if len(forces) > 1 else ["all"]:
        part = results if force == "all" else results[results.force == force]
        lat = timed.latency_ms if force == "all" else timed[timed.force == force].latency_ms
        rows.append({"force": force, **summarise_rows(part, lat)})
    return pd.DataFrame(rows)


def to_markdown(table: pd.DataFrame) -> str:
    """The summary as a Markdown table."""
    lines = ["| force | sequences | task success | missed contractions (95 % upper) | "
             "no onset | false movements / min rest (95 % upper) | vetoed onsets / min rest | "
             "decision latency median / p99 (ms) | detection delay (ms) |",
             "|" + "---|" * 9]
    for r in table.itertuples():
        lines.append(
            f"| {r.force} | {r.sequences} | {r.task_success:.1%} | {r.missed:.1%} "
            f"({r.missed_upper95:.1%}) | {r.no_onset:.1%} | {r.false_per_min:.2f} "
            f"({r.false_per_min_upper95:.2f}) | {r.vetoed_rest_per_min:.2f} | "
            f"{r.latency_median_ms:.1f} / {r.latency_p99_ms:.1f} | {r.detection_delay_ms:.0f} |")
    return "\n".join(lines) + "\n"


def plot_tradeoff(sweep: pd.DataFrame, path, *, shipped: str, weakest: str | None,
                  targets: tuple[float, float] | None = (0.05, 0.5)) -> Path:
    """Missed contractions of the ``weakest`` force against false movements per minute.

    ``sweep`` has one summary row (:func:`summary_table`) per force and ``detector``
    setting (labels ``on=<ratio>`` are joined in the order of their ratio); ``shipped``
    names the shipped setting (a star). False movements count all rest; ``targets``
    (missed fraction, false movements per minute) are drawn as dashed lines.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    level = weakest if weakest in set(sweep.force) else "all"
    missed = sweep[sweep.force == level].set_index("detector").missed
    false = sweep[sweep.force == "all"].set_index("detector").false_per_min
    points = pd.DataFrame({"missed": 100 * missed, "false": false}).dropna()

    def ratio(label: str) -> float:
        return float(label.split("=")[1]) if label.startswith("on=") else np.inf

    fixed = points.loc[sorted((d for d in points.index if d.startswith("on=")), key=ratio)]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(fixed.false, fixed.missed, "o-", color="tab:blue", label="fixed onset ratio")
    for label, r in fixed.iterrows():
        ax.annotate(label, (r.false, r.missed), textcoords="offset points", xytext=(4, 4),
                    fontsize=8)
    if shipped in points.index:
        ax.plot(points.false[shipped], points.missed[shipped], "*", color="tab:red",
                markersize=15, label=f"shipped ({shipped})", zorder=3)
    if targets is not None:
        ax.axhline(100 * targets[0], color="0.4", ls="--", lw=0.8)
        ax.axvline(targets[1], color="0.4", ls="--", lw=0.8, label="targets")
    ax.set_xlabel("false movements per minute of rest (all forces)")
    ax.set_ylabel(f"missed contractions, {level} (%)")
    ax.set_title("Detector sensitivity: misses against movements at rest")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    save_png(fig, path, dpi=120)
    plt.close(fig)
    return path

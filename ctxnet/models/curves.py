"""Training curves of a CtxNet fit as a PNG: every stage, integer epoch ticks."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ctxnet.data import save_png


def plot_curve(history, path, title: str = "", best_epoch: int | None = None) -> Path:
    """Training curves (loss and accuracy per epoch, train and validation) as a PNG.

    ``history`` is one training's epochs (a list of dicts) or every stage of a fit by name
    (``CtxNetClassifier.stage_histories_``: ``pretrain``, ``select0``..., ``final``), each
    stage drawn in its own colour, training solid and validation dashed; ``best_epoch``
    (the final network's kept weights) is marked by a dotted line. Epoch ticks are integers.
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    stages = history if isinstance(history, dict) else {"final": history}
    path = Path(path)
    fig = Figure(figsize=(10, 3.6))  # no pyplot: no global backend, nothing to close
    axes = fig.subplots(1, 2)
    for ax, metric in zip(axes, ("loss", "acc"), strict=True):
        for colour, (stage, rows) in enumerate(stages.items()):
            epochs = [row["epoch"] for row in rows]
            for split, style in (("train", "-"), ("val", "--")):
                values = [row.get(f"{split}_{metric}", np.nan) for row in rows]
                if np.isfinite(values).any():  # a one-epoch stage is a point: a marker
                    ax.plot(epochs, values, style, color=f"C{colour % 10}",
                            label=f"{stage} {split}", marker="o" if len(rows) == 1 else None)
        if best_epoch is not None:
            ax.axvline(best_epoch, color="grey", linestyle=":", label="final: kept")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        last = max((row["epoch"] for rows in stages.values() for row in rows), default=0)
        ax.set_xlim(-0.5, max(last, 1) + 0.5)  # one epoch alone: still whole-number ticks
        ax.set_xlabel("epoch")
        ax.set_ylabel(metric)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.suptitle(f"{title}\nstages: {', '.join(stages)}" if title else
                 f"stages: {', '.join(stages)}")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    save_png(fig, path, dpi=110)
    return path

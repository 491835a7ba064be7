"""Timeline figure of one replay: envelope, detected segments, decisions, box state."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ctxnet.data import save_png
from ctxnet.online.events import DECISION, OFFSET, REJECTED, TIMEOUT, VETOED
from ctxnet.online.simulate import first_overlap


def wrong_decisions(outcome, intended) -> set[int]:
    """Indices (into ``outcome.events``) of decisions that were not the intended step.

    A decision is right when its segment overlaps a contraction of step k (an early onset
    in the rest before included, as :func:`ctxnet.online.simulate.score_outcome` counts it)
    and it made the intended (box, movement) of step k; one of rest only is always wrong.
    """
    wrong = set()
    for i, e in enumerate(outcome.events):
        if e.kind != DECISION:
            continue
        k = first_overlap(e.start, e.stop, outcome.contractions)
        step = None if k is None else outcome.contractions[k][2]
        if step is None or (e.box, e.movement) != tuple(intended[step]):
            wrong.add(i)
    return wrong


def plot_timeline(controller, outcome, path, title: str | None = None,
                  intended=None) -> Path:
    """Write the timeline of ``outcome`` (performed with ``keep_signal``) to ``path`` (PNG).

    ``controller`` gives the sampling rate, the structure and the rejection threshold;
    the envelope and thresholds are the outcome's own (as they were during the replay).
    ``intended`` (the (box, movement) of each step) marks wrong decisions in red.

    Top: the envelope against the (adaptive) onset/offset thresholds, true contractions
    shaded, recorded segments (onset to offset/timeout) as bars. Middle: the decisions
    with their movements and confidences (wrong ones red; rejections and vetoes as
    crosses). Bottom: the open box. Legends sit right of the axes, clear of the data.
    """
    if outcome.envelope is None:
        raise ValueError("the outcome has no signal: perform it with keep_signal=True")
    fs = controller.fs
    structure = controller.recognizer.bound_.structure
    env = outcome.envelope
    t = np.arange(env.size) / fs
    fig = Figure(figsize=(12, 7))  # no pyplot: no global backend, nothing to close
    ax_env, ax_dec, ax_box = fig.subplots(3, 1, sharex=True,
                                          gridspec_kw={"height_ratios": [3, 2, 2]})
    on, off = (np.broadcast_to(np.asarray(v, float), env.shape) for v in outcome.thresholds)
    for begin, end, *_ in outcome.contractions:
        ax_env.axvspan(begin / fs, end / fs, color="0.88", lw=0)
    ax_env.plot(t, env, color="k", lw=0.8)
    ax_env.plot(t, on, color="tab:red", ls="--", lw=0.8)
    ax_env.plot(t, off, color="tab:blue", ls="--", lw=0.8)
    for e in outcome.events:
        if e.kind in (OFFSET, TIMEOUT):
            ax_env.axvspan(e.start / fs, e.stop / fs, ymin=0.92, ymax=1.0,
                           color="tab:orange" if e.kind == TIMEOUT else "tab:green", lw=0)
    ax_env.set_yscale("log")
    # The filters start from zero: keep the scale on rest and contractions.
    top = max(float(env.max()) if env.size else 0.0, float(on.max()) if on.size else 1.0)
    ax_env.set_ylim(0.3 * (float(off.min()) if off.size else 1.0), 1.5 * top)
    ax_env.set_ylabel("envelope")
    ax_env.legend(handles=[
        Line2D([], [], color="k", lw=0.8, label="envelope"),
        Line2D([], [], color="tab:red", ls="--", lw=0.8, label="onset threshold"),
        Line2D([], [], color="tab:blue", ls="--", lw=0.8, label="offset threshold"),
        Patch(color="0.88", label="true contraction"),
        Patch(color="tab:green", label="segment (offset)"),
        Patch(color="tab:orange", label="segment (timeout)")],
        loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    ax_env.set_title(title or "replay", fontsize=9)

    wrong = wrong_decisions(outcome, intended) if intended is not None else set()
    for i, e in enumerate(outcome.events):
        if e.kind == DECISION:
            color = "tab:red" if i in wrong else "tab:green"
            ax_dec.plot(e.time, e.confidence, "o", color=color)
            ax_dec.annotate(e.movement, (e.time, e.confidence), fontsize=7, rotation=30,
                            xytext=(3, 3), textcoords="offset points", color=color)
        elif e.kind in (REJECTED, VETOED):
            ax_dec.plot(e.time, e.confidence or 0.0, "x",
                        color="tab:purple" if e.kind == VETOED else "tab:red")
    ax_dec.legend(handles=[
        Line2D([], [], marker="o", ls="", color="tab:green", label="right decision"),
        Line2D([], [], marker="o", ls="", color="tab:red", label="wrong decision"),
        Line2D([], [], marker="x", ls="", color="tab:red", label="rejected"),
        Line2D([], [], marker="x", ls="", color="tab:purple", label="vetoed (p rest)")],
        loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    if controller.reject_below > 0:
        ax_dec.axhline(controller.reject_below, color="tab:red", ls=":", lw=0.8)
    ax_dec.set_ylim(0, 1.15)
    ax_dec.set_ylabel("confidence")

    times, boxes = [0.0], [0]
    for e in outcome.events:
        if e.state and e.state[-1] != boxes[-1]:
            times.append(e.time)
            boxes.append(e.state[-1])
    times.append(t[-1] if t.size else 0.0)
    ax_box.step(times, [*boxes, boxes[-1]], where="post", color="tab:purple")
    ax_box.set_yticks(range(len(structure.boxes)), [b.name for b in structure.boxes], fontsize=7)
    ax_box.set_ylabel("open box")
    ax_box.set_xlabel("time (s)")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_png(fig, path, dpi=120)
    return path

"""Timeline figure of one replay: envelope, detected segments, decisions, box state."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ctxnet.online.events import DECISION, OFFSET, REJECTED, TIMEOUT


def plot_timeline(controller, outcome, path, title: str | None = None) -> Path:
    """Write the timeline of ``outcome`` (performed with ``keep_signal``) to ``path`` (PNG).

    ``controller`` gives the sampling rate, the structure and the rejection threshold;
    the envelope and thresholds are the outcome's own (as they were during the replay).

    Top: the envelope against the onset/offset thresholds, true contractions in grey,
    recorded segments (onset to offset/timeout) in colour. Middle: the decisions with
    their movements and confidences (rejections as crosses). Bottom: the open box.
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
    on, off = outcome.thresholds
    for begin, end, *_ in outcome.contractions:
        ax_env.axvspan(begin / fs, end / fs, color="0.88", lw=0)
    ax_env.plot(t, env, color="k", lw=0.8, label="envelope")
    ax_env.axhline(on, color="tab:red", ls="--", lw=0.8, label="onset threshold")
    ax_env.axhline(off, color="tab:blue", ls="--", lw=0.8, label="offset threshold")
    for e in outcome.events:
        if e.kind in (OFFSET, TIMEOUT):
            ax_env.axvspan(e.start / fs, e.stop / fs, ymin=0.92, ymax=1.0,
                           color="tab:orange" if e.kind == TIMEOUT else "tab:green", lw=0)
    ax_env.set_yscale("log")
    # The filters start from zero: keep the scale on rest and contractions.
    ax_env.set_ylim(0.3 * off, 1.5 * max(float(env.max()) if env.size else on, on))
    ax_env.set_ylabel("envelope (x rest)")
    ax_env.legend(loc="upper left", fontsize=7, ncol=3, framealpha=0.9)
    ax_env.set_title(title or "replay", fontsize=9)

    for e in outcome.events:
        if e.kind == DECISION:
            ax_dec.plot(e.time, e.confidence, "o", color="tab:green")
            ax_dec.annotate(e.movement, (e.time, e.confidence), fontsize=7, rotation=30,
                            xytext=(3, 3), textcoords="offset points")
        elif e.kind == REJECTED:
            ax_dec.plot(e.time, e.confidence or 0.0, "x", color="tab:red")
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
    fig.savefig(path, dpi=120)
    return path

"""Replay of real recordings through the online controller.

``python -m ctxnet.jobs.replay data=contraction_intensity structure=signalset3 ...``
(config ``conf/replay.yaml``). For every subject and every held-out repetition, the
context recognizer is fitted on the windows of the subject's *other* repetitions, the
detector is calibrated on their rest recordings, and each movement sequence of the
protocol (:func:`ctxnet.criteria.sequences.movement_sequences`) is performed, at each
force level, by a simulated user (:mod:`ctxnet.online.simulate`): the held-out
repetition's recording of each step's bound class, separated by pieces of the same
repetition's real rest ("No Movement") recording. A contraction the prosthesis did not
act on (rejected or missed) is tried again, up to ``replay.max_attempts`` times, with the
same recording started ``retry_shift_s`` later (other windows of the same contraction).

Writes to ``out_dir``: ``replay.csv`` (one row per subject x repetition x force x
sequence), ``events.csv`` (every event), ``summary.md`` (per force level) and
``timeline.png`` (one replay, see :mod:`ctxnet.online.timeline`).
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import hydra
import numpy as np
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from ctxnet.boxes import BoxStructure
from ctxnet.criteria import format_sequence, movement_sequences, step_classes
from ctxnet.data import ms_to_samples, window_recordings
from ctxnet.online import Controller
from ctxnet.online.simulate import perform_sequence, score_outcome
from ctxnet.online.timeline import plot_timeline
from ctxnet.recognizers import ContextRecognizer

CALIBRATIONS = ("session", "training")


def load_sources(cfg) -> tuple[list, list[int], list[str], list]:
    """Active recordings (the recognizer's classes) and rest recordings (``rest_class``)."""
    classes = [str(c) for c in (cfg.data.classes or [])]
    if str(cfg.rest_class) in classes:
        raise ValueError(f"rest_class={cfg.rest_class} is also in data.classes={classes}: the "
                         "rest class is streamed as rest, not recognised")
    recs, labels, names = instantiate(cfg.data).recordings()
    rest, _, _ = instantiate(cfg.data, classes=[cfg.rest_class]).recordings()
    return recs, labels, names, rest


def fit_controller(cfg, structure, train, train_labels, names, rest_train, fs) -> Controller:
    """Recognizer on the training recordings' windows, controller calibrated on their rest.

    With ``replay.calibration=session`` the calibration is replaced, per force level, by
    one on the first ``calibration_s`` of the held-out repetition's own rest recording
    (the prosthesis calibrating at the start of a session); the rest streamed between
    contractions is then cut from the remainder only.
    """
    settings = OmegaConf.to_container(cfg.online.controller, resolve=True)
    step = settings["step_ms"]
    windows = window_recordings(train, train_labels, names,
                                ms_to_samples(settings["window_ms"], fs),
                                None if step is None else ms_to_samples(step, fs))
    if cfg.recognizer is None:
        recognizer = ContextRecognizer(structure, base_estimator=instantiate(cfg.classifier),
                                       binding=cfg.binding, random_state=cfg.seed)
    else:  # e.g. CtxNet: any estimator with the state machine, given the structure
        recognizer = instantiate(cfg.recognizer, structure=structure.to_dict(),
                                 binding=cfg.binding, random_state=cfg.seed)
    extractor = None
    if getattr(recognizer, "input_kind", "features") == "features":
        extractor = instantiate(cfg.features).fit(windows.X)
        recognizer.fit(extractor.transform(windows.X), windows.y)
    else:
        recognizer.fit(windows.X, windows.y)
    controller = Controller(recognizer, extractor, fs=fs, **settings,
                            detector=OmegaConf.to_container(cfg.online.detector, resolve=True))
    return controller.calibrate([r.signal for r in rest_train])


def _selected(value, available):
    return list(available) if value is None else [v for v in available if str(v) in
                                                   {str(x) for x in value}]


def _rest_pieces(signals: list[np.ndarray], length: int, rng: np.random.Generator):
    """Endless pieces of ``length`` samples cut at random from real rest recordings."""
    def piece() -> np.ndarray:
        x = signals[rng.integers(len(signals))]
        if x.shape[0] <= length:
            return x
        start = int(rng.integers(x.shape[0] - length + 1))
        return x[start:start + length]
    return piece


def replay_subject(cfg, structure, subject, recs, labels, names, rest, want_timeline):
    """Rows, events and the timeline replay (the first that ``want_timeline`` accepts)."""
    fs = recs[0].fs
    mine = [(r, y) for r, y in zip(recs, labels, strict=True) if r.subject == subject]
    rest_mine = [r for r in rest if r.subject == subject]
    sequences = movement_sequences(structure)
    seq_ids = _selected(cfg.replay.sequences, range(len(sequences)))
    rows, events, timeline = [], [], None
    trials = list(dict.fromkeys(r.trial for r, _ in mine))
    for trial in _selected(cfg.replay.trials, trials):
        train = [(r, y) for r, y in mine if r.trial != trial]
        controller = fit_controller(cfg, structure, [r for r, _ in train], [y for _, y in train],
                                    names, [r for r in rest_mine if r.trial != trial], fs)
        binding = controller.recognizer.binding_
        test = {(r.force, y): r.signal for r, y in mine if r.trial == trial}
        test_rest = defaultdict(list)
        for r in rest_mine:
            if r.trial == trial:
                test_rest[r.force].append(r.signal)
        forces = list(dict.fromkeys(f for f, _ in test))
        for force in _selected(cfg.replay.forces, forces):
            streamed = test_rest[force]
            if not streamed:
                raise ValueError(f"{subject}: no rest recording (rest_class={cfg.rest_class}) "
                                 f"of repetition {trial} at force {force}")
            if cfg.replay.calibration == "session":
                # Calibrate on the start of this session's rest, stream the remainder.
                n_cal = int(round(cfg.replay.calibration_s * fs))
                controller.calibrate([x[:n_cal] for x in streamed])
                streamed = [x[n_cal:] for x in streamed]
            shift = int(round(cfg.replay.retry_shift_s * fs))
            for s in seq_ids:
                seq = sequences[s]
                classes = step_classes(structure, seq, binding)
                rng = np.random.default_rng([cfg.seed, s, *map(ord, f"{subject}{trial}{force}")])
                keep = (timeline is None and want_timeline is not None
                        and want_timeline(subject, trial, force, s))

                def recording(k, attempt, c=classes, f=force, t=test, shift=shift):
                    # A retry is the same held-out recording, later in the contraction.
                    return t[(f, int(c[k]))][attempt * shift:]

                outcome = perform_sequence(
                    controller, len(seq), recording,
                    _rest_pieces(streamed, int(round(cfg.replay.rest_s * fs)), rng),
                    chunk=max(1, int(round(cfg.replay.chunk_ms * fs / 1000.0))),
                    max_attempts=int(cfg.replay.max_attempts), keep_signal=keep)
                intended = [(step.box, step.movement) for step in seq]
                key = {"subject": subject, "trial": trial, "force": force, "sequence": s}
                deepest = max((step.box for step in seq), key=lambda b: structure.boxes[b].order)
                rows.append({**key, "path": structure.boxes[deepest].name,
                             "binding": "-".join(map(str, binding)),
                             **score_outcome(outcome, intended, fs)})
                events += [{**key, **e.to_dict()} for e in outcome.events]
                if keep:
                    timeline = (controller, outcome, seq, key)
    return rows, events, timeline


def summarise(results: pd.DataFrame, events: pd.DataFrame) -> str:
    """Markdown summary per force level (and overall)."""
    lat = events[events.kind.isin(["decision", "rejected"]) & events.latency_ms.notna()]
    lines = ["| force | sequences | task success | false activations / min rest | "
             "rejected / contraction | missed / contraction | latency median / p99 (ms) | "
             "detection delay (ms) | response (ms) |", "|" + "---|" * 9]
    groups = [(f, results[results.force == f], lat[lat.force == f]) for f in results.force.unique()]
    for force, part, lp in [*groups, ("all", results, lat)]:
        contractions = part.n_contractions.sum()
        lines.append(
            f"| {force} | {len(part)} | {part.success.mean():.1%} | "
            f"{part.false_activations.sum() / (part.rest_seconds.sum() / 60):.2f} | "
            f"{part.n_rejected.sum() / contractions:.1%} | "
            f"{part.missed.sum() / contractions:.1%} | "
            f"{lp.latency_ms.median():.2f} / {lp.latency_ms.quantile(0.99):.2f} | "
            f"{part.median_detection_delay_ms.median():.0f} | "
            f"{part.median_response_ms.median():.0f} |")
    return "\n".join(lines) + "\n"


def run_replay(cfg: DictConfig) -> pd.DataFrame:
    """The whole replay (see the module docstring); returns the per-sequence results."""
    if cfg.replay.calibration not in CALIBRATIONS:
        raise ValueError(f"replay.calibration must be one of {CALIBRATIONS}, not "
                         f"{cfg.replay.calibration!r}")
    structure = BoxStructure.from_dict(cfg.structure)
    recs, labels, names, rest = load_sources(cfg)
    if len(names) != structure.n_classes:
        raise ValueError(f"data.classes selects {len(names)} classes {names}, structure "
                         f"{structure.name!r} has {structure.n_classes}")
    pick = cfg.replay.timeline
    sequences = movement_sequences(structure)
    # By default the longest sequence: it shows the deepest boxes.
    show = pick.sequence if pick.sequence is not None else max(
        _selected(cfg.replay.sequences, range(len(sequences))), key=lambda s: len(sequences[s]))

    def want(subject, trial, force, seq):
        return all(v is None or str(v) == str(got) for v, got in
                   ((pick.subject, subject), (pick.trial, trial), (pick.force, force),
                    (show, seq)))

    rows, events, timeline = [], [], None
    for subject in dict.fromkeys(r.subject for r in recs):
        r, e, t = replay_subject(cfg, structure, subject, recs, labels, names, rest,
                                 want if timeline is None else None)
        rows, events, timeline = rows + r, events + e, timeline or t
    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results, event_frame = pd.DataFrame(rows), pd.DataFrame(events)
    results.to_csv(out / "replay.csv", index=False)
    event_frame.to_csv(out / "events.csv", index=False)
    (out / "summary.md").write_text(summarise(results, event_frame))
    if timeline is not None:
        controller, outcome, seq, key = timeline
        title = (f"{key['subject']} repetition {key['trial']} {key['force']}: "
                 f"{format_sequence(seq)}")
        plot_timeline(controller, outcome, out / "timeline.png", title=title)
    return results


@hydra.main(version_base="1.3", config_path="pkg://ctxnet.conf", config_name="replay")
def main(cfg: DictConfig) -> None:
    results = run_replay(cfg)
    print((Path(cfg.out_dir) / "summary.md").read_text())
    print(f"{len(results)} sequences; results: {cfg.out_dir}/replay.csv, events.csv, "
          "summary.md, timeline.png")


if __name__ == "__main__":
    main()

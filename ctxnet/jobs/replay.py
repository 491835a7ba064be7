"""Replay of real recordings through the online controller, on every subject.

``python -m ctxnet.jobs.replay [data=threedc] [subjects=[S1]] [replay.sweep=[1.5,2,3]]``
(config ``conf/replay.yaml``, dataset settings ``conf/replay_data/``). For every subject
and every held-out repetition, everything the controller knows comes from the subject's
*other* repetitions: the context recognizer is fitted on their windows, the detector is
calibrated on their rest recordings, its onset threshold (with ``replay.thresholds=chosen``;
the default ``fixed`` keeps ``online.detector``'s) is chosen on their contractions
(:func:`ctxnet.online.thresholds.choose_on_ratio`) and the rest veto
(:class:`ctxnet.online.veto.RestVeto`) is fitted on their rest against their
contractions. Then each movement sequence of the protocol
(:func:`ctxnet.criteria.sequences.movement_sequences`) is performed, at each force level,
by a simulated user (:mod:`ctxnet.online.simulate`): the held-out repetition's recording
of each step's bound class, separated by pieces of the same repetition's real rest
recording, which the controller has never seen. A contraction the prosthesis did not act
on is tried again, up to ``replay.max_attempts`` times, with the same recording started
``retry_shift_s`` later. A held-out repetition lacking a usable recording of some class
(e.g. one shorter than a window) is skipped with a warning that names it.
``replay.sweep`` adds fixed onset ratios, streamed with the same
fitted controllers, for the sensitivity trade-off.

Writes to ``out_dir``: ``replay.csv`` (one row per subject x repetition x force x sequence
x detector setting), ``events.csv``, ``summary.csv`` / ``summary.md`` (per force level and
overall, :mod:`ctxnet.online.report`), ``thresholds.csv`` (the chosen settings),
``timeline.png`` (one replay, wrong decisions marked), ``structure.png`` (the box tree
with that replay's binding) and, with a sweep, ``tradeoff.png``. Nothing is written before every
replay has run.
"""

from __future__ import annotations

import warnings
from collections import defaultdict
from pathlib import Path

import hydra
import numpy as np
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm.auto import tqdm

from ctxnet.boxes import BoxStructure
from ctxnet.criteria import format_sequence, movement_sequences, step_classes
from ctxnet.data import atomic_write, ms_to_samples, window_recordings
from ctxnet.jobs.errors import entry_point, report_user_errors
from ctxnet.online import Controller, DetectorConfig
from ctxnet.online.envelope import calibrate_rest
from ctxnet.online.report import plot_tradeoff, summary_table, to_markdown
from ctxnet.online.simulate import perform_sequence, score_outcome
from ctxnet.online.thresholds import choose_on_ratio, with_on_ratio
from ctxnet.online.timeline import plot_timeline
from ctxnet.online.veto import RestVeto
from ctxnet.recognizers import ContextRecognizer

CALIBRATIONS = ("session", "training", "training_force")
THRESHOLDS = ("chosen", "fixed")
NO_FORCE = "-"  # datasets without force levels (3DC)


def load_sources(cfg) -> tuple[list, list[int], list[str], list]:
    """Active recordings (the recognizer's classes) and rest recordings (``rest_class``)."""
    source = instantiate(cfg.data)
    rest_class = cfg.rest_class if cfg.rest_class is not None else source.rest_class
    if rest_class is None:
        raise ValueError(f"dataset {source.name!r} names no rest class: set rest_class=<code> "
                         "(the class streamed as rest)")
    classes = [str(c) for c in (cfg.data.classes or [])]
    if str(rest_class) in classes:
        raise ValueError(f"rest_class={rest_class} is also in data.classes={classes}: the "
                         "rest class is streamed as rest, not recognised")
    recs, labels, names = source.recordings()
    rest, _, _ = instantiate(cfg.data, classes=[rest_class]).recordings()
    return recs, labels, names, rest


def base_classifier(cfg):
    """The run's ``classifier`` (conf/classifier/): its ``random_state`` is the run's
    ``seed`` (``${oc.select:seed,0}`` in the group's files), or what
    ``classifier.random_state=`` says (it was replaced by the seed whatever it said)."""
    return instantiate(cfg.classifier)


def fit_controller(cfg, structure, train, train_labels, names, rest_train, fs):
    """Controller from training recordings only, and the chosen thresholds' report.

    With ``replay.calibration=session`` the calibration is replaced, per force level, by
    one on the first ``calibration_s`` of the held-out repetition's own rest recording
    (the prosthesis calibrating at the start of a session); the rest streamed between
    contractions is then cut from the remainder only.
    """
    settings = OmegaConf.to_container(cfg.online.controller, resolve=True)
    window = ms_to_samples(settings["window_ms"], fs)
    step = None if settings["step_ms"] is None else ms_to_samples(settings["step_ms"], fs)
    windows = window_recordings(train, train_labels, names, window, step)
    if cfg.recognizer is None:
        recognizer = ContextRecognizer(structure, base_estimator=base_classifier(cfg),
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
    detector = base_detector(cfg)
    calibration = calibrate_rest([r.signal for r in rest_train], detector, fs)
    report = {"on_ratio": detector.on_ratio, "off_ratio": detector.off_ratio}
    if cfg.replay.thresholds == "chosen":
        detector, report = choose_on_ratio(
            detector, calibration, [r.signal for r in train], fs, [r.force for r in train],
            ratios=cfg.replay.ratios, sensitivity=cfg.replay.sensitivity)
    veto = None
    if cfg.replay.veto:
        rest_windows = window_recordings(rest_train, [0] * len(rest_train), ["rest"], window,
                                         step).X
        veto = RestVeto(threshold=cfg.replay.veto_threshold).fit(rest_windows, windows.X)
    controller = Controller(recognizer, extractor, fs=fs, **settings, detector=detector,
                            calibration=calibration, veto=veto)
    return controller, report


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


def base_detector(cfg) -> DetectorConfig:
    """The detector settings of ``online.detector``, before any threshold is chosen."""
    return DetectorConfig(**OmegaConf.to_container(cfg.online.detector, resolve=True))


def sweep_ratios(cfg) -> list[float]:
    """The ``replay.sweep`` onset ratios that make a variant of their own: each once, and
    not the shipped one under fixed thresholds (the same controller: its rows would be
    pooled with the shipped rows under one label, doubling their counts)."""
    shipped = None if cfg.replay.thresholds == "chosen" else base_detector(cfg).on_ratio
    seen = set() if shipped is None else {f"{shipped:g}"}  # by label: what the rows carry
    ratios: list[float] = []
    for ratio in cfg.replay.sweep or []:
        if f"{float(ratio):g}" not in seen:
            seen.add(f"{float(ratio):g}")
            ratios.append(float(ratio))
    return ratios


def detector_variants(cfg, controller) -> list[tuple[str, Controller]]:
    """The shipped controller and one per :func:`sweep_ratios` onset ratio (same models).

    The sweep's points are fixed thresholds: built from ``online.detector`` (its offset
    ratio included), not from a chosen threshold's settings, so that they are the same
    under ``replay.thresholds=chosen`` as under ``fixed``."""
    shipped = ("chosen" if cfg.replay.thresholds == "chosen"
               else f"on={controller.detector_config.on_ratio:g}")
    out, base = [(shipped, controller)], base_detector(cfg)
    for ratio in sweep_ratios(cfg):
        config = with_on_ratio(base, ratio)
        out.append((f"on={ratio:g}", Controller(
            controller.recognizer, controller.features, **controller.settings(),
            detector=config, calibration=controller.calibration, veto=controller.veto,
            scorer=controller.scorer)))
    return out


def check_selection(cfg, recs) -> None:
    """Refuse trials and forces that no subject has, before any work."""
    for key, have in (("trials", {str(r.trial) for r in recs}),
                      ("forces", {str(r.force) for r in recs})):
        wanted = cfg.replay[key]
        missing = [] if wanted is None else sorted({str(v) for v in wanted} - have)
        if missing:
            raise ValueError(f"replay.{key}={list(wanted)}: no recording has {missing}; the "
                             f"data has {sorted(have, key=str)}")


def check_sequences(cfg, n_sequences: int) -> None:
    """Refuse sequence indices the structure does not have, and a timeline sequence the run
    does not replay, before any data is read (an index out of range used to be dropped
    without a word, or to end the run with a false message after every fit)."""
    wanted, pick = cfg.replay.sequences, cfg.replay.timeline.sequence
    valid = [str(i) for i in range(n_sequences)]
    if wanted is not None:
        bad = [v for v in wanted if str(v) not in valid]
        if bad or not len(wanted):
            raise ValueError(f"replay.sequences={list(wanted)}: the structure has "
                             f"{n_sequences} movement sequences, 0-{n_sequences - 1}"
                             + (f"; {bad} is not one of them" if bad else "; name at least one"))
    if pick is not None and str(pick) not in (valid if wanted is None
                                              else [str(v) for v in wanted]):
        among = "the structure's" if wanted is None else f"replay.sequences={list(wanted)}"
        raise ValueError(f"replay.timeline.sequence={pick!r} is not among {among} sequences "
                         f"(0-{n_sequences - 1}); pick one of them or null (the longest)")


def replay_subject(cfg, structure, subject, recs, labels, names, rest, want_timeline):
    """Rows, events, chosen thresholds and the timeline replay of one subject."""
    fs = recs[0].fs
    mine = [(r, y) for r, y in zip(recs, labels, strict=True) if r.subject == subject]
    rest_mine = [r for r in rest if r.subject == subject]
    sequences = movement_sequences(structure)
    seq_ids = _selected(cfg.replay.sequences, range(len(sequences)))
    trials = _selected(cfg.replay.trials, list(dict.fromkeys(r.trial for r, _ in mine)))
    order = [str(f) for f in cfg.data.get("forces") or []]  # weakest first, as configured
    forces_all = sorted(dict.fromkeys(r.force for r, _ in mine),
                        key=lambda f: order.index(str(f)) if str(f) in order else len(order))
    forces = _selected(cfg.replay.forces, forces_all) if forces_all != [None] else [None]
    n_variants = 1 + len(sweep_ratios(cfg))
    bar = tqdm(total=len(trials) * len(forces) * len(seq_ids) * n_variants, leave=False,
               desc=f"{subject} sequences", unit="seq")
    rows, events, chosen, timeline = [], [], [], None
    for trial in trials:
        have = {(r.force, int(y)) for r, y in mine if r.trial == trial}
        lacking = [(f, names[c]) for f in forces for c in range(structure.n_classes)
                   if (f, c) not in have]
        if lacking:  # e.g. a recording left out as shorter than one window
            warnings.warn(f"{subject}: repetition {trial} has no usable recording of "
                          f"{lacking} (force, class); that repetition is not replayed",
                          stacklevel=2)
            bar.update(len(forces) * len(seq_ids) * n_variants)
            continue
        train = [(r, y) for r, y in mine if r.trial != trial]
        controller, report = fit_controller(
            cfg, structure, [r for r, _ in train], [y for _, y in train], names,
            [r for r in rest_mine if r.trial != trial], fs)
        chosen.append({"subject": subject, "trial": trial, **report})
        binding = controller.recognizer.binding_
        test = {(r.force, y): r.signal for r, y in mine if r.trial == trial}
        test_rest = defaultdict(list)
        for r in rest_mine:
            if r.trial == trial:
                test_rest[r.force].append(r.signal)
        variants = detector_variants(cfg, controller)
        for label, ctl in variants:
            for force in forces:
                streamed = test_rest[force]
                if not streamed:
                    raise ValueError(f"{subject}: no rest recording (rest class) of repetition "
                                     f"{trial} at force {force}")
                if cfg.replay.calibration == "session":
                    # Calibrate on the start of this session's rest, stream the remainder.
                    n_cal = int(round(cfg.replay.calibration_s * fs))
                    ctl.calibrate([x[:n_cal] for x in streamed])
                    streamed = [x[n_cal:] for x in streamed]
                elif cfg.replay.calibration == "training_force" and force is not None:
                    # The training repetitions' rest of this force block only.
                    ctl.calibrate([r.signal for r in rest_mine
                                   if r.trial != trial and r.force == force])
                shift = int(round(cfg.replay.retry_shift_s * fs))
                for s in seq_ids:
                    seq = sequences[s]
                    classes = step_classes(structure, seq, binding)
                    rng = np.random.default_rng(
                        [cfg.seed, s, *map(ord, f"{subject}{trial}{force}")])
                    keep = (timeline is None and want_timeline is not None
                            and label == variants[0][0] and want_timeline(subject, trial, force, s))

                    def recording(k, attempt, c=classes, f=force, t=test, shift=shift):
                        # A retry is the same held-out recording, later in the contraction.
                        return t[(f, int(c[k]))][attempt * shift:]

                    outcome = perform_sequence(
                        ctl, len(seq), recording,
                        _rest_pieces(streamed, int(round(cfg.replay.rest_s * fs)), rng),
                        chunk=max(1, int(round(cfg.replay.chunk_ms * fs / 1000.0))),
                        max_attempts=int(cfg.replay.max_attempts), keep_signal=keep)
                    intended = [(step.box, step.movement) for step in seq]
                    key = {"subject": subject, "trial": trial,
                           "force": NO_FORCE if force is None else force, "sequence": s,
                           "detector": label}
                    deepest = max((st.box for st in seq), key=lambda b: structure.boxes[b].order)
                    rows.append({**key, "path": structure.boxes[deepest].name,
                                 "binding": "-".join(map(str, binding)),
                                 **score_outcome(outcome, intended, fs)})
                    events += [{**key, **e.to_dict()} for e in outcome.events]
                    if keep:
                        timeline = (ctl, outcome, seq, key)
                    bar.update()
    bar.close()
    return rows, events, chosen, timeline


def run_replay(cfg: DictConfig) -> pd.DataFrame:
    """The whole replay (see the module docstring); returns the per-sequence results."""
    if cfg.replay.calibration not in CALIBRATIONS:
        raise ValueError(f"replay.calibration must be one of {CALIBRATIONS}, not "
                         f"{cfg.replay.calibration!r}")
    if cfg.replay.thresholds not in THRESHOLDS:
        raise ValueError(f"replay.thresholds must be one of {THRESHOLDS}, not "
                         f"{cfg.replay.thresholds!r}")
    structure = BoxStructure.from_dict(cfg.structure)
    check_sequences(cfg, len(movement_sequences(structure)))
    recs, labels, names, rest = load_sources(cfg)
    if len(names) != structure.n_classes:
        raise ValueError(f"data.classes selects {len(names)} classes {names}, structure "
                         f"{structure.name!r} has {structure.n_classes}")
    check_selection(cfg, recs)
    pick = cfg.replay.timeline
    sequences = movement_sequences(structure)
    # By default the longest sequence: it shows the deepest boxes.
    show = pick.sequence if pick.sequence is not None else max(
        _selected(cfg.replay.sequences, range(len(sequences))), key=lambda s: len(sequences[s]))

    def want(subject, trial, force, seq):
        return all(v is None or str(v) == str(got) for v, got in
                   ((pick.subject, subject), (pick.trial, trial), (pick.force, force),
                    (show, seq)))

    rows, events, chosen, timeline = [], [], [], None
    subjects = list(dict.fromkeys(r.subject for r in recs))
    for subject in tqdm(subjects, desc="replay subjects", unit="subject"):
        r, e, c, t = replay_subject(cfg, structure, subject, recs, labels, names, rest,
                                    want if timeline is None else None)
        rows, events, chosen, timeline = rows + r, events + e, chosen + c, timeline or t
    if not rows:
        raise ValueError("nothing was replayed: every selected repetition lacks a usable "
                         "recording of some class (see the warnings)")
    results, event_frame = pd.DataFrame(rows), pd.DataFrame(events)
    shipped = results.detector.iloc[0]
    tables = pd.concat([summary_table(results[results.detector == d],
                                      event_frame[event_frame.detector == d]).assign(detector=d)
                        for d in dict.fromkeys(results.detector)], ignore_index=True)
    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name, frame in [("replay.csv", results), ("events.csv", event_frame),
                        ("summary.csv", tables), ("thresholds.csv", pd.DataFrame(chosen))]:
        atomic_write(out / name, frame.to_csv(index=False))
    atomic_write(out / "summary.md", to_markdown(tables[tables.detector == shipped]))
    if cfg.replay.sweep:
        forces = [f for f in dict.fromkeys(results.force) if f != NO_FORCE]
        plot_tradeoff(tables, out / "tradeoff.png", shipped=shipped,
                      weakest=forces[0] if forces else None)  # forces run weakest first
    if timeline is not None:
        controller, outcome, seq, key = timeline
        title = (f"{key['subject']} repetition {key['trial']} {key['force']}: "
                 f"{format_sequence(seq)}")
        plot_timeline(controller, outcome, out / "timeline.png", title=title,
                      intended=[(st.box, st.movement) for st in seq])
        structure.plot(out / "structure.png", controller.recognizer.binding_)
    return results


@hydra.main(version_base="1.3", config_path="pkg://ctxnet.conf", config_name="replay")
@report_user_errors
def hydra_main(cfg: DictConfig) -> None:
    results = run_replay(cfg)
    print((Path(cfg.out_dir) / "summary.md").read_text())
    print(f"{len(results)} sequences; results: {cfg.out_dir}/replay.csv, events.csv, "
          "summary.csv, summary.md, thresholds.csv, timeline.png, structure.png")


main = entry_point(hydra_main, "replay")  # the console script (pyproject) and python -m

if __name__ == "__main__":
    main()

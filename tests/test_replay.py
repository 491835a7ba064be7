"""Replay of real recordings (Contraction Intensity and 3DC, read in place from ../shared/data)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

import ctxnet.jobs.replay as replay
import ctxnet.online.controller as controller_module
from ctxnet.conf import CONF_DIR
from tests.conftest import REPO, shared_path

COLUMNS = ["subject", "trial", "force", "sequence", "detector", "path", "binding", "n_steps",
           "success", "final_state_ok", "n_correct_prefix", "n_contractions", "n_decisions",
           "n_rejected", "missed", "false_activations", "false_movements", "vetoed_rest",
           "vetoed_contractions", "not_acted", "rest_seconds", "median_latency_ms",
           "max_latency_ms", "median_detection_delay_ms", "median_response_ms"]


def replay_config(overrides):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("replay", overrides)


def test_short_real_replay_writes_every_output(contraction_root, tmp_path):
    out = tmp_path / "replay"
    proc = subprocess.run(
        [sys.executable, "-m", "ctxnet.jobs.replay", f"data.root={contraction_root}",
         "subjects=[S1]", "data.forces=[Light,Hard]", "replay.trials=[2]",
         "replay.sequences=[0,3]", "replay.sweep=[1.75]", "classifier=nb", f"out_dir={out}"],
        cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = pd.read_csv(out / "replay.csv")
    assert list(results.columns) == COLUMNS and len(results) == 2 * 2 * 2
    assert set(results.sequence) == {0, 3} and set(results.force) == {"Light", "Hard"}
    assert set(results.detector) == {"on=2", "on=1.75"}
    assert (results.not_acted >= results.missed).all()
    assert (results.n_contractions >= results.n_steps).all()
    assert (results.median_latency_ms < 100).all()  # far inside the controller-delay budget
    events = pd.read_csv(out / "events.csv")
    assert {"onset", "decision"} <= set(events.kind)
    per = events.groupby(["force", "sequence", "detector"]).kind.value_counts().unstack(
        fill_value=0)
    outcomes = sum(per.get(k, 0) for k in ("decision", "rejected", "vetoed"))
    assert (outcomes == per.onset).all()  # every onset ends in exactly one outcome
    summary = pd.read_csv(out / "summary.csv")
    assert set(summary.force) == {"Light", "Hard", "all"} and len(summary) == 6
    assert (summary.false_per_min_upper95 >= summary.false_per_min).all()
    assert "| Light | 2 |" in (out / "summary.md").read_text()
    chosen = pd.read_csv(out / "thresholds.csv")
    assert list(chosen.trial) == [2] and (chosen.on_ratio > chosen.off_ratio).all()
    for png in ("timeline.png", "structure.png", "tradeoff.png"):
        assert (out / png).stat().st_size > 10_000
    assert "task success" in proc.stdout


@pytest.mark.parametrize("mode", ["training", "session"])
def test_calibration_never_uses_streamed_rest(contraction_root, tmp_path, monkeypatch, mode):
    calibrated, streamed = [], []
    real_calibrate, real_pieces = replay.calibrate_rest, replay._rest_pieces

    def spy_calibrate(rest, *args, **kwargs):
        calibrated.extend(rest)
        return real_calibrate(rest, *args, **kwargs)

    def spy_pieces(signals, *args, **kwargs):
        streamed.extend(signals)
        return real_pieces(signals, *args, **kwargs)

    monkeypatch.setattr(replay, "calibrate_rest", spy_calibrate)  # training calibration
    monkeypatch.setattr(controller_module, "calibrate_rest", spy_calibrate)  # session
    monkeypatch.setattr(replay, "_rest_pieces", spy_pieces)
    cfg = replay_config([f"data.root={contraction_root}", "subjects=[S2]", "data.forces=[Light]",
                         "replay.trials=[3]", "replay.sequences=[0]", "classifier=nb",
                         f"replay.calibration={mode}", "replay.thresholds=chosen",
                         "online.detector.adapt_s=2.0", f"out_dir={tmp_path}"])
    replay.run_replay(cfg)
    assert calibrated and streamed
    chosen = pd.read_csv(tmp_path / "thresholds.csv")
    assert chosen.on_ratio.iloc[0] in cfg.replay.ratios and "Light" in chosen.detected.iloc[0]
    for c in calibrated:
        for s in streamed:
            assert not np.shares_memory(c, s)
            assert not (c.shape == s.shape and np.array_equal(c, s))


def test_unknown_trial_is_refused_before_any_work(contraction_root, tmp_path):
    cfg = replay_config([f"data.root={contraction_root}", "subjects=[S1]", "replay.trials=[9]",
                         f"out_dir={tmp_path / 'out'}"])
    with pytest.raises(ValueError, match=r"replay.trials=\[9\]: no recording has \['9'\]; "
                                         r"the data has \['1', '2', '3', '4'\]"):
        replay.run_replay(cfg)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("overrides, message", [
    (["replay.sequences=[9]"], r"replay.sequences=\[9\]: the structure has 4 movement "
                               r"sequences, 0-3; \[9\] is not one of them"),
    (["replay.sequences=[0,9]"], r"\[9\] is not one of them"),  # it was dropped silently
    (["replay.sequences=[]"], r"replay.sequences=\[\]: .* name at least one"),
    (["replay.sequences=[1,2]", "replay.timeline.sequence=0"],
     r"replay.timeline.sequence=0 is not among replay.sequences=\[1, 2\] sequences")])
def test_sequences_the_structure_lacks_are_refused_before_any_data_is_read(
        tmp_path, overrides, message, monkeypatch):
    def unread(cfg):
        raise AssertionError("the data was read before the sequences were checked")

    monkeypatch.setattr(replay, "load_sources", unread)
    cfg = replay_config(["subjects=[S1]", f"out_dir={tmp_path / 'out'}", *overrides])
    with pytest.raises(ValueError, match=message):
        replay.run_replay(cfg)
    assert not (tmp_path / "out").exists()


def test_threedc_replay_streams_no_motion_as_rest(tmp_path):
    root = shared_path("3dc")
    cfg = replay_config(["data=threedc", f"data.root={root}", "subjects=[P1]",
                         "replay.trials=[4,5]", "replay.sequences=[1]", "classifier=nb",
                         f"out_dir={tmp_path}"])
    assert cfg.rest_class == 0 and list(cfg.data.classes) == [2, 4, 6, 5, 9, 8]
    # P1's repetition 4 of Supination is 363 samples, shorter than a window: skipped, named.
    with pytest.warns(UserWarning, match=r"P1: repetition 4 has no usable recording of "
                                         r"\[\(None, 'Supination'\)\]"):
        results = replay.run_replay(cfg)
    assert list(results.trial) == ["5"] and list(results.force) == ["-"]
    assert results.n_contractions.sum() >= results.n_steps.sum()
    summary = pd.read_csv(tmp_path / "summary.csv")
    assert list(summary.force) == ["all"]


@pytest.mark.parametrize("classifier", ["rf", "svl"])
def test_the_replays_seed_reaches_its_base_classifier(classifier):
    model = replay.base_classifier(replay_config([f"classifier={classifier}", "seed=5"]))
    assert model.get_params()["random_state"] == 5


def test_a_sweep_point_is_one_variant_and_a_fixed_threshold(monkeypatch):
    """The documented sweep [1.5,2,3] holds the shipped ratio: its rows were pooled with
    the shipped rows under one label (doubled counts). Under chosen thresholds the sweep's
    offset ratios followed each trial's chosen threshold instead of online.detector's."""
    from types import SimpleNamespace

    from ctxnet.online.thresholds import with_on_ratio

    fixed = replay_config(["replay.sweep=[1.5,2,2.0,3]"])
    assert replay.sweep_ratios(fixed) == [1.5, 3.0]
    chosen = replay_config(["replay.sweep=[1.5,2,3]", "replay.thresholds=chosen"])
    assert replay.sweep_ratios(chosen) == [1.5, 2.0, 3.0]
    built = []
    monkeypatch.setattr(replay, "Controller", lambda *a, detector, **k: built.append(detector))
    picked = with_on_ratio(replay.base_detector(chosen), 1.3)  # a trial's chosen threshold
    controller = SimpleNamespace(detector_config=picked, recognizer=None, features=None,
                                 settings=dict, calibration=None, veto=None, scorer=None)
    labels = [label for label, _ in replay.detector_variants(chosen, controller)]
    assert labels == ["chosen", "on=1.5", "on=2", "on=3"]
    assert built == [with_on_ratio(replay.base_detector(chosen), r) for r in (1.5, 2.0, 3.0)]
    assert built[-1].off_ratio != with_on_ratio(picked, 3.0).off_ratio


def test_an_explicit_random_state_of_the_classifier_wins_over_the_seed():
    """classifier.random_state=7 was replaced by the run's seed without a word."""
    cfg = replay_config(["classifier=rf", "seed=5", "classifier.random_state=7"])
    assert replay.base_classifier(cfg).get_params()["random_state"] == 7

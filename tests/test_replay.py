"""Replay of real recordings (Contraction Intensity, read in place from ../shared/data)."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd

from tests.conftest import REPO

COLUMNS = ["subject", "trial", "force", "sequence", "path", "binding", "n_steps", "success",
           "final_state_ok", "n_correct_prefix", "n_contractions", "n_decisions", "n_rejected",
           "missed", "false_activations", "rest_seconds", "median_latency_ms", "max_latency_ms",
           "median_detection_delay_ms", "median_response_ms"]


def test_short_real_replay_writes_every_output(contraction_root, tmp_path):
    out = tmp_path / "replay"
    proc = subprocess.run(
        [sys.executable, "-m", "ctxnet.jobs.replay", f"data.root={contraction_root}",
         "subjects=[S1]", "data.forces=[Hard]", "replay.trials=[2]", "replay.sequences=[0,3]",
         "classifier=nb", f"out_dir={out}"],
        cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = pd.read_csv(out / "replay.csv")
    assert list(results.columns) == COLUMNS and len(results) == 2
    assert set(results.sequence) == {0, 3} and set(results.force) == {"Hard"}
    assert (results.n_decisions + results.n_rejected <= results.n_contractions
            + results.false_activations).all()
    assert (results.n_contractions >= results.n_steps).all()
    assert (results.median_latency_ms < 100).all()  # far inside the controller-delay budget
    events = pd.read_csv(out / "events.csv")
    assert {"onset", "decision"} <= set(events.kind)
    assert "| Hard | 2 |" in (out / "summary.md").read_text()
    assert (out / "timeline.png").stat().st_size > 10_000
    assert "task success" in proc.stdout

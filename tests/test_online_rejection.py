"""Rest rejection and adaptive detection: the veto, the tracked rest level, the thresholds."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from ctxnet.data import cut_windows
from ctxnet.online import Controller, DetectorConfig
from ctxnet.online.envelope import calibrate_rest, running_min
from ctxnet.online.events import DECISION, VETOED
from ctxnet.online.report import binomial_upper, poisson_upper, summary_table
from ctxnet.online.thresholds import choose_on_ratio, held_levels
from ctxnet.online.veto import RestVeto
from tests.test_online_fixtures import (
    FS,
    contraction,
    keys,
    make_controller,
    recognizer,
    rest,
    synthetic,
    valid_state,
)


@lru_cache(maxsize=None)
def veto() -> RestVeto:
    """Fitted on synthetic rest of several loudnesses against every synthetic contraction."""
    recs = synthetic()[0]
    loud = [rest(3000, seed=s) * g for s, g in ((1, 1.0), (2, 2.0), (3, 0.6))]
    rest_windows = np.concatenate([cut_windows(x, 500, 250) for x in loud])
    active = np.concatenate([cut_windows(r.signal, 500, 250) for r in recs])
    return RestVeto().fit(rest_windows, active)


def vetoing_controller(**detector) -> Controller:
    features = synthetic()[3]
    return Controller(recognizer("nb"), features, fs=FS, veto=veto(),
                      detector={"on_ratio": 1.3, "off_ratio": 1.1, "timeout_s": 1.0, **detector}
                      ).calibrate(rest(3000, seed=99))


@given(values=st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=60),
       cuts=st.lists(st.integers(0, 60), max_size=5), n=st.integers(1, 9))
def test_running_min_is_exact_whatever_the_split(values, cuts, n):
    x = np.asarray(values)
    want = np.array([x[max(0, i - n + 1):i + 1].min() for i in range(x.size)])
    got, history = [], np.empty(0)
    for lo, hi in zip([0, *sorted(cuts)], [*sorted(cuts), x.size], strict=True):
        m, history = running_min(x[lo:hi], history, n)
        got.append(m)
    assert np.array_equal(np.concatenate(got), want)


def test_rest_level_follows_louder_rest_and_stays_bounded():
    ctl = make_controller("nb", detector={"adapt_s": 2.0})
    calibrated = ctl.calibration.mean
    ctl.process(rest(4000, seed=5) * 2.0)  # the rest got twice as loud
    assert 1.6 * calibrated < ctl.rest_level < 2.5 * calibrated
    ctl.process(rest(4000, seed=6) * 50.0)  # far louder than any rest: the bound holds
    assert ctl.rest_level == pytest.approx(3.0 * calibrated)
    ctl.reset()
    assert ctl.rest_level == calibrated
    fixed = make_controller("nb")  # the default: a fixed level
    fixed.process(rest(4000, seed=5) * 2.0)
    assert fixed.rest_level == fixed.calibration.mean


def test_adaptive_level_keeps_loud_rest_from_firing_but_not_contractions():
    loud = np.concatenate([rest(6000, seed=7) * 2.2, contraction(3, 1500),
                           rest(2000, seed=8) * 2.2])
    fixed = make_controller("nb")
    adaptive = make_controller("nb", detector={"adapt_s": 2.0})
    onsets_fixed = [e for e in fixed.process(loud) if e.kind == "onset"]
    onsets = [e for e in adaptive.process(loud) if e.kind == "onset"]
    assert any(e.start < 6000 for e in onsets_fixed)  # the fixed level fires at loud rest
    assert [6000 <= e.start < 7500 for e in onsets] == [True]  # only the contraction


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(parts=st.lists(st.tuples(st.sampled_from(["rest", 0, 2, 4]), st.integers(200, 2500),
                                st.floats(0.5, 3.0)), min_size=1, max_size=6),
       chunks=st.lists(st.integers(3, 700), min_size=1, max_size=4))
def test_adaptive_level_does_not_depend_on_the_chunking(parts, chunks):
    stream = np.concatenate([rest(n, seed=k) * g if what == "rest" else contraction(what, n)
                             for k, (what, n, g) in enumerate(parts)])
    whole = make_controller("nb", detector={"adapt_s": 1.0}).process(stream)
    ctl = make_controller("nb", detector={"adapt_s": 1.0})
    events, lo, k = [], 0, 0
    while lo < stream.shape[0]:
        events += ctl.process(stream[lo:lo + chunks[k % len(chunks)]])
        lo, k = lo + chunks[k % len(chunks)], k + 1
    assert keys(events) == keys(whole)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gains=st.lists(st.floats(0.5, 3.0), min_size=1, max_size=5),
       lengths=st.lists(st.integers(300, 2500), min_size=1, max_size=5),
       seed=st.integers(0, 10_000), chunk=st.integers(5, 900))
def test_veto_never_lets_rest_change_the_state(gains, lengths, seed, chunk):
    """Rest of any loudness, onsets or not: no state change; vetoed events keep the state."""
    ctl = vetoing_controller()
    parts = [rest(n, seed=seed + k) * g for k, (g, n) in enumerate(zip(gains, lengths,
                                                                         strict=False))]
    stream = np.concatenate(parts)
    events = []
    for lo in range(0, stream.shape[0], chunk):
        before = ctl.state
        for e in ctl.process(stream[lo:lo + chunk]):
            assert e.kind != DECISION, e
            if e.kind == VETOED:
                assert list(e.state) == before and 0.5 <= e.confidence <= 1.0
            events.append(e)
        assert ctl.state == [0]
    event(f"{sum(e.kind == VETOED for e in events)} vetoed")


def test_veto_lets_contractions_through_and_is_chunk_invariant():
    stream = np.concatenate([rest(1500, seed=1) * 2.5, contraction(2, 1200), rest(1500, seed=2),
                             contraction(4, 1200), rest(1500, seed=3) * 2.5])
    ctl = vetoing_controller(adapt_s=2.0)
    events = ctl.process(stream)
    assert sum(e.kind == DECISION for e in events) == 2
    assert all(valid_state(ctl.recognizer.bound_.structure, list(e.state)) for e in events)
    again = vetoing_controller(adapt_s=2.0)
    chunked = [e for lo in range(0, stream.shape[0], 37) for e in again.process(stream[lo:lo + 37])]
    assert keys(chunked) == keys(events)


def test_veto_refuses_bad_input():
    with pytest.raises(ValueError, match="threshold"):
        RestVeto(threshold=0)
    with pytest.raises(RuntimeError, match="not fitted"):
        RestVeto().rest_probability(np.zeros((1, 500, 8)))
    with pytest.raises(ValueError, match="one shape"):
        RestVeto().fit(np.zeros((3, 500, 8)), np.zeros((3, 400, 8)))
    with pytest.raises(ValueError, match="fitted RestVeto"):
        Controller(recognizer("nb"), synthetic()[3], fs=FS, veto=RestVeto())
    with pytest.raises(ValueError, match="fitted on windows of shape"):
        veto().rest_probability(np.zeros((2, 400, 8)))


def test_saved_controller_keeps_its_veto(tmp_path):
    ctl = vetoing_controller()
    stream = np.concatenate([rest(1500, seed=1) * 2.5, contraction(2, 1200), rest(1500, seed=2)])
    ctl.save(tmp_path / "c")
    loaded = Controller.load(tmp_path / "c")
    assert loaded.veto is not None and loaded.detector_config == ctl.detector_config
    assert keys(loaded.process(stream)) == keys(ctl.process(stream))


def test_thresholds_are_the_least_sensitive_that_detect_every_level():
    config = DetectorConfig()
    cal = calibrate_rest(rest(3000, seed=99), config, FS)
    base = rest(2000, seed=4)
    strong = [base * 6.0, rest(2000, seed=5) * 6.0]
    weak = [base * 2.2, rest(2000, seed=6) * 1.6]  # the second only 1.6x rest
    levels = held_levels(config, cal, weak, FS)
    assert 1.9 < levels[0] < 2.6 and 1.3 < levels[1] < 1.75
    chosen, report = choose_on_ratio(config, cal, strong + weak, FS,
                                     ["Hard", "Hard", "Light", "Light"], sensitivity=1.0)
    assert report["met"] and chosen.on_ratio == max(r for r in (1.3, 1.5) if r < levels[1])
    assert chosen.off_ratio < chosen.on_ratio and report["detected"]["Light"] == 1.0
    half, report = choose_on_ratio(config, cal, strong + weak, FS,
                                   ["Hard", "Hard", "Light", "Light"], sensitivity=0.5)
    assert half.on_ratio > chosen.on_ratio and report["detected"]["Light"] == 0.5
    silent = [rest(2000, seed=7) * 0.5]
    _, report = choose_on_ratio(config, cal, silent, FS)
    assert not report["met"]
    with pytest.raises(ValueError, match="> 1"):
        choose_on_ratio(config, cal, strong, FS, ratios=[0.9, 2.0])


def test_upper_bounds():
    assert poisson_upper(0, 6.0) == pytest.approx(0.4993, abs=1e-3)  # 0 in 6 min: ~0.5/min
    assert poisson_upper(3, 6.0) > 3 / 6.0
    assert binomial_upper(0, 59) == pytest.approx(1 - 0.05 ** (1 / 59), rel=1e-6)
    assert binomial_upper(5, 5) == 1.0 and np.isnan(binomial_upper(0, 0))


def test_summary_counts_every_force_and_all():
    import pandas as pd

    rows = pd.DataFrame({
        "force": ["Light", "Light", "Hard"], "success": [True, False, True],
        "n_contractions": [4, 6, 4], "not_acted": [0, 2, 0], "missed": [0, 1, 0],
        "rest_seconds": [60.0, 60.0, 60.0], "false_movements": [0, 1, 0],
        "vetoed_rest": [1, 2, 0], "median_detection_delay_ms": [80.0, 90.0, 70.0]})
    events = pd.DataFrame({"force": ["Light", "Hard"], "kind": ["decision", "decision"],
                           "latency_ms": [2.0, 4.0]})
    table = summary_table(rows, events).set_index("force")
    assert list(table.index) == ["Light", "Hard", "all"]
    assert table.loc["Light", "missed"] == pytest.approx(0.2)
    assert table.loc["all", "false_per_min"] == pytest.approx(1 / 3)
    assert table.loc["Light", "task_success"] == 0.5
    assert table.loc["all", "latency_median_ms"] == 3.0


def test_threshold_curves_cover_every_sample_and_freeze_during_contractions():
    ctl = make_controller("nb", detector={"adapt_s": 2.0})
    stream = np.concatenate([rest(3000, seed=3), contraction(1, 1500), rest(3000, seed=4) * 2.0])
    env = ctl.envelope(stream)
    on, off = ctl.threshold_curves(env)
    assert on.shape == off.shape == env.shape and (on > off).all()
    onset = next(e for e in ctl.process(stream) if e.kind == "onset")
    assert np.ptp(on[onset.sample:onset.sample + 1000]) == 0  # frozen while active
    assert on[-1] > 1.5 * on[2900]  # it followed the louder rest afterwards


def test_adaptive_level_refuses_a_calibration_made_without_it():
    fixed = make_controller("nb")
    with pytest.raises(ValueError, match="calibrate the controller again"):
        Controller(recognizer("nb"), synthetic()[3], fs=FS, detector={"adapt_s": 2.0},
                   calibration=fixed.calibration)


def test_an_early_onset_is_no_false_movement_but_a_rest_only_segment_is():
    from ctxnet.online.events import Event
    from ctxnet.online.simulate import Outcome, score_outcome

    def decision(start, stop):
        return Event(DECISION, stop, stop / FS, (0, 1), start=start, stop=stop, box=0,
                     predicted_class=1, movement="m")

    outcome = Outcome(events=[decision(1400, 2900), decision(5000, 6000)],
                      contractions=[(1500, 4500, 0, 0)], rests=[(0, 1500), (4500, 7000)],
                      final_state=[0, 1])
    scores = score_outcome(outcome, [(0, "m")], FS)
    assert scores["false_movements"] == 1  # the second, at rest only
    assert scores["not_acted"] == 0  # the first began 100 ms early: it acted on step 0


def test_the_timeline_counts_an_early_onset_as_its_contraction_as_the_score_does():
    from ctxnet.online.events import DECISION, Event
    from ctxnet.online.simulate import Outcome
    from ctxnet.online.timeline import wrong_decisions

    early = Event(DECISION, 2100, 2.1, start=990, stop=2000, box=0, movement="fist")
    at_rest = Event(DECISION, 5100, 5.1, start=4500, stop=5000, box=0, movement="fist")
    outcome = Outcome(events=[early, at_rest], contractions=[(1000, 4000, 0, 0)])
    assert wrong_decisions(outcome, [(0, "fist")]) == {1}

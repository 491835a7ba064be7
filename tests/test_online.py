"""The online controller: buffer, envelope, detector, decisions, rejection, invalid input."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.svm import SVC

from ctxnet.criteria.sequences import movement_sequences, step_classes
from ctxnet.online import Controller, DetectorConfig, RestCalibration, RingBuffer
from ctxnet.online.detector import OnsetDetector
from ctxnet.online.envelope import Envelope
from ctxnet.online.events import of_kind
from ctxnet.online.scorers import fold_linear
from ctxnet.online.scoring import WindowScores, combine, estimator_scores
from ctxnet.online.simulate import perform_sequence, score_outcome
from ctxnet.recognizers import BoxRecognizerMixin, ContextRecognizer
from tests.test_online_fixtures import (
    FS,
    build_stream,
    contraction,
    enter,
    keys,
    make_controller,
    recognizer,
    rest,
    run,
    structure,
    synthetic,
    valid_state,
)

STREAM = [("rest", 1500), (0, 2000), ("rest", 1500), (1, 900), ("rest", 1500), (0, 2000),
          ("rest", 1500)]


def test_ring_buffer_wraps_and_refuses_lost_samples():
    buf = RingBuffer(10, 2)
    data = np.arange(46, dtype=float).reshape(23, 2)
    valid = np.arange(23) % 5 != 0
    for lo in (0, 3, 7, 15):  # chunks of 3, 4, 8, 8 wrap around twice
        hi = {0: 3, 3: 7, 7: 15, 15: 23}[lo]
        buf.push(data[lo:hi], valid[lo:hi])
    assert (buf.total, buf.oldest) == (23, 13)
    got, ok = buf.get(14, 23)
    np.testing.assert_array_equal(got, data[14:23])
    np.testing.assert_array_equal(ok, valid[14:23])
    with pytest.raises(IndexError, match=r"\[13, 23\)"):
        buf.get(12, 20)
    buf.push(np.ones((25, 2)))  # longer than the buffer: its tail is kept
    assert buf.total == 48 and buf.get(38, 48)[0].sum() == 20


@pytest.mark.parametrize("channels", ["max", "mean"])
def test_envelope_does_not_depend_on_chunking(channels):
    config = DetectorConfig(channels=channels)
    x, _ = build_stream(STREAM[:3])
    whole = Envelope(config, FS, np.ones(8)).process(x)
    env = Envelope(config, FS, np.ones(8))
    cuts = np.cumsum(np.random.default_rng(0).integers(1, 300, 40))
    parts = [env.process(p) for p in np.split(x, cuts[cuts < len(x)])]
    np.testing.assert_array_equal(np.concatenate(parts), whole)


def detect(env, config, step=64):
    """Run a detector over an envelope in chunks; all samples valid."""
    cal = RestCalibration((1.0,), 1.0, 0.1, 100)
    det, out = OnsetDetector(config, FS, cal), []
    for lo in range(0, env.size, step):
        part = env[lo:lo + step]
        out += det.process(part, np.arange(lo, lo + part.size), lo + part.size)
    return out


def test_detector_hysteresis_debounce_and_offset():
    config = DetectorConfig(on_ratio=2.0, off_ratio=1.5, min_on_ms=50, min_off_ms=100)
    env = np.ones(5000)
    env[500:530] = 3.0          # a 30 ms spike: shorter than min_on, no onset
    env[1000:1600] = 3.0        # contraction ...
    env[1600:2000] = 1.7        # ... weakening between off and on: still on (hysteresis)
    env[2050:2070] = 1.8        # a dip below off shorter than min_off does not end it
    env[2100:2200] = 2.5
    found = detect(env, config)
    assert [d.kind for d in found] == ["onset", "offset"]
    onset, offset = found
    assert (onset.start, onset.sample) == (1000, 1049)
    # The envelope is below 1.5 from 2000 to 2050, then from 2200 on.
    assert (offset.start, offset.stop, offset.sample) == (1000, 2200, 2299)


def test_detector_timeout_waits_for_the_real_end_and_refractory():
    config = DetectorConfig(timeout_s=1.0, min_on_ms=10, min_off_ms=20, refractory_ms=300)
    env = np.ones(8000)
    env[1000:4000] = 3.0        # 3 s contraction: times out after 1 s, no onset till its end
    env[4100:4200] = 3.0        # after the real end (and the refractory time after 2000)
    env[4300:4400] = 3.0        # within 300 ms of the offset at 4219: ignored
    env[5000:5500] = 3.0
    found = detect(env, config, step=333)
    assert [(d.kind, d.start, d.stop, d.sample) for d in found] == [
        ("onset", 1000, None, 1009), ("timeout", 1000, 2000, 1999),
        ("onset", 4100, None, 4109), ("offset", 4100, 4200, 4219),
        ("onset", 5000, None, 5009), ("offset", 5000, 5500, 5519)]


def test_events_of_a_stream():
    controller = make_controller("nb")
    stream, truth = build_stream(STREAM)
    events = run(controller, stream)
    onsets = of_kind(events, "onset")
    ends = of_kind(events, "offset", "timeout")
    decisions = of_kind(events, "decision", "rejected")
    assert len(onsets) == len(ends) == len(decisions) == len(truth)
    for (begin, end, _), onset, stop in zip(truth, onsets, ends, strict=True):
        assert begin <= onset.start < onset.sample < begin + 150  # detected within 150 ms
        assert stop.kind == ("timeout" if end - begin > 1500 else "offset")
    assert [e.sample for e in events] == sorted(e.sample for e in events)
    for e in events:
        assert e.time == pytest.approx(e.sample / FS)
    # The first contraction opens a box, so box_opened follows its decision at once.
    first = events.index(decisions[0])
    if decisions[0].movement in {b.opened_by for b in structure().boxes[1:]}:
        assert events[first + 1].kind == "box_opened"
    assert valid_state(structure(), controller.state)


def test_streaming_decisions_equal_offline_on_the_same_segments():
    controller = make_controller("nb")
    stream, _ = build_stream(STREAM)
    events = run(controller, stream, chunk=25)
    features = synthetic()[3]
    rec = controller.recognizer
    offline = make_controller("nb")  # decide_segment on a second, fresh controller
    for e in of_kind(events, "decision"):
        segment = stream[e.start:e.stop]
        windows = controller.segment_windows(segment)
        assert windows.shape[0] == e.n_windows
        proba = rec.classifiers_[e.box].predict_proba(features.transform(windows)).mean(axis=0)
        assert rec.classifiers_[e.box].classes_[np.argmax(proba)] == e.predicted_class
        assert e.confidence == pytest.approx(proba.max())
        enter(offline.recognizer, e.box)
        assert offline.decide_segment(segment, apply=False).predicted_class == e.predicted_class


@pytest.mark.parametrize("base", ["svl", "nb"])
def test_single_window_segments_equal_predict_in_every_box(base):
    controller = make_controller(base)
    _, _, windows, features, X = synthetic()
    rec = controller.recognizer
    for box, clf in rec.classifiers_.items():
        enter(rec, box)
        expected = clf.predict(X[::3])
        got = [controller.decide_segment(w, apply=False).predicted_class for w in windows.X[::3]]
        np.testing.assert_array_equal(got, expected)
        assert set(got) <= set(rec.bound_.box_classes[box])


def test_svc_votes_reproduce_predict_and_vote_combination():
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(300, 4)), rng.integers(0, 5, 300)
    svc = SVC(kernel="linear", decision_function_shape="ovo").fit(X, y)
    T = rng.normal(size=(2000, 4))
    scores = estimator_scores(svc, T)
    assert scores.kind == "decision"
    np.testing.assert_array_equal(scores.classes[scores.rank.argmax(axis=1)], svc.predict(T))
    # Vote: two windows for class 1, one confident window for class 0.
    ws = WindowScores(np.array([0, 1]), np.array([[0.9, 0.1], [0.4, 0.6], [0.45, 0.55]]),
                      None, "proba")
    assert combine(ws, "vote")[:2] == (1, pytest.approx(0.4167, abs=1e-3))
    assert combine(ws, "mean")[0] == 0


def test_folded_linear_scorer_decides_as_the_pipelines():
    exact, folded = make_controller("svl"), make_controller("svl", fold_linear=True)
    _, _, windows, _, X = synthetic()
    for box, clf in exact.recognizer.classifiers_.items():
        W, c = fold_linear(clf)
        np.testing.assert_allclose(X @ W.T + c, clf.decision_function(X), rtol=0, atol=1e-12)
        enter(exact.recognizer, box)
        got = [folded.decide_segment(w, apply=False).predicted_class for w in windows.X]
        np.testing.assert_array_equal(got, clf.predict(X))
    stream = build_stream(STREAM)[0]
    folded.reset()  # both drive the one cached recognizer: one after the other
    fast = keys(run(folded, stream), confidence=False)
    exact.reset()
    assert fast == keys(run(exact, stream), confidence=False)
    with pytest.raises(TypeError, match="not a linear model"):
        fold_linear(recognizer("nb").classifiers_[0])
    with pytest.raises(ValueError, match="fold_linear"):
        make_controller("svl", fold_linear=True, score="predict")


def test_rejection_changes_no_state():
    controller = make_controller("svl", reject_below=0.9)  # svl's confidence stays below
    events = run(controller, build_stream(STREAM)[0])
    rejected = of_kind(events, "rejected")
    assert len(rejected) == 3 and not of_kind(events, "decision", "box_opened", "box_closed")
    assert all(e.detail == "low_confidence" and e.confidence < 0.9 for e in rejected)
    assert all(e.state == (0,) for e in events) and controller.state == [0]


def test_nan_and_inf_chunks_are_reported_and_dropped():
    stream, _ = build_stream(STREAM)
    expected = run(make_controller("nb"), stream)
    # NaN during rest: reported per chunk, dropped, and nothing else changes.
    dirty = stream.copy()
    dirty[800:900] = np.nan
    events = run(make_controller("nb"), dirty, chunk=40)
    assert [(e.sample, e.start, e.stop, e.n_samples) for e in of_kind(events, "invalid_input")] == [
        (800, 800, 840, 40), (840, 840, 880, 40), (880, 880, 900, 20)]
    assert keys(e for e in events if e.kind != "invalid_input") == keys(expected)
    # inf during a contraction: the window holding it is left out of the decision.
    dirty = stream.copy()
    dirty[2600, 3] = np.inf
    controller = make_controller("nb")
    events = run(controller, dirty, chunk=40)
    assert [(e.start, e.n_samples) for e in of_kind(events, "invalid_input")] == [(2600, 1)]
    first = of_kind(events, "decision", "rejected")[0]
    clean_first = of_kind(expected, "decision", "rejected")[0]
    assert (first.start, first.stop) == (clean_first.start, clean_first.stop)
    assert first.n_windows == clean_first.n_windows - 1
    keep = [w for w in range(clean_first.n_windows) if not first.start + 500 * w <= 2600
            < first.start + 500 * (w + 1)]
    windows = make_controller("nb").segment_windows(stream[first.start:first.stop])[keep]
    clf = controller.recognizer.classifiers_[0]
    proba = clf.predict_proba(synthetic()[3].transform(windows)).mean(axis=0)
    assert first.predicted_class == clf.classes_[np.argmax(proba)]
    assert len(of_kind(events, "decision", "rejected")) == 3
    assert valid_state(structure(), controller.state)


def test_whole_segment_invalid_is_rejected_without_state_change():
    controller = make_controller("nb", detector={"timeout_s": 0.6})
    stream, _ = build_stream([("rest", 1500), (0, 1500), ("rest", 1500)])
    stream[1600:2300] = np.nan   # the contraction starts at 1500: its segment is lost
    events = run(controller, stream)
    rejected = of_kind(events, "rejected")
    assert [e.detail for e in rejected] == ["invalid_input"] and controller.state == [0]


def test_short_contraction_uses_the_last_window_before_its_stop():
    controller = make_controller("nb")
    stream, _ = build_stream([("rest", 1500), (2, 250), ("rest", 1500)])
    events = run(controller, stream)
    decision = of_kind(events, "decision", "rejected")[0]
    assert decision.stop - decision.start < 500 and decision.n_windows == 1
    offline = make_controller("nb")
    window = stream[decision.stop - 500:decision.stop]
    assert offline.decide_segment(window).predicted_class == decision.predicted_class


def test_clear_errors():
    _, _, _, features, _ = synthetic()
    rec = recognizer("nb")
    uncalibrated = Controller(rec, features, fs=FS)
    with pytest.raises(RuntimeError, match="calibrate"):
        uncalibrated.process(rest(10))
    with pytest.raises(ValueError, match="sampling rate"):
        Controller(rec, features)
    with pytest.raises(ValueError, match="features"):
        Controller(rec, None, fs=FS)
    with pytest.raises(ValueError, match="hysteresis"):
        Controller(rec, features, fs=FS, detector={"on_ratio": 1.2, "off_ratio": 1.5})
    with pytest.raises(TypeError, match="box structure"):
        Controller(ContextRecognizer(structure()), features, fs=FS)
    controller = make_controller("nb")
    with pytest.raises(ValueError, match=r"\(n_samples, 8\)"):
        controller.process(np.zeros((5, 6)))
    with pytest.raises(ValueError, match="n_samples >= 500"):
        controller.decide_segment(np.zeros((100, 8)))
    with pytest.raises(ValueError, match="predict_proba"):
        make_controller("svl", score="proba")


class ProbaRecognizer(BoxRecognizerMixin):
    """A recognizer of another kind: the shared state machine, box_proba scores."""

    def __init__(self, fitted):
        self.bound_, self.binding_, self.fitted = fitted.bound_, fitted.binding_, fitted
        self.input_kind = "features"
        self.reset()

    def box_proba(self, X):
        out = np.zeros((len(X), len(self.bound_.box_classes), self.bound_.structure.n_classes))
        for b, clf in self.fitted.classifiers_.items():
            out[:, b, clf.classes_] = clf.predict_proba(X)
        return out


def test_any_recognizer_with_box_probabilities_works():
    native = make_controller("nb")
    other = Controller(ProbaRecognizer(recognizer("nb")), synthetic()[3], fs=FS,
                       calibration=native.calibration)
    stream = build_stream(STREAM)[0]
    got, expected = run(other, stream), run(native, stream)
    assert keys(got, confidence=False) == keys(expected, confidence=False)
    assert [e.confidence for e in got] == pytest.approx([e.confidence for e in expected])


def test_simulated_user_retries_and_metrics():
    seq = movement_sequences(structure())[0]
    steps = [(s.box, s.movement) for s in seq]
    classes = step_classes(structure(), seq, recognizer("nb").binding_)

    def perform(controller, attempts):
        rests = iter(range(100))
        outcome = perform_sequence(
            controller, len(seq), lambda k, a: contraction(int(classes[k]), 1800, which=a % 2),
            lambda: rest(1200, seed=next(rests)), chunk=50, max_attempts=attempts)
        return outcome, score_outcome(outcome, steps, FS)

    outcome, metrics = perform(make_controller("nb"), 1)
    assert metrics["n_contractions"] == len(seq) == metrics["n_decisions"]
    assert metrics["missed"] == metrics["false_activations"] == 0
    assert metrics["success"] == (metrics["n_correct_prefix"] == len(seq))
    assert 1000 < metrics["median_response_ms"] < 1700 and metrics["median_latency_ms"] > 0
    # svl's confidence (a softmax of votes and margins) stays below 0.8 in these boxes.
    outcome, metrics = perform(make_controller("svl", reject_below=0.9), 2)
    assert metrics["n_contractions"] == metrics["n_rejected"] == 2 * len(seq)
    assert not metrics["success"] and metrics["final_state_ok"] and outcome.final_state == [0]


def test_folded_scores_of_an_svc_with_one_vs_rest_decisions_are_its_pairs():
    """An SVC's coef_ rows are class pairs whatever decision_function_shape says; the folded
    scorer read them as one score per class under "ovr" (an IndexError in the 6-class box,
    other classes in the 3-class ones)."""
    from ctxnet.online import Controller
    from ctxnet.recognizers import ContextRecognizer
    from tests.test_online_fixtures import FS, rest, structure

    _, _, windows, features, X = synthetic()
    rec = ContextRecognizer(structure(), SVC(kernel="linear"), binding="random",
                            random_state=1).fit(X, windows.y)
    folded = Controller(rec, features, fs=FS, fold_linear=True).calibrate(rest(3000, seed=99))
    for box, clf in rec.classifiers_.items():
        assert clf.steps[-1][1].decision_function_shape == "ovr"
        enter(rec, box)
        got = [folded.decide_segment(w, apply=False).predicted_class for w in windows.X[::4]]
        np.testing.assert_array_equal(got, clf.predict(X[::4]))

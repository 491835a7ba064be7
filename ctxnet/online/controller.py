"""The online prosthesis controller: the paper's live cycle inside a box, on a stream.

The prosthesis *listens*; an *onset* of a contraction is detected from the signal
envelope; the signal is recorded until the *offset* or the *timeout* T; the classifier of
the current box recognises the recorded segment; the prosthesis performs the movement
(opening or closing a box) and listens again (Fig. "Time scheme of human and prosthesis
activity inside a box"). :class:`Controller` does this for any fitted recognizer with the
box state machine (``reset``, ``apply``, ``state``, ``bound_``) and a scorer
(:mod:`ctxnet.online.scorers`): the scikit-learn context recognizers and CtxNet.

One contraction, one decision (:meth:`Controller.decide_segment`): the segment is cut into
windows exactly as offline (``window_ms`` long, every ``step_ms``, from the segment's
start, the tail shorter than a window dropped); a segment shorter than one window is
replaced by the last full window ending at its stop, taken from the ring buffer (it then
begins before the onset). Windows holding dropped (NaN/inf) samples are left out. Each
window is scored by the current box's classifier and the scores are combined (mean by
default, see :mod:`ctxnet.online.scoring`) into one class of the box and a confidence in
[0, 1]. With a rest veto (:mod:`~ctxnet.online.veto`) the segment is first asked whether
it is rest: if so, a ``vetoed`` event and no state change. Below ``reject_below`` the
decision is *rejected*: a ``rejected`` event and no state change. Otherwise the transition
is applied and ``decision`` (plus ``box_opened`` or ``box_closed``) events are emitted.

Invalid input: rows of a chunk holding NaN or inf are reported by one ``invalid_input``
event per chunk and *dropped*: stored as 0 and flagged invalid in the ring buffer, they
never reach the envelope, the detector or a window, and the clock still counts them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ctxnet.data import cut_windows, ms_to_samples
from ctxnet.online.buffer import RingBuffer
from ctxnet.online.detector import DetectorConfig, OnsetDetector
from ctxnet.online.envelope import Envelope, calibrate_rest
from ctxnet.online.events import (
    BOX_CLOSED,
    BOX_OPENED,
    DECISION,
    INVALID_INPUT,
    OFFSET,
    REJECTED,
    TIMEOUT,
    VETOED,
    Event,
)
from ctxnet.online.scorers import fitted_window, make_scorer, torch_threads
from ctxnet.online.scoring import COMBINE, combine
from ctxnet.online.serialize import load_controller, save_controller

LOW_CONFIDENCE, TOO_SHORT = "low_confidence", "too_short"


@dataclass(frozen=True)
class SegmentDecision:
    """The decision on one segment (``predicted_class`` is None when nothing was scored).

    ``opened``/``closed`` say what the transition does (or would do, when rejected or not
    applied); ``mean_scores`` are the combined ranking scores of ``classes``.
    """

    box: int
    predicted_class: int | None
    movement: str | None
    confidence: float
    n_windows: int
    rejected: bool
    reason: str | None = None
    opened: int | None = None
    closed: int | None = None
    classes: tuple[int, ...] = ()
    mean_scores: tuple[float, ...] = ()


class Controller:
    """Streaming box state machine with onset detection, rejection and timestamped events.

    Parameters
    ----------
    recognizer : fitted recognizer
        With ``reset``, ``apply``, ``state``, ``bound_`` and per-box scores
        (``classifiers_`` or ``box_proba``); ``input_kind`` ``"features"`` (default) or
        ``"windows"`` says whether it takes feature rows or raw windows. The controller
        drives the recognizer's own state machine (and resets it now): one live
        controller per recognizer object.
    features : fitted transformer or None
        Windows ``(n, T, C)`` -> feature rows (e.g. ``DWTFeatures``); required for
        ``input_kind="features"``.
    fs : float or None
        Sampling rate in Hz (default: the recognizer's ``fs_``).
    window_ms, step_ms : float
        Windowing of a segment, as offline (500 ms, non-overlapping by default).
    combine : {"mean", "vote"}
    score : {"auto", "proba", "decision", "predict"}
        Per-window scores (see :mod:`ctxnet.online.scoring`).
    temperature : float
        Softmax temperature turning decision scores into a confidence.
    reject_below : float
        Decisions with a confidence below this are rejected (0: never).
    detector : DetectorConfig, mapping or None
        Envelope and onset/offset settings (default :class:`DetectorConfig`).
    calibration : RestCalibration or None
        A stored rest calibration; otherwise call :meth:`calibrate` before streaming.
    scorer : object or None
        A box scorer overriding the recognizer's own (e.g. onnxruntime).
    fold_linear : bool
        Score linear box pipelines (``svl``) by one folded matrix product
        (:class:`~ctxnet.online.scorers.FoldedLinearScorer`): same decisions up to
        rounding, a fraction of scikit-learn's per-call overhead.
    veto : RestVeto or None
        Fitted rest-vs-active model asked about every detected segment first (None: no
        veto).
    threads : int or None
        torch's intra-op threads while deciding (None: as they are). One thread is
        fastest for these small networks; with more, torch's thread pool fights the
        feature extractor's own single-threaded BLAS, which made a CtxNet decision tens
        of times slower on two cores. (Changing OpenMP's thread count per decision, e.g.
        with threadpoolctl, is as slow: only torch's own setting is switched.)
    """

    def __init__(self, recognizer, features=None, *, fs=None, window_ms=500.0, step_ms=None,
                 combine="mean", score="auto", temperature=1.0, reject_below=0.0,
                 detector=None, calibration=None, scorer=None, fold_linear=False, threads=1,
                 veto=None):
        fs = fs if fs is not None else getattr(recognizer, "fs_", None)
        if fs is None or not float(fs) > 0:
            raise ValueError("the controller needs the sampling rate: pass fs=...")
        self.input_kind = getattr(recognizer, "input_kind", "features")
        if self.input_kind == "features" and features is None:
            raise ValueError(f"{type(recognizer).__name__} takes feature rows: pass the fitted "
                             "feature extractor as features=...")
        if combine not in COMBINE:
            raise ValueError(f"combine must be one of {COMBINE}, not {combine!r}")
        if not temperature > 0 or not 0 <= reject_below <= 1:
            raise ValueError("temperature must be > 0 and reject_below in [0, 1]")
        self.recognizer = recognizer
        self.features = features
        self.fs = float(fs)
        self.window_ms, self.step_ms = float(window_ms), None if step_ms is None else float(step_ms)
        self.window = self._samples(self.window_ms)
        self.step = self._samples(self.step_ms or self.window_ms)
        fitted = fitted_window(recognizer, features, self.input_kind)
        if fitted is not None and fitted != self.window:
            raise ValueError(f"the model was fitted on windows of {fitted} samples, but "
                             f"window_ms={self.window_ms:g} at fs={self.fs:g} Hz gives "
                             f"{self.window}: is fs (or window_ms) right?")
        self.combine, self.score = combine, score
        self.temperature, self.reject_below = float(temperature), float(reject_below)
        self.detector_config = (detector if isinstance(detector, DetectorConfig)
                                else DetectorConfig(**dict(detector or {})))
        self.fold_linear = bool(fold_linear)
        self.scorer = scorer if scorer is not None else make_scorer(recognizer, score, fold_linear)
        self.threads = None if threads is None else int(threads)
        if veto is not None and getattr(veto, "model_", None) is None:
            raise ValueError("veto must be a fitted RestVeto (call fit(rest, active) first)")
        self.veto = veto
        self.calibration = None
        recognizer.reset()
        if calibration is not None:
            self._setup(calibration)

    # -- set-up ------------------------------------------------------------------------
    def _samples(self, ms: float) -> int:
        n = ms_to_samples(ms, self.fs)  # the rounding of ctxnet.data's windowing
        if n < 1:
            raise ValueError(f"{ms} ms is less than one sample at {self.fs} Hz")
        return n

    def calibrate(self, rest) -> Controller:
        """Rest calibration from a rest recording ``(n, C)`` or a list of them; resets."""
        self._setup(calibrate_rest(rest, self.detector_config, self.fs))
        return self

    def _setup(self, calibration) -> None:
        self.calibration = calibration
        self._envelope = Envelope(self.detector_config, self.fs, calibration.scale)
        self._detector = OnsetDetector(self.detector_config, self.fs, calibration)
        # Large chunks are processed in blocks of one window, so the buffer needs T, one
        # window (short segments), the offset debounce and one block.
        d = self._detector
        capacity = d.n_timeout + d.n_off + 2 * self.window + 1
        self._buffer = RingBuffer(capacity, len(calibration.scale))
        self.reset()

    def reset(self) -> None:
        """Back to the initial box and a fresh stream (the calibration is kept)."""
        self.recognizer.reset()
        if self.calibration is not None:
            self._envelope.reset()
            self._detector.reset()
            self._buffer.clear()

    # -- state -------------------------------------------------------------------------
    @property
    def state(self) -> list[int]:
        """The stack of open boxes, initial box first (a copy)."""
        return list(self.recognizer.state_)

    @property
    def current_box(self) -> int:
        return int(self.recognizer.state_[-1])

    @property
    def n_channels(self) -> int | None:
        return None if self.calibration is None else len(self.calibration.scale)

    @property
    def thresholds(self) -> tuple[float, float]:
        """Onset and offset thresholds of the envelope at the calibration's rest level."""
        self._require_calibration()
        level = self._detector.calibrated_level
        return self.detector_config.on_ratio * level, self.detector_config.off_ratio * level

    @property
    def rest_level(self) -> float:
        """The detector's (adaptive) rest level of the envelope at the latest sample."""
        self._require_calibration()
        return self._detector.level

    @property
    def samples_seen(self) -> int:
        """Samples streamed since the last reset (the clock)."""
        return 0 if self.calibration is None else self._buffer.total

    def envelope(self, signal) -> np.ndarray:
        """Envelope of a whole signal from a fresh filter state (for plots and checks)."""
        self._require_calibration()
        x = np.asarray(signal, dtype=np.float64)
        return Envelope(self.detector_config, self.fs, self.calibration.scale).process(x)

    def threshold_curves(self, envelope) -> tuple[np.ndarray, np.ndarray]:
        """Onset and offset thresholds at every sample of a whole stream's ``envelope``."""
        self._require_calibration()
        env = np.asarray(envelope, dtype=np.float64)
        detector = OnsetDetector(self.detector_config, self.fs, self.calibration)
        detector.trace = []
        detector.process(env, np.arange(env.size), env.size)
        levels = np.concatenate([*detector.trace, np.empty(0)])
        return self.detector_config.on_ratio * levels, self.detector_config.off_ratio * levels

    def _require_calibration(self) -> None:
        if self.calibration is None:
            raise RuntimeError("the controller is not calibrated: call calibrate(rest) with a "
                               "rest recording first")

    # -- one contraction ---------------------------------------------------------------
    def decision_threads(self):
        """Context with torch on ``threads`` threads (how every decision runs)."""
        return torch_threads(self.threads)

    def segment_windows(self, segment, valid=None) -> np.ndarray:
        """The segment's windows ``(n, window, C)``, windows with invalid samples left out."""
        segment = np.asarray(segment, dtype=np.float64)
        if segment.ndim != 2 or segment.shape[0] < self.window:
            raise ValueError(f"a segment must be (n_samples >= {self.window}, n_channels); got "
                             f"shape {segment.shape}")
        windows = cut_windows(segment, self.window, self.step)  # exactly as offline
        n = len(windows)
        if valid is not None:
            bad = np.concatenate([[0], np.cumsum(~np.asarray(valid, dtype=bool))])
            starts = np.arange(n) * self.step
            windows = windows[bad[starts + self.window] == bad[starts]]
        return np.ascontiguousarray(windows)

    def decide_segment(self, segment, valid=None, *, apply=True) -> SegmentDecision:
        """Decide one segment ``(n_samples, C)`` in the current box.

        Used by the streaming path for every contraction; call it directly to decide a
        segment offline. ``valid`` flags the samples to use (default all); with
        ``apply=False`` the state is left as it is. Rejected decisions never change it.
        """
        box = self.current_box
        windows = self.segment_windows(segment, valid)
        if windows.shape[0] == 0:
            return SegmentDecision(box, None, None, 0.0, 0, True, INVALID_INPUT)
        with self.decision_threads():
            X = self.features.transform(windows) if self.input_kind == "features" else windows
            scores = self.scorer.scores(box, X)
        best, confidence, mean = combine(scores, self.combine, self.temperature)
        cls = int(scores.classes[best])
        transition = self.recognizer.bound_.transitions[box][cls]
        rejected = confidence < self.reject_below
        if apply and not rejected:
            self.recognizer.apply(box, cls)
        return SegmentDecision(
            box, cls, transition.movement, confidence, int(windows.shape[0]), bool(rejected),
            LOW_CONFIDENCE if rejected else None,
            None if transition.is_close else transition.child, box if transition.is_close else None,
            tuple(int(c) for c in scores.classes), tuple(float(m) for m in mean))

    # -- the stream --------------------------------------------------------------------
    def process(self, chunk) -> list[Event]:
        """Feed the next samples ``(n, C)`` (any n; one sample may be ``(C,)``); events."""
        self._require_calibration()
        chunk = np.asarray(chunk, dtype=np.float64)
        if chunk.ndim == 1:
            chunk = chunk[None, :]
        if chunk.ndim != 2 or chunk.shape[1] != self.n_channels:
            raise ValueError(f"chunks must be (n_samples, {self.n_channels}) like the rest "
                             f"calibration; got shape {chunk.shape}")
        events: list[Event] = []
        valid = np.isfinite(chunk).all(axis=1)
        invalid = None
        if not valid.all():
            bad = np.flatnonzero(~valid) + self._buffer.total
            invalid = self._event(INVALID_INPUT, int(bad[0]), start=int(bad[0]),
                                  stop=int(bad[-1]) + 1, n_samples=int(bad.size))
            chunk = np.where(valid[:, None], chunk, 0.0)
        for lo in range(0, chunk.shape[0], self.window):
            self._process_block(chunk[lo:lo + self.window], valid[lo:lo + self.window], events)
        if invalid is not None:  # in time order, with the state at its first bad sample
            at = sum(e.sample < invalid.sample for e in events)
            events.insert(at, replace(invalid, state=events[at - 1].state if at else invalid.state))
        return events

    def _process_block(self, block, valid, events: list[Event]) -> None:
        first = self._buffer.total
        self._buffer.push(block, valid)
        positions = first + np.flatnonzero(valid)
        env = self._envelope.process(block[valid])
        for det in self._detector.process(env, positions, first + block.shape[0]):
            events.append(self._event(det.kind, det.sample, start=det.start, stop=det.stop))
            if det.kind in (OFFSET, TIMEOUT):
                events += self._decide_detected(det)

    def _decide_detected(self, det) -> list[Event]:
        tick = time.perf_counter()
        # A segment shorter than a window: the last full window ending at its stop.
        first = min(det.start, det.stop - self.window)
        if first < self._buffer.oldest:  # only before one window has streamed
            return [self._event(REJECTED, det.sample, start=det.start, stop=det.stop,
                                box=self.current_box, detail=TOO_SHORT)]
        segment, valid = self._buffer.get(first, det.stop)
        if self.veto is not None:
            vetoed = self._veto(segment, valid, det, tick)
            if vetoed is not None:
                return vetoed
        d = self.decide_segment(segment, valid)
        latency = (time.perf_counter() - tick) * 1000.0
        common = dict(start=det.start, stop=det.stop, box=d.box, predicted_class=d.predicted_class,
                      movement=d.movement, confidence=d.confidence, n_windows=d.n_windows,
                      latency_ms=latency)
        if d.rejected:
            return [self._event(REJECTED, det.sample, detail=d.reason, **common)]
        out = [self._event(DECISION, det.sample, **common)]
        if d.opened is not None:
            out.append(self._event(BOX_OPENED, det.sample, box=d.opened))
        if d.closed is not None:
            out.append(self._event(BOX_CLOSED, det.sample, box=d.closed))
        return out

    def _veto(self, segment, valid, det, tick) -> list[Event] | None:
        """The ``vetoed`` event of a rest segment, else None."""
        windows = self.segment_windows(segment, valid)
        if windows.shape[0] == 0:
            return None  # decide_segment reports the invalid segment
        is_rest, p_rest = self.veto.vetoes(windows)
        if not is_rest:
            return None
        return [self._event(VETOED, det.sample, start=det.start, stop=det.stop,
                            box=self.current_box, confidence=p_rest,
                            latency_ms=(time.perf_counter() - tick) * 1000.0)]

    def _event(self, kind: str, sample: int, **fields) -> Event:
        return Event(kind, int(sample), sample / self.fs, tuple(self.recognizer.state_), **fields)

    # -- persistence -------------------------------------------------------------------
    def settings(self) -> dict:
        """The decision settings (JSON-ready), as the constructor takes them."""
        return {"fs": self.fs, "window_ms": self.window_ms, "step_ms": self.step_ms,
                "combine": self.combine, "score": self.score, "temperature": self.temperature,
                "reject_below": self.reject_below, "fold_linear": self.fold_linear,
                "threads": self.threads}

    def save(self, path):
        """Write the fitted controller to the folder ``path`` (see :mod:`.serialize`)."""
        return save_controller(self, path)

    @classmethod
    def load(cls, path) -> Controller:
        """A controller written by :meth:`save`, behaving identically (fresh stream)."""
        return load_controller(path, cls)

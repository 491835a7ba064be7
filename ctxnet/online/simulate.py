"""A simulated user in the loop: movement sequences performed on a controller.

:func:`perform_sequence` streams, chunk by chunk, what a user of the prosthesis produces:
rest, the contraction of the first step's class, rest, ... For each step the user
contracts, then rests while the prosthesis decides; if it did not move (the contraction
was rejected, vetoed or never detected) the user tries again, up to ``max_attempts`` times; a
wrong movement is not corrected (the sequence has failed). :func:`score_outcome` turns
what happened into the replay's metrics.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ctxnet.online.events import DECISION, OFFSET, ONSET, REJECTED, TIMEOUT, VETOED, Event


@dataclass
class Outcome:
    """Everything one performed sequence produced.

    Attributes
    ----------
    events : list of Event
    contractions : list of (start, stop, step, attempt)
        True contraction intervals (absolute samples) with the step they perform.
    rests : list of (start, stop)
        True rest intervals.
    final_state : list of int
    signal, envelope : ndarray or None
        The whole stream and its envelope (kept on request, for plots).
    thresholds : tuple of ndarray or None
        The onset and offset thresholds at every sample (they follow the adaptive rest
        level).
    """

    events: list[Event] = field(default_factory=list)
    contractions: list[tuple[int, int, int, int]] = field(default_factory=list)
    rests: list[tuple[int, int]] = field(default_factory=list)
    final_state: list[int] = field(default_factory=list)
    signal: np.ndarray | None = None
    envelope: np.ndarray | None = None
    thresholds: tuple[np.ndarray, np.ndarray] | None = None


def perform_sequence(controller, n_steps: int, contraction: Callable[[int, int], np.ndarray],
                     rest: Callable[[], np.ndarray], *, chunk: int, max_attempts: int = 1,
                     keep_signal: bool = False) -> Outcome:
    """Stream one sequence of ``n_steps`` contractions through ``controller`` (reset first).

    Parameters
    ----------
    controller : Controller
        Calibrated.
    n_steps : int
    contraction : callable
        ``contraction(step, attempt) -> (n, C)`` signal of that attempt.
    rest : callable
        ``rest() -> (n, C)``: the next rest piece.
    chunk : int
        Samples per chunk fed to the controller (the acquisition block).
    max_attempts : int
        Attempts per step while the prosthesis does not move.
    keep_signal : bool
        Keep the streamed signal in the outcome.
    """
    controller.reset()
    out = Outcome()
    pieces: list[np.ndarray] = []

    def feed(x: np.ndarray) -> tuple[int, int]:
        begin = controller.samples_seen
        for lo in range(0, x.shape[0], chunk):
            out.events.extend(controller.process(x[lo:lo + chunk]))
        if keep_signal:
            pieces.append(x)
        return begin, controller.samples_seen

    out.rests.append(feed(rest()))
    for step in range(n_steps):
        for attempt in range(max_attempts):
            mark = len(out.events)
            begin, end = feed(contraction(step, attempt))
            out.contractions.append((begin, end, step, attempt))
            out.rests.append(feed(rest()))  # the decision comes at the offset, in here
            if any(e.kind == DECISION for e in out.events[mark:]):
                break
    out.final_state = controller.state
    if keep_signal:  # now: the controller may be calibrated anew later
        out.signal = np.concatenate(pieces)
        out.envelope = controller.envelope(out.signal)
        out.thresholds = controller.threshold_curves(out.envelope)
    return out


def first_overlap(start: int, stop: int, intervals) -> int | None:
    """The first interval that the segment ``[start, stop)`` overlaps, or None."""
    for k, (begin, end, *_) in enumerate(intervals):
        if start < end and begin < stop:
            return k
    return None


def _common_prefix(a, b) -> int:
    n = 0
    while n < min(len(a), len(b)) and tuple(a[n]) == tuple(b[n]):
        n += 1
    return n


def score_outcome(outcome: Outcome, intended: Sequence[tuple[int, str]], fs: float) -> dict:
    """Metrics of one performed sequence.

    ``intended`` lists the (box, movement) of each step. ``success``: the accepted
    decisions are exactly the intended ones, in order (so every step reached its intended
    state and the sequence ends in the intended state); ``final_state_ok``: it ends with
    only the initial box open (possibly by luck); ``n_correct_prefix``: steps performed
    right before the first wrong or missing one; ``n_contractions``: attempts made;
    A segment (onset to offset or timeout) that overlaps a contraction belongs to it,
    even when its onset came a little early, in the rest before; one that overlaps none
    is rest. ``false_activations``: segments of rest only; ``false_movements``: accepted
    decisions (state changes) whose segment overlaps no contraction (rest only);
    ``vetoed_rest`` / ``vetoed_contractions``: segments the rest veto stopped, of rest
    only / overlapping a contraction; ``missed``: contractions no segment overlaps;
    ``not_acted``: contractions the prosthesis did not act on (no decision of a segment
    overlapping it). Latencies in ms: ``latency`` is the processing time of a decision
    (from the offset/timeout detection to the movement), ``detection_delay`` the onset
    detection after the true onset (negative for an early one), ``response`` the
    decision after the true onset.
    """
    events = outcome.events
    decisions = [e for e in events if e.kind == DECISION]
    performed = [(e.box, e.movement) for e in decisions]
    def contraction_of(e: Event) -> int | None:  # the contraction a segment belongs to
        return first_overlap(e.start, e.stop, outcome.contractions)

    onset_of = {e.start: e for e in events if e.kind == ONSET}
    segments = [e for e in events if e.kind in (OFFSET, TIMEOUT) and e.start in onset_of]
    in_contraction, at_rest = {}, 0  # the first onset of each contraction; rest-only ones
    for seg in segments:
        k = contraction_of(seg)
        if k is None:
            at_rest += 1
        else:
            in_contraction.setdefault(k, onset_of[seg.start])

    def after_onset(k: int, e: Event) -> float:
        return (e.sample - outcome.contractions[k][0]) * 1000.0 / fs

    delays = [after_onset(k, e) for k, e in in_contraction.items()]
    response = [after_onset(k, e) for e in decisions if (k := contraction_of(e)) is not None]
    latency = [e.latency_ms for e in events
               if e.kind in (DECISION, REJECTED, VETOED) and e.latency_ms is not None]
    acted = {k for e in decisions if (k := contraction_of(e)) is not None}
    vetoed = [e for e in events if e.kind == VETOED]
    rest_s = sum(end - begin for begin, end in outcome.rests) / fs

    def median(values):
        return float(np.median(values)) if values else float("nan")

    return {
        "n_steps": len(intended),
        "success": performed == [tuple(s) for s in intended],
        "final_state_ok": outcome.final_state == [0],
        "n_correct_prefix": _common_prefix(performed, intended),
        "n_contractions": len(outcome.contractions),
        "n_decisions": len(decisions),
        "n_rejected": sum(e.kind == REJECTED for e in events),
        "missed": len(outcome.contractions) - len(in_contraction),
        "false_activations": at_rest,
        "false_movements": sum(contraction_of(e) is None for e in decisions),
        "vetoed_rest": sum(contraction_of(e) is None for e in vetoed),
        "vetoed_contractions": sum(contraction_of(e) is not None for e in vetoed),
        "not_acted": len(outcome.contractions) - len(acted),
        "rest_seconds": rest_s,
        "median_latency_ms": median(latency),
        "max_latency_ms": max(latency) if latency else float("nan"),
        "median_detection_delay_ms": median(delays),
        "median_response_ms": median(response),
    }

"""Timestamped events of the online controller.

Every event carries the absolute sample index at which it became known (``sample``,
counted from the start of the stream, invalid samples included) and the same instant in
seconds (``time = sample / fs``). The remaining fields depend on the kind:

============== =====================================================================
kind           meaning and fields
============== =====================================================================
onset          contraction detected; ``start``: first sample of the contraction
offset         contraction ended; ``start``/``stop``: the recorded segment
timeout        no offset within T; ``start``/``stop``: the segment (``stop - start = T``)
decision       ``box`` decided ``predicted_class`` -> ``movement`` with ``confidence``;
               ``latency_ms``: processing time of the decision; ``n_windows``
box_opened     ``box``: the box entered by the decision
box_closed     ``box``: the box left by the decision
vetoed         the rest veto recognised the segment as rest: no state change;
               ``start``/``stop``: the segment, ``confidence``: its probability of rest
rejected       no state change; ``detail``: ``low_confidence`` (then ``predicted_class``
               and ``confidence`` are set), ``invalid_input`` or ``too_short``
invalid_input  NaN/inf samples in a chunk; ``start``/``stop``: first and one past the
               last affected sample, ``n_samples``: how many; they are dropped
============== =====================================================================

``state`` is the stack of open boxes (initial box first) right after the event.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

ONSET, OFFSET, TIMEOUT = "onset", "offset", "timeout"
DECISION, BOX_OPENED, BOX_CLOSED = "decision", "box_opened", "box_closed"
REJECTED, VETOED, INVALID_INPUT = "rejected", "vetoed", "invalid_input"
KINDS = (ONSET, OFFSET, TIMEOUT, DECISION, BOX_OPENED, BOX_CLOSED, REJECTED, VETOED,
         INVALID_INPUT)

#: Fields that measure the machine rather than the behaviour (left out of :meth:`Event.key`).
TIMING_FIELDS = ("latency_ms",)


@dataclass(frozen=True)
class Event:
    """One event of the controller (see the module docstring for the kinds)."""

    kind: str
    sample: int
    time: float
    state: tuple[int, ...] = ()
    start: int | None = None
    stop: int | None = None
    box: int | None = None
    predicted_class: int | None = None
    movement: str | None = None
    confidence: float | None = None
    n_windows: int | None = None
    n_samples: int | None = None
    latency_ms: float | None = None
    detail: str | None = None

    def key(self) -> tuple:
        """Everything but the timing fields: equal keys mean equal behaviour."""
        return tuple(getattr(self, f.name) for f in fields(self) if f.name not in TIMING_FIELDS)

    def to_dict(self) -> dict:
        """Plain mapping (``state`` as ``"0-4"``) for CSV and JSON."""
        out = asdict(self)
        out["state"] = "-".join(str(b) for b in self.state)
        return out


def of_kind(events, *kinds: str) -> list[Event]:
    """The events of the given kinds, in order."""
    return [e for e in events if e.kind in kinds]

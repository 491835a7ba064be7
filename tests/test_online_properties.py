"""Property tests: random streams and chunkings never break the state machine."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from ctxnet.online.events import BOX_CLOSED, BOX_OPENED, DECISION, INVALID_INPUT, REJECTED
from tests.test_online_fixtures import (
    contraction,
    keys,
    make_controller,
    rest,
    structure,
    valid_state,
)

# One contraction: rest before it (samples), its class and length, and maybe a block of
# NaN or -inf samples (where in the pair, how long) on one channel or all.
CONTRACTION = st.tuples(
    st.integers(0, 1200), st.integers(0, 5), st.integers(30, 1900),
    st.one_of(st.none(), st.tuples(st.sampled_from([np.nan, -np.inf]), st.floats(0, 1),
                                   st.integers(1, 400), st.booleans())))


def make_stream(contractions, seed) -> np.ndarray:
    rng = np.random.default_rng(seed)
    parts = []
    for k, (n_rest, cls, n, bad) in enumerate(contractions):
        signal = contraction(cls, which=int(rng.integers(2)))
        start = int(rng.integers(0, signal.shape[0] - n + 1))
        pair = np.concatenate([rest(n_rest, seed=seed + k), signal[start:start + n]])
        if bad is not None:
            value, where, length, all_channels = bad
            at = int(where * (pair.shape[0] - 1))
            pair[at:at + length, slice(None) if all_channels else int(rng.integers(8))] = value
        parts.append(pair)
    return np.concatenate([*parts, rest(600, seed=seed + 7919)])


def stream_events(controller, stream, chunks):
    """Feed ``stream`` in chunks of the cycled sizes; check the state after every chunk."""
    events, lo, k, bounds = [], 0, 0, structure().boxes
    while lo < stream.shape[0]:
        before = controller.state
        new = controller.process(stream[lo:lo + chunks[k % len(chunks)]])
        state = controller.state
        assert valid_state(structure(), state)
        for e in new:
            assert valid_state(structure(), list(e.state))
            if e.kind == DECISION:
                # Decided in the box open at that moment, with one of its classes.
                assert e.box == before[-1]
                assert e.predicted_class in controller.recognizer.bound_.box_classes[e.box]
                assert 0.0 <= e.confidence <= 1.0
                before = list(e.state)
            elif e.kind == REJECTED:
                assert list(e.state) == before
            elif e.kind in (BOX_OPENED, BOX_CLOSED):
                assert bounds[e.box].parent is not None
        assert before == state
        events += new
        lo += chunks[k % len(chunks)]
        k += 1
    return events


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(contractions=st.lists(CONTRACTION, min_size=1, max_size=6),
       chunks=st.lists(st.integers(3, 700), min_size=1, max_size=5),
       seed=st.integers(0, 1000), reject=st.sampled_from([0.0, 0.6]))
def test_random_streams_keep_a_valid_state(contractions, chunks, seed, reject):
    controller = make_controller("nb", reject_below=reject, detector={"timeout_s": 1.0})
    stream = make_stream(contractions, seed)
    events = stream_events(controller, stream, chunks)
    event(f"{sum(e.kind in (DECISION, REJECTED) for e in events)} decisions")
    samples = [e.sample for e in events]
    assert samples == sorted(samples)
    n_bad = int((~np.isfinite(stream).all(axis=1)).sum())
    assert sum(e.n_samples for e in events if e.kind == INVALID_INPUT) == n_bad
    # The chunking changes nothing but how invalid input is reported.
    whole = make_controller("nb", reject_below=reject, detector={"timeout_s": 1.0})
    same = keys(e for e in whole.process(stream) if e.kind != INVALID_INPUT)
    assert keys(e for e in events if e.kind != INVALID_INPUT) == same

"""Shared, cached material of the online tests: a small synthetic recognizer and streams.

Not a test module by content: the ``test_online*`` name keeps it with the suite it serves.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np

from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures
from ctxnet.online import Controller
from ctxnet.recognizers import ContextRecognizer
from tests.conftest import CONF

FS = 1000.0
# The synthetic generator's sensor noise (noise 0.05 x reference 0.3 x output gain 0.1):
# what its electrodes show at rest.
REST_STD = 0.0015


@lru_cache(maxsize=None)
def structure() -> BoxStructure:
    return BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")


@lru_cache(maxsize=None)
def synthetic():
    """Recordings (2 per class, 2 s at 1000 Hz), their windows and DWT features."""
    source = SyntheticEMG(n_subjects=1, n_trials=2, trial_seconds=2, sampling_rate=FS,
                          hard_subject=None)
    recs, labels, _ = source.recordings()
    windows = source.windows()
    features = DWTFeatures().fit(windows.X)
    return recs, np.asarray(labels), windows, features, features.transform(windows.X)


@lru_cache(maxsize=None)
def recognizer(base: str = "nb") -> ContextRecognizer:
    _, _, windows, _, X = synthetic()
    return ContextRecognizer(structure(), base, binding="random", random_state=1).fit(X, windows.y)


def rest(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(0.0, REST_STD, (n, 8))


def make_controller(base: str = "nb", **params) -> Controller:
    """A calibrated controller over the cached recognizer (its state is reset)."""
    features = synthetic()[3]
    return Controller(recognizer(base), features, fs=FS, **params).calibrate(rest(3000, seed=99))


def contraction(cls: int, n: int | None = None, which: int = 0) -> np.ndarray:
    """The ``which``-th synthetic recording of class ``cls`` (first ``n`` samples)."""
    recs, labels = synthetic()[:2]
    signal = [r.signal for r, y in zip(recs, labels, strict=True) if y == cls][which]
    return signal if n is None else signal[:n]


def build_stream(parts) -> tuple[np.ndarray, list[tuple[int, int, int]]]:
    """Concatenate ``("rest", n)`` and ``(cls, n)`` parts; the contraction intervals."""
    pieces, truth, at = [], [], 0
    for k, (what, n) in enumerate(parts):
        x = rest(n, seed=k) if what == "rest" else contraction(what, n)
        if what != "rest":
            truth.append((at, at + x.shape[0], what))
        pieces.append(x)
        at += x.shape[0]
    return np.concatenate(pieces), truth


def run(controller, stream: np.ndarray, chunk: int = 40) -> list:
    events = []
    for lo in range(0, stream.shape[0], chunk):
        events += controller.process(stream[lo:lo + chunk])
    return events


def keys(events, confidence: bool = True) -> list[tuple]:
    """What the events say (timing left out; confidence too, on request)."""
    return [(e if confidence else replace(e, confidence=None)).key() for e in events]


def enter(recognizer, box: int) -> None:
    """Put the state machine in ``box`` (its ancestors open below it)."""
    chain, b = [], box
    while b is not None:
        chain.append(b)
        b = recognizer.bound_.structure.boxes[b].parent
    recognizer.state_ = chain[::-1]


def valid_state(structure_, state) -> bool:
    """Initial box first, then each box a child of the one below it."""
    boxes = structure_.boxes
    pairs = zip(state, state[1:], strict=False)
    return len(state) >= 1 and state[0] == 0 and all(boxes[c].parent == p for p, c in pairs)

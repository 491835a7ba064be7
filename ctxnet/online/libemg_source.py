"""LibEMG's streamers as the controller's input (``pip install ctxnet[libemg]``).

LibEMG (Eddy et al. 2023) reads Myo, Delsys, OyMotion, SiFi, OpenBCI, EMaGer, MindRove and
other devices in a streamer process that writes into shared memory: a buffer ``emg`` of
shape ``(buffer, n_channels)`` holding the newest sample *first*, and a counter
``emg_count`` of the samples written since the streamer started.
:class:`LibEMGSource` polls a :class:`libemg.data_handler.OnlineDataHandler` over that
memory (``get_data(filter=False)``: the controller does its own filtering), turns each
poll's new rows back into time order (oldest first) and hands them on, e.g. to
:meth:`ctxnet.online.Controller.process`. When more samples arrived between two polls than
the buffer holds, the oldest are gone: it warns with the count (poll faster or enlarge
the buffer) and passes on what is left.

The buffer and its counter are two shared variables, written one after the other by the
streamer (buffer, then counter) and read one after the other by ``get_data`` (buffer,
then counter), each under its own lock: a poll can see the counter count a block the
buffer does not hold yet, or the buffer hold a block not counted yet (a streamer
descheduled between its two writes makes this likely on a loaded machine). So each poll
reads the counter in one ``get_data`` call and the buffer in the next: the buffer then
holds at least every sample counted. The counter is only the first guess: the number of
new rows is the shift that lines the buffer up with the one of the previous poll (the
guess, then larger shifts, then smaller ones), and only where no shift lines up (more
arrived than the buffer holds) does the counter decide alone; a flat signal lines up
everywhere, and its rows are the same whichever poll passes them on. The first poll has
no earlier buffer: with ``from_start`` it trusts the counter, so poll once before the
streamer starts where the very first samples matter.

This module imports nothing of LibEMG itself: it only calls the handler's ``get_data``,
so it works with any object that behaves like one (and the package without LibEMG).
"""

from __future__ import annotations

import itertools
import time
import warnings
from collections.abc import Callable, Iterator

import numpy as np


class SamplesLost(UserWarning):
    """More samples arrived between two polls than LibEMG's buffer holds."""


class LibEMGSource:
    """New samples of one modality of a LibEMG ``OnlineDataHandler``, oldest first.

    Parameters
    ----------
    handler : libemg.data_handler.OnlineDataHandler
        Attached to the streamer's shared memory.
    modality : str
        The shared-memory tag to read (``"emg"``).
    from_start : bool
        True: the first poll passes on every sample the buffer still holds (as far as the
        counter says they are real); False (default): only samples that arrive after the
        first poll, as a live controller wants.

    Attributes
    ----------
    samples_read : int
        Samples passed on so far; ``samples_lost`` those the buffer had overwritten.
    """

    def __init__(self, handler, modality: str = "emg", from_start: bool = False):
        self.handler = handler
        self.modality = modality
        self.from_start = bool(from_start)
        self._consumed: int | None = None  # counter value of the rows passed on so far
        self._previous: np.ndarray | None = None
        self.samples_read = 0
        self.samples_lost = 0

    def _read(self) -> tuple[np.ndarray, int]:
        _, count = self.handler.get_data(filter=False)  # the counter first, then the
        data, _ = self.handler.get_data(filter=False)   # buffer: it holds all counted
        try:
            buffer, total = np.asarray(data[self.modality]), count[self.modality]
        except KeyError:
            raise KeyError(f"LibEMG's shared memory has no modality {self.modality!r}; it has "
                           f"{sorted(data)}") from None
        return buffer, int(np.asarray(total).ravel()[0])

    def poll(self) -> np.ndarray:
        """The samples written since the last poll, ``(n, n_channels)``, oldest first."""
        buffer, total = self._read()
        if self._consumed is None:
            self._consumed = 0 if self.from_start else total
        guess = total - self._consumed
        if guess < 0:  # the handler was reset: its counter started again
            self._consumed, guess, self._previous = 0, total, None
        new = self._aligned_shift(buffer, guess)
        lost = max(new - buffer.shape[0], 0)
        if lost:
            self.samples_lost += lost
            warnings.warn(f"LibEMG source: {lost} samples lost, more arrived between two polls "
                          f"than its buffer holds ({buffer.shape[0]}); poll more often or "
                          "enlarge the streamer's buffer", SamplesLost, stacklevel=2)
        rows = buffer[:new - lost][::-1]  # newest first in LibEMG: back into time order
        self._consumed += new
        self._previous = buffer
        self.samples_read += rows.shape[0]
        return np.ascontiguousarray(rows, dtype=np.float64)

    def _aligned_shift(self, buffer: np.ndarray, guess: int, overlap: int = 256) -> int:
        """Rows new since the previous poll: the first shift from ``guess`` up (the buffer
        holds at least the counted rows), then down, that lines up with the last buffer."""
        previous, size = self._previous, buffer.shape[0]
        if previous is None or previous.shape != buffer.shape or guess >= size:
            return guess
        for shift in itertools.chain(range(max(guess, 0), size), range(guess - 1, -1, -1)):
            rows = min(size - shift, overlap)
            if np.array_equal(buffer[shift:shift + rows], previous[:rows]):
                return shift
        return guess

    def stream(self, interval_s: float = 0.01, duration_s: float | None = None,
               clock: Callable[[], float] = time.monotonic) -> Iterator[np.ndarray]:
        """Poll every ``interval_s`` (for ``duration_s``, or for ever); yield non-empty chunks."""
        stop = None if duration_s is None else clock() + duration_s
        while stop is None or clock() < stop:
            rows = self.poll()
            if rows.shape[0]:
                yield rows
            time.sleep(interval_s)


def feed(controller, source: LibEMGSource, **stream_args) -> Iterator:
    """Every event of ``controller`` on the chunks of ``source`` (see :meth:`stream`)."""
    for chunk in source.stream(**stream_args):
        yield from controller.process(chunk)

"""A ring buffer of the most recent samples of a multichannel stream."""

from __future__ import annotations

import numpy as np


class RingBuffer:
    """Fixed-capacity store of the last ``capacity`` samples, addressed by absolute index.

    Samples are written in chunks of any size and read back by their absolute sample
    index (counted from the first sample ever written), together with a validity flag per
    sample (``False`` for samples the controller dropped as NaN/inf and stored as 0).

    Parameters
    ----------
    capacity : int
        Samples kept; older ones are overwritten.
    n_channels : int

    Attributes
    ----------
    total : int
        Samples written so far (the absolute index of the next sample).
    """

    def __init__(self, capacity: int, n_channels: int):
        if capacity < 1 or n_channels < 1:
            raise ValueError(f"capacity and n_channels must be positive, got {capacity}, "
                             f"{n_channels}")
        self.capacity = int(capacity)
        self.n_channels = int(n_channels)
        self._data = np.zeros((self.capacity, self.n_channels))
        self._valid = np.zeros(self.capacity, dtype=bool)
        self.total = 0

    @property
    def oldest(self) -> int:
        """Absolute index of the oldest sample still held."""
        return max(0, self.total - self.capacity)

    def clear(self) -> None:
        """Forget everything (back to ``total == 0``)."""
        self._valid[:] = False
        self.total = 0

    def push(self, chunk: np.ndarray, valid: np.ndarray | None = None) -> None:
        """Append ``chunk`` of shape (n, n_channels); ``valid`` flags each row (default all)."""
        chunk = np.asarray(chunk, dtype=np.float64)
        n = chunk.shape[0]
        valid = np.ones(n, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
        if n > self.capacity:  # only the tail can be kept anyway
            self.total += n - self.capacity
            chunk, valid, n = chunk[-self.capacity:], valid[-self.capacity:], self.capacity
        start = self.total % self.capacity
        first = min(n, self.capacity - start)  # at most two slices: up to the end, then wrap
        self._data[start:start + first] = chunk[:first]
        self._valid[start:start + first] = valid[:first]
        self._data[:n - first] = chunk[first:]
        self._valid[:n - first] = valid[first:]
        self.total += n

    def get(self, start: int, stop: int) -> tuple[np.ndarray, np.ndarray]:
        """Samples ``[start, stop)`` (a copy) and their validity flags.

        Raises
        ------
        IndexError
            If part of the range was overwritten or has not arrived yet.
        """
        if not self.oldest <= start <= stop <= self.total:
            raise IndexError(f"samples [{start}, {stop}) are not held: the buffer holds "
                             f"[{self.oldest}, {self.total})")
        idx = np.arange(start, stop) % self.capacity
        return self._data[idx], self._valid[idx]

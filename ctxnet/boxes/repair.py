"""Repair of infeasible permutations: the nearest feasible one under Kendall's tau distance.

Kendall's tau distance between two permutations is the number of discordant pairs of
positions.  The nearest feasible permutation is found exactly by dynamic programming over
subsets of positions: the smallest classes are handed out one at a time, and giving class
``v`` (the number of positions already served) to position ``p`` adds one discordant pair for
every unserved position ``q`` with ``perm[q] < perm[p]``.  That is ``O(2**C * C)`` work
(about 50 000 cheap steps for C = 12, vectorised with NumPy) instead of scanning the C!
permutations or the feasible set.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .feasible import Permitted, popcounts


def kendall_tau(a: Sequence[int], b: Sequence[int]) -> int:
    """Number of position pairs ordered differently by permutations ``a`` and ``b``."""
    a, b = np.asarray(a), np.asarray(b)
    da = np.sign(a[:, None] - a[None, :])
    db = np.sign(b[:, None] - b[None, :])
    return int(np.count_nonzero(da != db) // 2)


class KendallRepair:
    """Maps any permutation to a nearest feasible one (ties: deterministic).

    Parameters
    ----------
    permitted : sequence of sequences of int
        Permitted classes of each position (secondary movement).
    cache_size : int
        Number of repairs remembered (offspring repeat often late in a run).
    """

    def __init__(self, permitted: Permitted, cache_size: int = 100_000):
        self.n = n = len(permitted)
        self._allowed = [set(p) for p in permitted]
        self._pop = popcounts(n)
        self._layers = [np.flatnonzero(self._pop == v) for v in range(n)]
        self._cache: dict[tuple[int, ...], tuple[int, ...]] = {}
        self._cache_size = cache_size

    def is_feasible(self, perm: Sequence[int]) -> bool:
        """Whether every position holds one of its permitted classes (perm assumed valid)."""
        return all(c in allowed for c, allowed in zip(perm, self._allowed, strict=True))

    def __call__(self, perm: Sequence[int]) -> tuple[int, ...]:
        """The feasible permutation at minimal Kendall distance from ``perm``."""
        perm = tuple(int(c) for c in perm)
        if self.is_feasible(perm):
            return perm
        if perm not in self._cache:
            if len(self._cache) >= self._cache_size:
                self._cache.clear()
            self._cache[perm] = self._solve(perm)
        return self._cache[perm]

    def _solve(self, perm: tuple[int, ...]) -> tuple[int, ...]:
        n, big = self.n, np.iinfo(np.int32).max
        values = np.asarray(perm)
        # smaller[p]: bit mask of positions holding a smaller value than position p.
        smaller = [int(sum(1 << q for q in range(n) if values[q] < values[p])) for p in range(n)]
        n_smaller = [int(np.count_nonzero(values < values[p])) for p in range(n)]
        dist = np.full(1 << n, big, dtype=np.int32)
        choice = np.full(1 << n, -1, dtype=np.int8)
        dist[0] = 0
        for v in range(n):
            masks = self._layers[v]
            masks = masks[dist[masks] < big]
            for p in range(n):
                if v not in self._allowed[p]:
                    continue
                bit = 1 << p
                free = masks[(masks & bit) == 0]
                # Unserved positions with smaller values: they will get larger classes.
                cand = dist[free] + n_smaller[p] - self._pop[free & smaller[p]]
                target = free | bit
                better = cand < dist[target]
                dist[target[better]] = cand[better]
                choice[target[better]] = p
        full = (1 << n) - 1
        if dist[full] == big:
            raise ValueError("no feasible permutation exists")
        out, mask = [0] * n, full
        for v in range(n - 1, -1, -1):
            p = int(choice[mask])
            out[p] = v
            mask ^= 1 << p
        return tuple(out)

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
    """Maps any permutation to a nearest feasible one.

    Parameters
    ----------
    permitted : sequence of sequences of int
        Permitted classes of each position (secondary movement).
    rng : numpy.random.Generator, optional
        Breaks ties between equally near feasible permutations uniformly at random; without
        it the tie-break is deterministic and repairs are cached.
    cache_size : int
        Number of deterministic repairs remembered.
    """

    def __init__(self, permitted: Permitted, rng: np.random.Generator | None = None,
                 cache_size: int = 100_000):
        self.n = n = len(permitted)
        self.rng = rng
        self._allowed = [set(p) for p in permitted]
        self._pop = popcounts(n)
        self._layers = [np.flatnonzero(self._pop == v) for v in range(n)]
        self._cache: dict[tuple[int, ...], tuple[int, ...]] = {}
        self._cache_size = cache_size

    def is_feasible(self, perm: Sequence[int]) -> bool:
        """Whether every position holds one of its permitted classes (perm assumed valid)."""
        return all(c in allowed for c, allowed in zip(perm, self._allowed, strict=True))

    def __call__(self, perm: Sequence[int]) -> tuple[int, ...]:
        """A feasible permutation at minimal Kendall distance from ``perm``."""
        perm = tuple(int(c) for c in perm)
        if self.is_feasible(perm):
            return perm
        if self.rng is not None:
            return self._solve(perm)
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
        ways = np.zeros(1 << n, dtype=np.float64)  # number of optimal partial solutions
        dist[0], ways[0] = 0, 1.0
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
                current = dist[target]
                equal, better = cand == current, cand < current
                ways[target[equal]] += ways[free[equal]]
                dist[target[better]] = cand[better]
                ways[target[better]] = ways[free[better]]
        full = (1 << n) - 1
        if dist[full] == big:
            raise ValueError("no feasible permutation exists")
        # Walk back from the full set, choosing among optimal predecessors.
        out, mask = [0] * n, full
        for v in range(n - 1, -1, -1):
            options, weights = [], []
            for p in range(n):
                prev = mask ^ (1 << p)
                if not mask >> p & 1 or v not in self._allowed[p] or dist[prev] == big:
                    continue
                if dist[prev] + n_smaller[p] - self._pop[prev & smaller[p]] == dist[mask]:
                    options.append(p)
                    weights.append(ways[prev])
            if self.rng is None:
                p = options[0]
            else:
                p = options[int(self.rng.choice(len(options), p=np.divide(weights, sum(weights))))]
            out[p] = v
            mask ^= 1 << p
        return tuple(out)

"""Variation operators on permutation chromosomes (order crossovers and four mutations).

Every operator takes NumPy integer arrays and a ``numpy.random.Generator`` and returns a new
array; parents are never modified.  Children may be infeasible: the caller repairs them.
"""

from __future__ import annotations

import numpy as np


def _segment(n: int, rng: np.random.Generator, min_len: int = 1) -> tuple[int, int]:
    """Random slice bounds ``i < j`` with ``j - i >= min_len``."""
    while True:
        i, j = sorted(int(x) for x in rng.choice(n + 1, size=2, replace=False))
        if j - i >= min_len:
            return i, j


def ox1(first: np.ndarray, second: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Order crossover OX1 (Davis): keep a slice of ``first``, fill the rest in the cyclic
    order of ``second`` starting after the slice."""
    n = len(first)
    i, j = _segment(n, rng)
    kept = set(first[i:j].tolist())
    child = np.empty_like(first)
    child[i:j] = first[i:j]
    fill = [c for c in np.roll(second, -j).tolist() if c not in kept]
    child[(j + np.arange(n - (j - i))) % n] = fill
    return child


def ox2(first: np.ndarray, second: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Order-based crossover OX2 (Syswerda): the values at random positions of ``second``
    are rewritten, inside ``first``, in the order they have in ``second``."""
    n = len(first)
    picked = np.flatnonzero(rng.random(n) < 0.5)
    values = second[picked]
    where = np.sort(np.flatnonzero(np.isin(first, values)))
    child = first.copy()
    child[where] = values
    return child


def swap(perm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Exchange the values of two random positions."""
    i, j = rng.choice(len(perm), size=2, replace=False)
    child = perm.copy()
    child[[i, j]] = child[[j, i]]
    return child


def insert(perm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Move one value to another position, shifting the values in between."""
    i, j = (int(x) for x in rng.choice(len(perm), size=2, replace=False))
    rest = np.delete(perm, i)
    return np.insert(rest, j, perm[i])


def scramble(perm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Shuffle the values of a random slice (at least two long)."""
    i, j = _segment(len(perm), rng, min_len=2)
    child = perm.copy()
    child[i:j] = rng.permutation(child[i:j])
    return child


def inversion(perm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Reverse a random slice (at least two long)."""
    i, j = _segment(len(perm), rng, min_len=2)
    child = perm.copy()
    child[i:j] = child[i:j][::-1]
    return child


CROSSOVERS = {"ox1": ox1, "ox2": ox2}
MUTATIONS = {"swap": swap, "insert": insert, "scramble": scramble, "inversion": inversion}

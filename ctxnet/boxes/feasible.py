"""Feasible set of optimisation problem 2: Algorithm 1, counting, uniform sampling, brute force.

A binding gives the k-th secondary movement the class ``binding[k]``; it is feasible when it
is a permutation of ``0..C-1`` and, in every box, the closing class and the classes of the
interior movements are pairwise distinct.  Classes of primary movements are fixed, and two
secondary movements never share a class in a permutation, so every box constraint reduces to
"secondary movement k may not take the class of a primary movement sharing a box with it".
This gives the sets of *permitted* classes per secondary movement that are the input of the
paper's Algorithm 1.  The a-priori unknown closing class of a nested box opened by a
secondary movement is resolved along each path of the combinatorial tree by the distinctness
test of step 1 (each new class must differ from the classes already on the path).

The functions taking ``permitted`` work on any such list of permitted sets; the others take a
:class:`~ctxnet.boxes.structure.BoxStructure`.
"""

from __future__ import annotations

import itertools
from bisect import bisect_right
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .structure import BoxStructure

Permitted = Sequence[Sequence[int]]


def forbidden_reasons(structure: BoxStructure) -> list[dict[int, list[str]]]:
    """Classes forbidden to each secondary movement, with the boxes that forbid them.

    Returns
    -------
    list of dict
        ``result[k][c]`` lists the names of the boxes in which secondary movement ``k``
        meets the primary movement of class ``c``.
    """
    reasons: list[dict[int, list[str]]] = [{} for _ in structure.secondary]
    primary = {movement: c for c, movement in enumerate(structure.primary)}
    secondary = {movement: k for k, movement in enumerate(structure.secondary)}
    for box in structure.boxes[1:]:
        context = (box.opened_by, *box.interior)
        fixed = [primary[m] for m in context if m in primary]
        for movement in context:
            if movement in secondary:
                for c in fixed:
                    reasons[secondary[movement]].setdefault(c, []).append(box.name)
    return reasons


def permitted_classes(structure: BoxStructure) -> tuple[tuple[int, ...], ...]:
    """Permitted classes of each secondary movement (Algorithm 1's input sets C_p^(k))."""
    forbidden = forbidden_reasons(structure)
    return tuple(
        tuple(c for c in range(structure.n_classes) if c not in forbidden[k])
        for k in range(len(structure.secondary))
    )


def algorithm1(permitted: Permitted) -> np.ndarray:
    """All feasible bindings by the paper's Algorithm 1 (combinatorial tree, level by level).

    Parameters
    ----------
    permitted : sequence of sequences of int
        Permitted classes of each secondary movement, in declared order.

    Returns
    -------
    numpy.ndarray of shape (n_feasible, C)
        One feasible binding per row, rows in lexicographic order.
    """
    n = len(permitted)
    level = np.asarray(sorted(permitted[0]), dtype=np.int16).reshape(-1, 1)  # S(1)
    for k in range(1, n):
        # Steps 1-3: for every permitted class i, keep the partial solutions not using i,
        # append i (Cartesian product), and take the union over i.
        parts = [level[(level != i).all(axis=1)] for i in permitted[k]]
        parts = [np.column_stack([rows, np.full(len(rows), i, np.int16)])
                 for rows, i in zip(parts, permitted[k], strict=True)]
        level = np.concatenate(parts) if parts else np.empty((0, k + 1), np.int16)
    if len(level) == 0:
        return level.reshape(0, n)
    return level[np.lexsort(level.T[::-1])]


def popcounts(n_bits: int) -> np.ndarray:
    """Number of set bits of every integer in ``0 .. 2**n_bits - 1``."""
    masks = np.arange(1 << n_bits, dtype=np.int64)
    counts = np.zeros(1 << n_bits, dtype=np.int64)
    for bit in range(n_bits):
        counts += (masks >> bit) & 1
    return counts


def completion_counts(permitted: Permitted) -> np.ndarray:
    """Number of feasible completions of every partial binding, keyed by its used classes.

    Algorithm 1's tree, with nodes merged when they have used the same set of classes: the
    entry for bit mask ``U`` (``|U| = t``) counts the ways to give secondary movements
    ``t .. C-1`` distinct permitted classes outside ``U``.  Entry 0 is the cardinality of the
    feasible set.  Cost ``O(2**C * C)`` instead of enumerating the tree.
    """
    n = len(permitted)
    size = 1 << n
    # int64 holds counts up to 20!; beyond that fall back to exact Python integers.
    counts = np.zeros(size, dtype=np.int64 if n <= 20 else object)
    counts[size - 1] = 1
    pop = popcounts(n)
    for t in range(n - 1, -1, -1):
        masks = np.flatnonzero(pop == t)
        for c in permitted[t]:
            bit = 1 << c
            free = masks[(masks & bit) == 0]
            counts[free] += counts[free | bit]
    return counts


def sample_feasible(counts: np.ndarray, permitted: Permitted, rng: np.random.Generator,
                    size: int) -> list[tuple[int, ...]]:
    """Draw ``size`` feasible bindings uniformly at random (with replacement).

    Each movement's class is drawn in turn with probability proportional to the number of
    feasible completions, which makes every feasible binding equally likely.
    """
    if counts[0] == 0:
        raise ValueError("the feasible set is empty")
    samples = []
    for _ in range(size):
        used, binding = 0, []
        for t in range(len(permitted)):
            options = [c for c in permitted[t] if not used >> c & 1]
            cumulative = list(itertools.accumulate(int(counts[used | 1 << c]) for c in options))
            c = options[bisect_right(cumulative, uniform_below(rng, cumulative[-1]))]
            binding.append(c)
            used |= 1 << c
        samples.append(tuple(binding))
    return samples


def uniform_below(rng: np.random.Generator, n: int) -> int:
    """A uniform integer in ``[0, n)``, exact for the Python integers that count feasible
    sets beyond 20 classes (``Generator.integers`` stops at int64)."""
    if n <= np.iinfo(np.int64).max:
        return int(rng.integers(n))
    n_bits = n.bit_length()
    while True:  # rejection: each try succeeds with probability > 1/2
        words = rng.integers(0, 1 << 32, size=-(-n_bits // 32), dtype=np.uint64)
        draw = int.from_bytes(words.astype("<u4").tobytes(), "little") >> (-n_bits % 32)
        if draw < n:
            return draw


def hall_violation(permitted: Permitted) -> tuple[list[int], list[int]] | None:
    """A set of movements with fewer permitted classes than members, or None if none exists.

    Uses a maximum matching (Kuhn's augmenting paths); when it is not perfect, the
    alternating tree grown from an unmatched movement is a Hall violator: ``len(classes) ==
    len(movements) - 1``.
    """
    owner: dict[int, int] = {}

    def augment(k: int, seen: set[int]) -> bool:
        for c in permitted[k]:
            if c not in seen:
                seen.add(c)
                if c not in owner or augment(owner[c], seen):
                    owner[c] = k
                    return True
        return False

    for k in range(len(permitted)):
        if not augment(k, set()):
            movements, classes, frontier = {k}, set(), [k]
            while frontier:
                for c in permitted[frontier.pop()]:
                    if c not in classes:
                        classes.add(c)
                        if owner[c] not in movements:
                            movements.add(owner[c])
                            frontier.append(owner[c])
            return sorted(movements), sorted(classes)
    return None


def brute_force_bindings(structure: BoxStructure) -> list[tuple[int, ...]]:
    """Feasible bindings by filtering all C! permutations (reference for tests; C <= 10)."""
    if structure.n_classes > 10:
        raise ValueError("brute force over C! permutations is limited to C <= 10")
    return [perm for perm in itertools.permutations(range(structure.n_classes))
            if structure.is_feasible(perm)]

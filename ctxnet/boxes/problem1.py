"""Optimisation problem 1: each box on its own.

The only constraint on box l is that its closing class j_l (the class of the opening
movement) belongs to its class set, so the admissible family has ``binom(C-1, M_l-1)``
members (eq. 15 of the paper), ``M_l`` counting the interior movements plus the closing one.

A box of order 1 is opened by a primary movement, so j_l is known.  A box of order >= 2 is
opened by an interior movement of its parent, whose class is only known once the parent's
class set is chosen; the *nested extension* also chooses that opening class among the
parent's interior classes (the parent's chosen set without its closing class), giving
``(M_parent - 1) * binom(C-1, M_l-1)`` candidate pairs.  The paper states this cardinality as
the product of ``|family|`` and ``M - 1``; we read the indices as the nested box's family
(eq. 15) times the number of candidate opening classes, which is what the enumeration gives.

With primary movements inside a box (beyond the paper, whose box interiors hold secondary
movements: the structure validation accepts them, and problem 2 keeps them at their
classes), their classes are fixed as well: a box with ``k`` interior primary movements has
``binom(C-1-k, M_l-1-k)`` admissible sets, and a nested box opened by a primary movement
has that movement's class as its closing class.  A nested box opened by a secondary
movement cannot take the class of one of its parent's interior primary movements (inside the
parent one class means one movement), nor a class of one of its own interior primary
movements (it would close the box), so its count depends on the parent's chosen set and
:func:`n_admissible` refuses the nested count there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from itertools import combinations
from math import comb
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from .structure import Box, BoxStructure

BoxObjective = Callable[[int, tuple[int, ...]], float]


@dataclass(frozen=True)
class BoxSolution:
    """Best class set of one box under problem 1.

    Attributes
    ----------
    box : int
        Box index.
    closing_class : int
        j_l: class of the opening (and closing) movement.
    classes : tuple of int
        Sorted best class set (contains ``closing_class``).
    score : float
        Objective value of ``classes``.
    n_evaluations : int
        Distinct class sets evaluated.
    """

    box: int
    closing_class: int
    classes: tuple[int, ...]
    score: float
    n_evaluations: int


def _opening_class(structure: BoxStructure, box: Box, opening_class: int | None) -> int:
    if opening_class is not None:
        if not 0 <= opening_class < structure.n_classes:
            raise ValueError(f"opening_class {opening_class} is not a class of {structure.name!r}")
        return int(opening_class)
    if box.order == 1:
        return structure.class_of(box.opened_by)
    raise ValueError(
        f"box {box.name!r} has order {box.order}: its closing class is the class given to "
        f"{box.opened_by!r} in box {structure.boxes[box.parent].name!r}; pass opening_class "
        f"or use nested_admissible()"
    )


def admissible_class_sets(structure: BoxStructure, box: int | str,
                          opening_class: int | None = None) -> list[tuple[int, ...]]:
    """Family of admissible class sets of a box, in lexicographic order.

    Parameters
    ----------
    structure : BoxStructure
    box : int or str
        Box index or name.  The initial box has the single set of all classes.
    opening_class : int, optional
        Closing class j_l; defaults to the primary class of the opening movement (order-1
        boxes only).

    Returns
    -------
    list of tuple of int
        ``binom(C-1, M_l-1)`` sorted class sets, each containing j_l; none where j_l is the
        class of one of the box's interior primary movements (they would share a class).
    """
    b = structure.box(box)
    if b.parent is None:
        return [tuple(range(structure.n_classes))]
    j = _opening_class(structure, b, opening_class)
    primary = interior_primary_classes(structure, b)
    if j in primary:
        return []
    fixed = {j, *primary}
    others = [c for c in range(structure.n_classes) if c not in fixed]
    n_free = len(b.interior) - len(primary)
    return [tuple(sorted((*fixed, *rest))) for rest in combinations(others, n_free)]


def interior_primary_classes(structure: BoxStructure, box: Box) -> set[int]:
    """Classes of the primary movements inside ``box`` (fixed whatever the class set)."""
    return {structure.class_of(m) for m in box.interior if m in structure.primary}


def nested_admissible(structure: BoxStructure, box: int | str, parent_classes: tuple[int, ...],
                      parent_closing: int, taken=()) -> list[tuple[int, tuple[int, ...]]]:
    """Nested extension: pairs ``(opening class, class set)`` for a box of order >= 2.

    Parameters
    ----------
    parent_classes : tuple of int
        Class set chosen for the parent box.
    parent_closing : int
        The parent's closing class (it cannot open a nested box).
    taken : iterable of int
        Parent classes that already open a sibling box: inside the parent one class
        means one movement, so they cannot open this one.
    """
    b = structure.box(box)
    if b.order < 2:
        raise ValueError(f"box {b.name!r} has order {b.order}: its opening class is known")
    if parent_closing not in parent_classes:
        raise ValueError(f"parent closing class {parent_closing} not in {parent_classes}")
    openers = set(parent_classes) - {parent_closing, *taken}
    if b.opened_by in structure.primary:  # its class is fixed: no choice of opening class
        openers &= {structure.class_of(b.opened_by)}
    else:  # a secondary opener cannot share a class with a primary movement of the parent
        openers -= interior_primary_classes(structure, structure.boxes[b.parent])
    openers = sorted(openers)
    return [(j, s) for j in openers for s in admissible_class_sets(structure, b, j)]


def n_admissible(structure: BoxStructure, box: int | str, nested: bool = False) -> int:
    """Cardinality by formula: ``binom(C-1-k, M_l-1-k)`` (``k`` interior primary movements,
    0 in the paper); with ``nested``, times ``M_parent-1`` (1 where a primary movement opens
    the box).

    Raises
    ------
    ValueError
        For the nested count of a box opened by a secondary movement where the box or its
        parent holds primary movements: which opening classes are left then depends on the
        parent's chosen set (count :func:`nested_admissible` for one).
    """
    b = structure.box(box)
    if b.parent is None:
        return 1
    k = len(interior_primary_classes(structure, b))
    count = comb(structure.n_classes - 1 - k, b.n_movements - 1 - k)
    if not nested:
        return count
    if b.order < 2:
        raise ValueError(f"box {b.name!r} has order {b.order}: the nested extension needs >= 2")
    if b.opened_by in structure.primary:
        return count
    if k or interior_primary_classes(structure, structure.boxes[b.parent]):
        raise ValueError(f"box {b.name!r}: with primary movements inside it or its parent "
                         f"{structure.boxes[b.parent].name!r}, the nested count depends on "
                         "the parent's class set: count nested_admissible() for one")
    return (structure.boxes[b.parent].n_movements - 1) * count


def solve_box(structure: BoxStructure, box: int | str, objective: BoxObjective,
              opening_class: int | None = None, parent: BoxSolution | None = None,
              taken=()) -> BoxSolution:
    """Exhaustive solution of problem 1 for one box.

    Parameters
    ----------
    structure : BoxStructure
    box : int or str
    objective : callable
        ``objective(box_index, classes) -> float`` (Q_l, maximised); each distinct class
        set is evaluated once.
    opening_class : int, optional
        Fix j_l (otherwise the primary class for order-1 boxes).
    parent : BoxSolution, optional
        Solution of the parent box; for an order >= 2 box without ``opening_class`` the
        opening class is chosen too (nested extension), other than the ``taken`` ones
        (see :func:`nested_admissible`).

    Returns
    -------
    BoxSolution
        The first best candidate in enumeration order (deterministic).
    """
    b = structure.box(box)
    if b.parent is None:
        raise ValueError("the initial box has a single class set: nothing to optimise")
    if opening_class is None and b.order >= 2:
        if parent is None:
            _opening_class(structure, b, None)  # raises the explanatory error
        candidates = nested_admissible(structure, b, parent.classes, parent.closing_class,
                                       taken)
        if not candidates:
            raise ValueError(f"box {b.name!r}: its parent's classes {parent.classes} have no "
                             f"opening class left (closing {parent.closing_class}, taken by "
                             f"sibling boxes {sorted(taken)}); the parent needs more movements")
    else:
        j = _opening_class(structure, b, opening_class)
        candidates = [(j, s) for s in admissible_class_sets(structure, b, j)]
        if not candidates:
            raise ValueError(f"box {b.name!r}: its closing class {j} is the class of a primary "
                             "movement inside it; give that movement another class")
    scores: dict[tuple[int, ...], float] = {}
    best = None
    for j, classes in candidates:
        if classes not in scores:
            scores[classes] = float(objective(b.index, classes))
        if best is None or scores[classes] > best[2]:
            best = (j, classes, scores[classes])
    return BoxSolution(b.index, best[0], best[1], best[2], len(scores))


def solve_boxes(structure: BoxStructure, objective: BoxObjective) -> dict[int, BoxSolution]:
    """Problem 1 for every box, parents first; nested boxes use the nested extension.

    Sibling nested boxes (opened by movements of one parent) take distinct opening
    classes, since inside the parent one class means one movement: greedily, in box
    order, each choosing the best of the classes its earlier siblings left.

    Returns
    -------
    dict
        Box index -> :class:`BoxSolution` for boxes ``1..L``.
    """
    solutions: dict[int, BoxSolution] = {}
    opened: dict[int, set[int]] = {}  # parent box -> opening classes its nested boxes took
    for b in structure.boxes[1:]:
        nested = b.order >= 2
        solution = solve_box(structure, b.index, objective, parent=solutions.get(b.parent),
                             taken=opened.get(b.parent, ()) if nested else ())
        if nested:
            opened.setdefault(b.parent, set()).add(solution.closing_class)
        solutions[b.index] = solution
    return solutions

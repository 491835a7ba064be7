"""Box structures of a context-dependent recogniser and their movement-to-class bindings.

Classes are 0-based integers ``0 .. C-1``; class ``i`` has the primary movement
``primary[i]``.  A binding is a tuple of length C whose entry ``k`` is the class of the
k-th secondary movement (declared order); a feasible binding is a permutation that keeps
the classes of every box pairwise distinct.  Human-readable text renders classes 1-based.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from . import feasible
from .errors import BindingError, InfeasibleStructureError, StructureError
from .validation import INITIAL, load_yaml, parse_structure


@dataclass(frozen=True)
class Box:
    """One box (context) of the structure.

    Attributes
    ----------
    name : str
        Box name (``"initial"`` for the order-0 box).
    index : int
        Position in :attr:`BoxStructure.boxes` (0 for the initial box, then pre-order).
    parent : int or None
        Index of the parent box; None for the initial box.
    opened_by : str or None
        Movement of the parent's interior that opens (and, released, closes) the box.
    interior : tuple of str
        Movements performed inside the box; for the initial box, the primary movements.
    children : dict
        Interior movement name -> index of the box it opens.
    order : int
        Nesting level (0 for the initial box).
    """

    name: str
    index: int
    parent: int | None
    opened_by: str | None
    interior: tuple[str, ...]
    children: dict[str, int] = field(hash=False)
    order: int

    @property
    def n_movements(self) -> int:
        """M_l of the paper: interior movements plus the closing one (C for the initial box)."""
        return len(self.interior) + (self.parent is not None)


class Transition(NamedTuple):
    """What predicting a class does in a box: perform ``movement``, maybe enter ``child``."""

    movement: str
    child: int | None
    is_close: bool


@dataclass(frozen=True)
class BoundStructure:
    """A structure with a fixed feasible binding: the state-machine tables per box.

    Attributes
    ----------
    structure : BoxStructure
    binding : tuple of int
    box_classes : tuple of tuple of int
        Sorted class set of each box (index as in ``structure.boxes``).
    closing_class : tuple
        Class that closes each box (None for the initial box).
    transitions : tuple of dict
        ``transitions[b][c]`` is the :class:`Transition` for predicting class ``c`` in box
        ``b``: closing (back to the parent box) or performing a movement (entering the
        child box it opens, if any).
    """

    structure: BoxStructure = field(repr=False)
    binding: tuple[int, ...]
    box_classes: tuple[tuple[int, ...], ...]
    closing_class: tuple[int | None, ...]
    transitions: tuple[dict[int, Transition], ...] = field(repr=False, hash=False)


class BoxStructure:
    """Tree of boxes over C classes with primary and secondary movements.

    Build it with :meth:`from_yaml` or :meth:`from_dict`; the constructor takes a validated
    :class:`~ctxnet.boxes.validation.StructureSpec`.

    Parameters
    ----------
    spec : StructureSpec
    check_feasible : bool
        For problem-2 structures, raise :class:`InfeasibleStructureError` (naming the
        conflicting boxes) when no feasible binding exists.
    """

    def __init__(self, spec, check_feasible: bool = True):
        self.name: str = spec.name
        self.description: str = spec.description
        self.problem: int = spec.problem
        self.class_names: tuple[str, ...] = spec.class_names
        self.primary: tuple[str, ...] = spec.primary
        self.secondary: tuple[str, ...] = spec.secondary
        children: list[dict[str, int]] = [{} for _ in spec.boxes]
        for index, box in enumerate(spec.boxes[1:], start=1):
            children[box.parent][box.opened_by] = index
        self.boxes: tuple[Box, ...] = tuple(
            Box(b.name, i, b.parent, b.opened_by, b.interior, children[i], b.order)
            for i, b in enumerate(spec.boxes)
        )
        self._index = {box.name: box.index for box in self.boxes}
        self._primary_class = {m: c for c, m in enumerate(self.primary)}
        self._secondary_index = {m: k for k, m in enumerate(self.secondary)}
        if check_feasible and self.problem == 2 and self.n_feasible() == 0:
            self._raise_infeasible()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, check_feasible: bool = True) -> BoxStructure:
        """Build a structure from a mapping (plain dict or OmegaConf ``DictConfig``)."""
        return cls(parse_structure(data), check_feasible=check_feasible)

    @classmethod
    def from_yaml(cls, path: str | Path, *, check_feasible: bool = True) -> BoxStructure:
        """Build a structure from a YAML file (``name`` defaults to the file stem)."""
        spec = parse_structure(load_yaml(path), default_name=Path(path).stem)
        return cls(spec, check_feasible=check_feasible)

    def to_dict(self) -> dict[str, Any]:
        """The declaration as a plain mapping (``from_dict(s.to_dict())`` rebuilds ``s``)."""
        return {
            "name": self.name, "description": self.description, "problem": self.problem,
            "classes": list(self.class_names), "primary": list(self.primary),
            "secondary": list(self.secondary),
            "boxes": {b.name: {"opened_by": b.opened_by, "parent": self.boxes[b.parent].name,
                               "interior": list(b.interior)} for b in self.boxes[1:]},
        }

    # ------------------------------------------------------------------ basic queries
    @property
    def n_classes(self) -> int:
        """Number of classes C."""
        return len(self.class_names)

    @property
    def movements(self) -> tuple[str, ...]:
        """All movements: primary ones (m_1..m_C) then secondary ones."""
        return self.primary + self.secondary

    def box_index(self, name: str) -> int:
        """Index of the box called ``name`` (``"initial"`` is 0)."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"structure {self.name!r} has no box {name!r}") from None

    def box(self, box: int | str | Box) -> Box:
        """The box with the given index or name (a :class:`Box` is returned as is)."""
        if isinstance(box, Box):
            return self.boxes[box.index]
        if isinstance(box, str):
            return self.boxes[self.box_index(box)]
        if not 0 <= box < len(self.boxes):
            raise IndexError(f"structure {self.name!r} has no box with index {box}")
        return self.boxes[box]

    def order(self, box: int | str) -> int:
        """Nesting order of a box (0 for the initial box)."""
        return self.box(box).order

    def class_of(self, movement: str, binding: Sequence[int] | None = None) -> int:
        """Class of a movement: its primary class, or ``binding[k]`` for secondary ``k``."""
        if movement in self._primary_class:
            return self._primary_class[movement]
        if movement not in self._secondary_index:
            raise KeyError(f"structure {self.name!r} has no movement {movement!r}")
        if binding is None:
            raise ValueError(f"the class of secondary movement {movement!r} needs a binding")
        return int(binding[self._secondary_index[movement]])

    def box_class_list(self, box: int | str, binding: Sequence[int] | None = None) -> list[int]:
        """Classes of a box in movement order: closing class first, then the interior."""
        b = self.box(box)
        movements = b.interior if b.parent is None else (b.opened_by, *b.interior)
        return [self.class_of(m, binding) for m in movements]

    def box_classes(self, binding: Sequence[int]) -> tuple[tuple[int, ...], ...]:
        """Sorted class set of every box under ``binding`` (of the right length; no
        feasibility check: the searches' inner loop, whose bindings are feasible)."""
        if len(binding) != self.n_classes:
            raise BindingError(f"binding {tuple(binding)} has {len(binding)} entries; "
                               f"structure {self.name!r} has {self.n_classes} classes")
        return tuple(tuple(sorted(self.box_class_list(b.index, binding))) for b in self.boxes)

    def paths(self) -> list[list[int]]:
        """Root-to-leaf box-index paths (``[0]`` alone only when there are no boxes)."""
        def walk(index: int, prefix: list[int]) -> Iterator[list[int]]:
            path = [*prefix, index]
            kids = list(self.boxes[index].children.values())
            if not kids:
                yield path
            for child in kids:
                yield from walk(child, path)
        return list(walk(0, []))

    # ------------------------------------------------------------------ problem 2
    def _require_problem2(self) -> None:
        if self.problem != 2:
            raise StructureError(
                f"structure {self.name!r} is declared for problem 1: it has no global binding"
            )

    def _check_permutation(self, binding: Sequence[int]) -> tuple[int, ...]:
        self._require_problem2()
        values = tuple(int(c) for c in binding)
        if sorted(values) != list(range(self.n_classes)):
            raise BindingError(
                f"binding {values} is not a permutation of the {self.n_classes} classes 0.."
                f"{self.n_classes - 1}"
            )
        return values

    def _box_conflict(self, binding: Sequence[int]) -> str | None:
        """Description of the first box whose classes repeat under ``binding``, if any."""
        for b in self.boxes[1:]:
            classes = self.box_class_list(b.index, binding)
            if len(set(classes)) < len(classes):
                return f"box {b.name!r} gets classes {classes} (closing class first)"
        return None

    def is_feasible(self, binding: Sequence[int]) -> bool:
        """Whether ``binding`` is a permutation keeping every box's classes distinct."""
        try:
            values = self._check_permutation(binding)
        except BindingError:
            return False
        return self._box_conflict(values) is None

    def bind(self, binding: Sequence[int]) -> BoundStructure:
        """Fix a feasible binding and build the per-box state-machine tables.

        Raises
        ------
        BindingError
            If ``binding`` is not a permutation or makes a box repeat a class.
        """
        values = self._check_feasible(binding)
        transitions = []
        for b in self.boxes:
            table = {self.class_of(m, values): Transition(m, b.children.get(m), False)
                     for m in b.interior}
            if b.parent is not None:
                table[self.class_of(b.opened_by, values)] = Transition(b.opened_by, None, True)
            transitions.append(dict(sorted(table.items())))
        closing = tuple(None if b.parent is None else self.class_of(b.opened_by, values)
                        for b in self.boxes)
        return BoundStructure(self, values, self.box_classes(values), closing, tuple(transitions))

    @cached_property
    def _permitted(self) -> tuple[tuple[int, ...], ...]:
        return feasible.permitted_classes(self)

    @cached_property
    def _counts(self) -> np.ndarray:
        return feasible.completion_counts(self._permitted)

    def permitted_classes(self) -> tuple[tuple[int, ...], ...]:
        """Permitted classes of each secondary movement (Algorithm 1's input)."""
        self._require_problem2()
        return self._permitted

    def n_feasible(self) -> int:
        """Cardinality of the feasible set, counted without materialising it."""
        self._require_problem2()
        return int(self._counts[0])

    def feasible_bindings(self) -> list[tuple[int, ...]]:
        """All feasible bindings (Algorithm 1), in lexicographic order.

        Materialises the whole set: check :meth:`n_feasible` first for large C.
        """
        self._require_problem2()
        return [tuple(int(c) for c in row) for row in feasible.algorithm1(self._permitted)]

    def sample_bindings(self, n: int, seed: int | np.random.Generator | None = None
                        ) -> list[tuple[int, ...]]:
        """``n`` feasible bindings drawn uniformly at random (with replacement)."""
        self._require_problem2()
        return feasible.sample_feasible(self._counts, self._permitted,
                                        np.random.default_rng(seed), n)

    def class_sets(self, binding: Sequence[int] | None = None) -> set[tuple[int, ...]]:
        """Distinct sorted class sets of all boxes (the initial box included) for one
        binding, or over all feasible bindings: the box classifiers a protocol must train.
        """
        bindings: Iterable[Sequence[int]] = (
            self.feasible_bindings() if binding is None else [self._check_feasible(binding)]
        )
        result: set[tuple[int, ...]] = set()
        for values in bindings:
            result.update(self.box_classes(values))
        return result

    def _check_feasible(self, binding: Sequence[int]) -> tuple[int, ...]:
        """``binding`` as a tuple; BindingError unless a permutation no box repeats a class of."""
        values = self._check_permutation(binding)
        conflict = self._box_conflict(values)
        if conflict:
            raise BindingError(f"binding {values} is infeasible: {conflict}")
        return values

    def _raise_infeasible(self) -> None:
        violation = feasible.hall_violation(self._permitted)
        if violation is None:  # pragma: no cover - a count of 0 implies a violator
            raise InfeasibleStructureError(f"structure {self.name!r}: no feasible binding")
        movements, classes = violation
        reasons = feasible.forbidden_reasons(self)
        boxes = sorted({box for k in movements for c, names in reasons[k].items()
                        if c not in classes for box in names}, key=self.box_index)
        names = [self.secondary[k] for k in movements]
        allowed = [self.class_names[c] for c in classes]
        raise InfeasibleStructureError(
            f"structure {self.name!r} has no feasible binding: the {len(names)} secondary "
            f"movements {names} need distinct classes but are permitted only {allowed}; "
            f"the constraints of boxes {boxes} conflict - rearrange the structure of boxes",
            boxes=tuple(boxes), movements=tuple(names),
        )

    # ------------------------------------------------------------------ problem 1
    def admissible_class_sets(self, box: int | str, opening_class: int | None = None
                              ) -> list[tuple[int, ...]]:
        """Problem 1: admissible class sets of one box (see :mod:`ctxnet.boxes.problem1`)."""
        from .problem1 import admissible_class_sets
        return admissible_class_sets(self, box, opening_class)

    # ------------------------------------------------------------------ rendering
    def describe(self, binding: Sequence[int] | None = None) -> str:
        """Readable text rendering (classes 1-based); with a binding, the box class sets."""
        from .render import describe
        return describe(self, binding)

    def plot(self, path: str | Path, binding: Sequence[int] | None = None) -> Path:
        """Write a PNG diagram of the box tree to ``path`` and return the path."""
        from .render import plot
        return plot(self, path, binding)

    def __repr__(self) -> str:
        return (f"BoxStructure({self.name!r}, classes={self.n_classes}, "
                f"boxes={len(self.boxes) - 1}, problem={self.problem})")


__all__ = ["INITIAL", "Box", "BoundStructure", "BoxStructure", "Transition"]

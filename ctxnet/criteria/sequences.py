"""Movement sequences of the protocol: one per root-to-leaf path of the box tree.

The rule, for a path ``initial -> b1 -> ... -> bk`` (``bk`` a box without nested boxes):

1. in the initial box, perform the movement that opens ``b1``;
2. in each box ``bi`` of the path, perform its interior movements once, in declared order;
   the movement that opens ``b(i+1)`` opens it at its place, the nested box is run in full
   (rule 2) and closed, then the remaining movements of ``bi`` follow; interior movements
   that open a box *off* the path are skipped (other paths cover them), since performing
   them would leave the path;
3. close ``bi`` (its closing class is the class of its opening movement), so the boxes
   close in reverse order of opening.

Example (``signalset3``, path initial -> cylindrical -> pronation box)::

    cylindrical grip (open)  supination  pronation (open)  wrist flexion  wrist extension
    pronation (close)  cylindrical grip (close)

A structure without boxes has one sequence: every primary movement once. Every step knows
the box whose classifier decides it (the *true* box: the one the prosthesis is in when no
earlier step went wrong), which is what makes scoring by lookup possible.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

OPEN, PERFORM, CLOSE = "open", "perform", "close"


@dataclass(frozen=True)
class Step:
    """One movement of a test sequence.

    Attributes
    ----------
    movement : str
        The intended movement (for a closing step, the box's opening movement, released).
    box : int
        Index of the box whose classifier decides this step.
    action : {"open", "perform", "close"}
    target : int or None
        The box opened or closed by this step.
    """

    movement: str
    box: int
    action: str
    target: int | None = None


def movement_sequences(structure) -> list[list[Step]]:
    """The protocol's movement sequences of ``structure`` (see the module docstring)."""
    if len(structure.boxes) == 1:
        return [[Step(m, 0, PERFORM) for m in structure.primary]]
    return [_path_steps(structure, path) for path in structure.paths()]


def _path_steps(structure, path: Sequence[int]) -> list[Step]:
    boxes = structure.boxes

    def run(level: int) -> list[Step]:
        box = boxes[path[level]]
        nxt = path[level + 1] if level + 1 < len(path) else None
        steps: list[Step] = []
        for movement in box.interior:
            child = box.children.get(movement)
            if child is None:
                steps.append(Step(movement, box.index, PERFORM))
            elif child == nxt:
                steps.append(Step(movement, box.index, OPEN, child))
                steps += run(level + 1)
        steps.append(Step(box.opened_by, box.index, CLOSE, box.index))
        return steps

    first = path[1]
    return [Step(boxes[first].opened_by, 0, OPEN, first)] + run(1)


def step_classes(structure, sequence: Sequence[Step], binding) -> np.ndarray:
    """The class of each step under ``binding`` (closing steps: the box's closing class)."""
    return np.array([structure.class_of(step.movement, binding) for step in sequence])


def format_sequence(sequence: Sequence[Step]) -> str:
    """Readable one-line form, e.g. ``cylindrical grip (+) supination ... (-)``."""
    mark = {OPEN: " (+)", CLOSE: " (-)", PERFORM: ""}
    return "  ".join(step.movement + mark[step.action] for step in sequence)

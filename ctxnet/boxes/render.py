"""Text and PNG renderings of a box structure (classes shown 1-based, as in the paper)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from math import factorial
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from .structure import BoxStructure


def _movement_label(structure: BoxStructure, movement: str, binding: Sequence[int] | None
                    ) -> str:
    """``name (m7)`` or, when its class is known, ``name (m7, class 3)``; classes 1-based."""
    number = structure.movements.index(movement) + 1
    try:
        return f"{movement} (m{number}, class {structure.class_of(movement, binding) + 1})"
    except ValueError:  # secondary movement without a binding
        return f"{movement} (m{number})"


def describe(structure: BoxStructure, binding: Sequence[int] | None = None) -> str:
    """Multi-line description of the structure; with ``binding``, every box's class set.

    Classes are printed 1-based (class 1 is the API's class 0).
    """
    s = structure
    if binding is not None and s.problem == 2:
        s.bind(binding)  # refuses one that is not a feasible permutation, naming the box
    lines = [f"{s.name}: {s.n_classes} classes, {len(s.movements)} movements, "
             f"{len(s.boxes) - 1} boxes (max order {max(b.order for b in s.boxes)}), "
             f"problem {s.problem}"]
    if s.description:
        lines.append(s.description.strip())
    if s.problem == 2:
        lines.append(f"feasible bindings: {s.n_feasible()} of {factorial(s.n_classes)}")
    lines.append("classes (1-based): primary movement | secondary movement")
    for c, name in enumerate(s.class_names):
        second = "?" if binding is None or s.problem != 2 else s.secondary[list(binding).index(c)]
        lines.append(f"  {c + 1}. {name}: {s.primary[c]} | {second}")
    if s.problem == 2 and binding is None:
        lines.append("permitted classes of secondary movements (1-based):")
        for movement, allowed in zip(s.secondary, s.permitted_classes(), strict=True):
            lines.append(f"  {movement}: {[c + 1 for c in allowed]}")
    lines.append("boxes ('+' opens a nested box):")
    for box in _preorder(s):
        indent = "  " * (box.order + 1)
        head = (f"{indent}[{box.name}] order 0 (initial box)" if box.parent is None else
                f"{indent}[{box.name}] order {box.order}, opened/closed by "
                f"{_movement_label(s, box.opened_by, binding)}")
        if binding is not None:
            head += f", classes {[c + 1 for c in s.box_classes(binding)[box.index]]}"
        lines.append(head)
        for movement in box.interior:
            mark = f" + [{s.boxes[box.children[movement]].name}]" if movement in box.children \
                else ""
            lines.append(f"{indent}    {_movement_label(s, movement, binding)}{mark}")
    return "\n".join(lines)


def _preorder(structure: BoxStructure):
    stack = [structure.boxes[0]]
    while stack:
        box = stack.pop()
        yield box
        stack.extend(structure.boxes[i] for i in reversed(list(box.children.values())))


def plot(structure: BoxStructure, path: str | Path, binding: Sequence[int] | None = None
         ) -> Path:
    """Draw the box tree (one rectangle per box, its interior listed) into a PNG file.

    Uses the Agg canvas directly, so the global matplotlib backend is left untouched.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    s = structure
    # Tidy layout: leaves get consecutive x slots, parents sit above their children.
    x: dict[int, float] = {}

    def place(index: int, next_slot: list[int]) -> float:
        kids = list(s.boxes[index].children.values())
        if not kids:
            x[index] = float(next_slot[0])
            next_slot[0] += 1
        else:
            x[index] = sum(place(k, next_slot) for k in kids) / len(kids)
        return x[index]

    place(0, [0])
    width = max(x.values()) + 1
    depth = max(b.order for b in s.boxes) + 1
    fig = Figure(figsize=(max(6.0, 3.0 * width), 2.2 * depth))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_axis_off()
    ax.set_xlim(-0.6, width - 0.4)
    ax.set_ylim(-depth + 0.5, 0.5)
    classes = s.box_classes(binding) if binding is not None else None
    artists = {}
    for box in s.boxes:
        title = box.name if box.parent is None else f"{box.name} (order {box.order})"
        body = [_movement_label(s, m, binding) + (" +" if m in box.children else "")
                for m in box.interior]
        if classes is not None:
            body.append(f"classes {[c + 1 for c in classes[box.index]]}")
        artists[box.index] = ax.text(
            x[box.index], -box.order, "\n".join([title, *body]), ha="center", va="center",
            fontsize=7, linespacing=1.3,
            bbox={"boxstyle": "round", "facecolor": "lightyellow" if box.order else "white",
                  "edgecolor": "black", "linewidth": 1.6 if box.order else 0.8})
    for box in s.boxes[1:]:
        # Arrow from the bottom of the parent's frame to the top of the child's frame.
        ax.annotate("", xy=(0.5, 1.0), xycoords=artists[box.index], xytext=(0.5, 0.0),
                    textcoords=artists[box.parent],
                    arrowprops={"arrowstyle": "->", "color": "0.4", "shrinkA": 2, "shrinkB": 2})
        ax.annotate(box.opened_by, xy=(0.5, 1.0), xycoords=artists[box.index],
                    xytext=(0, 4), textcoords="offset points", ha="center", va="bottom",
                    fontsize=7, color="tab:blue")
    ax.set_title(f"{s.name}: box structure (classes 1-based; '+' opens a nested box)",
                 fontsize=9)
    path = Path(path)
    # Rendered in memory first, written in one call: an interrupt during the (slow)
    # rendering leaves no truncated PNG (the boxes cannot use ctxnet.data's atomic writes).
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    path.write_bytes(buffer.getvalue())
    return path

"""Box structures of the context-dependent recogniser and the optimisation of bindings.

A structure (``conf/structure/*.yaml``) declares C classes, the primary movement of each
class, the secondary movements and a tree of boxes.  Classes are 0-based in the API; a
binding is a tuple giving the class of each secondary movement in declared order.

Problem 2 (global binding): :meth:`BoxStructure.feasible_bindings`,
:meth:`BoxStructure.n_feasible` and :func:`optimise` (``exhaustive`` or ``evolutionary``).
Problem 1 (each box on its own): :func:`admissible_class_sets`, :func:`nested_admissible`,
:func:`n_admissible`, :func:`solve_box` and :func:`solve_boxes`.
"""

from .errors import BindingError, InfeasibleStructureError, StructureError
from .evolutionary import EAParams
from .optimise import OptimisationResult, optimise
from .problem1 import (
    BoxSolution,
    admissible_class_sets,
    n_admissible,
    nested_admissible,
    solve_box,
    solve_boxes,
)
from .structure import BoundStructure, Box, BoxStructure, Transition

__all__ = [
    "BindingError",
    "Box",
    "BoundStructure",
    "BoxSolution",
    "BoxStructure",
    "EAParams",
    "InfeasibleStructureError",
    "OptimisationResult",
    "StructureError",
    "Transition",
    "admissible_class_sets",
    "n_admissible",
    "nested_admissible",
    "optimise",
    "solve_box",
    "solve_boxes",
]

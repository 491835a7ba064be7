"""Exceptions raised by :mod:`ctxnet.boxes`."""

from __future__ import annotations


class StructureError(ValueError):
    """A box structure is malformed; the message names the offending box or movement."""


class InfeasibleStructureError(StructureError):
    """A problem-2 structure admits no feasible binding.

    Attributes
    ----------
    boxes : tuple of str
        Names of the boxes whose constraints conflict.
    movements : tuple of str
        Secondary movements that cannot all receive distinct permitted classes.
    """

    def __init__(self, message: str, boxes: tuple[str, ...] = (), movements: tuple[str, ...] = ()):
        super().__init__(message)
        self.boxes = tuple(boxes)
        self.movements = tuple(movements)


class BindingError(ValueError):
    """A binding is not a feasible permutation for the structure it is applied to."""

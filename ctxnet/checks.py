"""Number checks shared by every layer's validation of its settings.

The one home of "is this setting a number of the right kind", below data, features and
boxes so that every layer may use it (``tests/test_architecture.py``). Each caller keeps
its own error message, which names the key and what to change; these predicates only
decide: each takes any object and returns a bool. Two traps they close: ``bool`` is a
subclass of ``int`` in Python, so YAML's ``true`` would pass an ``isinstance(value, int)``
test as 1, and numpy scalars (a value taken from an array of settings) are numbers
although not ``int`` or ``float``.
"""

from __future__ import annotations

import math
import numbers

__all__ = ["is_integer", "is_real", "is_whole_number"]


def is_integer(value) -> bool:
    """Whether ``value`` is of an integer type (Python's or numpy's), booleans refused.

    Examples: True for ``3`` and ``np.int64(3)``; False for ``True``, ``3.0``, ``"3"`` and None.
    """
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def is_real(value) -> bool:
    """Whether ``value`` is a real number (Python's or numpy's), booleans refused.

    NaN and infinities count as real: callers that need a finite value say so in their
    range test (``0 < value < 1`` is False for NaN).

    Examples: True for ``2``, ``0.5`` and ``np.float32(0.5)``; False for ``True``, ``"0.5"``
    and None.
    """
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_whole_number(value) -> bool:
    """Whether ``value`` is an integer or a finite real number without a fraction.

    For counts that YAML or a computation may hand over as a float (``2.0``), where
    ``2.7`` must still be refused.

    Examples: True for ``2``, ``2.0`` and ``np.int64(2)``; False for ``2.7``, ``inf``,
    ``True`` and ``"2"``.
    """
    if is_integer(value):
        return True
    return is_real(value) and math.isfinite(value) and float(value).is_integer()

"""The number predicates every layer's settings validation shares (``ctxnet.checks``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ctxnet.boxes import EAParams
from ctxnet.checks import is_integer, is_real, is_whole_number
from ctxnet.protocol import ProtocolConfig


@pytest.mark.parametrize("value, integer, real, whole", [
    (3, True, True, True),
    (np.int64(3), True, True, True),
    (np.uint8(0), True, True, True),
    (3.0, False, True, True),
    (np.float32(2.0), False, True, True),
    (2.7, False, True, False),
    (math.inf, False, True, False),
    (math.nan, False, True, False),
    (True, False, False, False),
    (np.bool_(True), False, False, False),
    ("3", False, False, False),
    (None, False, False, False),
    ([3], False, False, False),
])
def test_the_predicates_on_the_values_yaml_and_numpy_hand_over(value, integer, real, whole):
    assert (is_integer(value), is_real(value), is_whole_number(value)) == (integer, real, whole)


@given(st.integers())
def test_every_int_is_an_integer_a_real_and_whole(value):
    assert is_integer(value) and is_real(value) and is_whole_number(value)


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_a_float_is_whole_exactly_when_finite_without_a_fraction(value):
    assert is_real(value) and not is_integer(value)
    assert is_whole_number(value) == (math.isfinite(value) and value == math.floor(value))


def test_a_numpy_count_passes_where_a_python_one_does_and_true_does_not():
    """The settings' checks now all read the same predicate: np.int64 is a count, True is not."""
    assert EAParams(population=np.int64(8), generations=np.int64(3)).population == 8
    with pytest.raises(ValueError, match="'population' must be a positive integer, got True"):
        EAParams(population=True)
    with pytest.raises(ValueError, match=r"protocol.n_repeats=True: must be an integer"):
        ProtocolConfig(n_repeats=True)

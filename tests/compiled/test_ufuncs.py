"""numpy's elementwise rules in the kernels: maximum and minimum of two floats with numpy's
bits (signed zeros, NaN), and the kernels' one array form."""

from __future__ import annotations

import numpy as np

from uavplan.compiled import ufuncs


def same_bits(x, y) -> bool:
    return np.array_equal(np.asarray(x, np.float64).view(np.int64), np.asarray(y).view(np.int64))


def test_maximum_and_minimum_are_numpys_even_for_signed_zeros_and_nan():
    values = np.array([-0.0, 0.0, np.nan, 1.0, -1.0, np.inf, -np.inf])
    for x in values:
        for y in values:
            assert same_bits(ufuncs.maximum(x, y), np.maximum(x, y)), (x, y)
            assert same_bits(ufuncs.minimum(x, y), np.minimum(x, y)), (x, y)


def test_kernel_arrays_are_contiguous_writable_and_typed():
    frozen = np.arange(12.0).reshape(3, 4)
    frozen.flags.writeable = False
    for values in (frozen, frozen[:, ::2], [[1, 2], [3, 4]]):
        array = ufuncs.kernel_array(values)
        assert array.dtype == np.float64 and array.flags.c_contiguous and array.flags.writeable
        assert np.array_equal(array, np.asarray(values, dtype=np.float64))
    ready = np.zeros((2, 3))
    assert ufuncs.kernel_array(ready) is ready  # no copy when already in form
    assert ufuncs.kernel_array(np.arange(3), np.int64).dtype == np.int64

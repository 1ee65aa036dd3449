"""numpy's elementwise rules for the kernels, where plain Python operators differ, and the
one form of array every kernel takes.

numpy's ``maximum`` and ``minimum`` return their second argument when the two are equal (so
``maximum(-0.0, 0.0)`` is 0.0) and propagate NaN; Python's ``max`` and ``min`` do neither.
``maximum`` and ``minimum`` below are numpy's, written as selects (``|``, not ``or``) so that a
loop over them has no branch.
"""

from __future__ import annotations

import numpy as np

from uavplan.compiled import jit


@jit
def maximum(a, b):
    """numpy's ``maximum`` of two floats: NaN if either is, else ``b`` unless a > b."""
    return a if (a > b) | (a != a) else b


@jit
def minimum(a, b):
    """numpy's ``minimum`` of two floats: NaN if either is, else ``b`` unless a < b."""
    return a if (a < b) | (a != a) else b


def kernel_array(values, dtype=np.float64) -> np.ndarray:
    """``values`` as a C-contiguous, writable array of ``dtype``: the one array type a kernel
    argument has (a read-only or strided array would compile another version)."""
    array = np.ascontiguousarray(values, dtype=dtype)
    return array if array.flags.writeable else array.copy()

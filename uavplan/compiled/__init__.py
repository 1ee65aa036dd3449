"""The compiled engine: numba kernels of the numpy engine's formulas, bit for bit.

Imported only when the compiled engine is chosen (``uavplan.engines``): importing numba costs
a good part of a second. Every kernel is compiled with ``jit`` below: no ``fastmath`` and no
``parallel`` (both reorder floating-point operations), numpy's error model (inf and nan, not
ZeroDivisionError), and cached on disk so that only the first run compiles.
"""

from __future__ import annotations

import importlib

import numba

# Every kernel's decorator: the options that keep numpy's bits (see the module docstring).
jit = numba.njit(cache=True, error_model="numpy", fastmath=False, nogil=True)

KERNEL_MODULES = ("geometry", "kinematics")


def load(progress=None) -> None:
    """Import (and so compile or load from the cache) every kernel module."""
    for name in KERNEL_MODULES:
        importlib.import_module(f"uavplan.compiled.{name}")

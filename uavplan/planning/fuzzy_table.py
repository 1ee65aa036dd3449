"""The fuzzy step's tabulated inference surface, shipped as package data.

The surface mu(ObsDensity, PointDist) of section 4.4 never changes, yet building it needs
scikit-fuzzy, whose import (with scipy and networkx) costs about 0.3 s: more than a whole
first path. So the table built by ``fuzzy.build_fuzzy_step_table()`` is stored in
``data/fuzzy_step_table.npz`` (float64, bit for bit) and ``load_fuzzy_step_table`` reads it.
scikit-fuzzy stays the source of truth: ``python -m uavplan.planning.fuzzy_table`` rebuilds the
file from it, and a test holds the shipped table equal to a fresh build.
"""

from __future__ import annotations

import io
import sys
from importlib import resources
from pathlib import Path

import numpy as np

from uavplan.planning.fuzzy import FuzzyStepTable

DATA_FILE = "fuzzy_step_table.npz"
_ARRAYS = ("density_axis", "distance_axis", "table")


def load_fuzzy_step_table() -> FuzzyStepTable:
    """The shipped table (the default grid of ``build_fuzzy_step_table``)."""
    data = resources.files("uavplan.planning").joinpath("data", DATA_FILE).read_bytes()
    with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
        return FuzzyStepTable(**{name: arrays[name] for name in _ARRAYS})


def write_fuzzy_step_table(target: Path) -> FuzzyStepTable:
    """Build the table with scikit-fuzzy and write it to ``target`` (atomically)."""
    from uavplan.fileio import atomic_write_bytes
    from uavplan.planning.fuzzy import build_fuzzy_step_table

    table = build_fuzzy_step_table()
    buffer = io.BytesIO()
    np.savez(buffer, **{name: getattr(table, name) for name in _ARRAYS})
    atomic_write_bytes(target, buffer.getvalue())
    return table


def main() -> None:
    """Rebuild ``uavplan/planning/data/fuzzy_step_table.npz`` in the source tree."""
    target = Path(__file__).resolve().parent / "data" / DATA_FILE
    table = write_fuzzy_step_table(target)
    print(f"wrote {target} ({table.table.shape[0]} x {table.table.shape[1]} nodes)")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

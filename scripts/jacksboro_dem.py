"""Convert matplotlib's sample DEM ``jacksboro_fault_dem.npz`` once into the DEM grid of
``envs/jacksboro/`` (a ``.npz`` grid that ``uavplan.terrain`` reads): run from the repository.

Provenance. matplotlib ships the file as sample data (``mpl-data/sample_data/``) for its
shading examples; it is a 3 arc-second DEM (int16 metres) around the Jacksboro fault,
Tennessee, with keys ``elevation`` (344 x 403), ``xmin``, ``xmax``, ``ymin``, ``ymax``, ``dx``,
``dy`` (degrees). What was checked before trusting them:

- ``(xmax - xmin) / dx`` and ``|ymax - ymin| / dy`` are 403.0 and 344.0: the extent spans
  pixel edges, so posts sit at pixel centres, half a step inside; those centres fall on the
  3″ SRTM post lattice (multiples of 3″).
- ``ymin`` (36.7329) is larger than ``ymax`` (36.4463): the keys are swapped. Row 0 is taken to
  be the northern edge, the raster convention and the one matplotlib's own 3-D example uses
  (it pairs row 0 with ``ymin``). That orientation was not checked against an outside source.
- The vertical datum is not stated; 3″ DEMs of this kind are SRTM/NED heights above the
  geoid, which is what the world states (EGM96).

Usage: python scripts/jacksboro_dem.py  (writes envs/jacksboro/jacksboro_3s.npz)
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import numpy as np

OUT = Path(__file__).resolve().parent.parent / "envs" / "jacksboro" / "jacksboro_3s.npz"


def main() -> None:
    source = Path(matplotlib.get_data_path()) / "sample_data" / "jacksboro_fault_dem.npz"
    with np.load(source) as data:
        heights = data["elevation"]
        step = float(data["dx"])
        assert float(data["dy"]) == step
        west = float(data["xmin"])
        north = max(float(data["ymin"]), float(data["ymax"]))  # the swapped keys
        south = min(float(data["ymin"]), float(data["ymax"]))
        assert round((float(data["xmax"]) - west) / step) == heights.shape[1]
        assert round((north - south) / step) == heights.shape[0]
    os.makedirs(OUT.parent, exist_ok=True)
    np.savez_compressed(
        OUT,
        heights=heights.astype(np.int16),
        north=north - step / 2.0,  # the first post: a pixel centre
        west=west + step / 2.0,
        step=step,
        datum="EGM96 geoid (assumed: SRTM-like 3-arc-second heights; the sample states none)",
    )
    print(f"wrote {OUT} ({heights.shape[0]} x {heights.shape[1]} posts, {step * 3600:.1f}″)")


if __name__ == "__main__":
    main()

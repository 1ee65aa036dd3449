"""Exactness of the terrain segment test (issue 23's target): over many random segments above
random DEMs (edge slopes up to 60°, cells of 1 to 90 m), the exact clearance test
(``Terrain.segments_clear`` / ``lowest_heights``) against the independent dense check of
``tests/terrain_reference.py``. Prints the worst |exact − reference| / scale and the verdicts
that disagree outside the band of 1e-9 × scale.

Usage: python scripts/terrain_exactness.py [--segments 100000] [--seed 23500] [--per-dem 100]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from terrain_reference import (  # noqa: E402
    random_segments,
    random_terrain,
    reference_lowest,
    world_scale,
)

BAND = 1e-9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=23_500)
    parser.add_argument("--per-dem", type=int, default=100)
    args = parser.parse_args()
    worst, disagree, decided, close, done, dems = 0.0, 0, 0, 0, 0, 0
    while done < args.segments:
        rng = np.random.default_rng([args.seed, dems])
        terrain = random_terrain(rng)
        count = min(args.per_dem, args.segments - done)
        a, b = random_segments(rng, terrain, count)
        scale = world_scale(terrain)
        exact = terrain.lowest_heights(a, b)
        reference = reference_lowest(terrain, a, b)
        worst = max(worst, float(np.abs(exact - reference).max()) / scale)
        margin = reference - terrain.clearance
        outside = np.abs(margin) > BAND * scale
        clear = terrain.segments_clear(a, b, scale)
        disagree += int((clear[outside] != (margin[outside] >= 0)).sum())
        decided += int(outside.sum())
        close += int((~outside).sum())
        done += count
        dems += 1
    print(
        f"{done} segments over {dems} DEMs (seed {args.seed}): worst |exact - reference| / scale "
        f"= {worst:.3g}; verdicts outside the 1e-9 x scale band: {decided}, disagreeing: "
        f"{disagree}; inside the band: {close}"
    )


if __name__ == "__main__":
    main()

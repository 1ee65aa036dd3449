"""Time to load and crop a 1″ SRTM tile (3601 x 3601) into a world (issue 23's target: under
2 s): writes a synthetic tile and a world over it into a temporary folder, then times
``load_world`` (read, hash, crop, resample, validate) a few times.

Usage: python scripts/terrain_load_time.py [--size 5000] [--repeat 5] [--seed 23600]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from uavplan.world import load_world


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=float, default=5000.0, help="world side in metres")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--seed", type=int, default=23_600)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    with tempfile.TemporaryDirectory() as folder:
        tile = Path(folder) / "N36W085.hgt"
        heights = 300.0 + np.cumsum(rng.normal(0.0, 2.0, size=(3601, 3601)), axis=1)
        np.clip(heights, -500, 8000).astype(">i2").tofile(tile)
        world = Path(folder) / "w.yaml"
        side = args.size
        world.write_text(
            "origin: {lat: 36.5, lon: -84.5, alt_amsl: 0.0}\n"
            "terrain: {file: N36W085.hgt, voids: fill}\n"
            f"bounds: {{min: [0, 0, -1000], max: [{side}, {side}, 9000]}}\n"
            f"start: [10, 10, 8500]\ngoal: [{side - 10}, {side - 10}, 8500]\n"
        )
        times = []
        for _ in range(args.repeat):
            began = time.perf_counter()
            loaded = load_world(world)
            times.append(time.perf_counter() - began)
        shape = loaded.terrain.shape
    print(
        f"1\" tile 3601x3601, world {side:g} m a side ({shape[0]}x{shape[1]} local nodes): "
        f"load_world median {statistics.median(times):.3f} s, max {max(times):.3f} s "
        f"over {args.repeat} (seed {args.seed})"
    )


if __name__ == "__main__":
    main()

"""Time to load a world whose ``buildings`` file holds N footprints (issue 22: 10,000 in under
2 s): a synthetic city of rotated rectangles, L shapes and courtyards (holes) drawn from a seed
on a grid about the origin, written as GeoJSON once, then loaded by ``load_world`` RUNS times.

    python scripts/map_load_time.py [--count 10000] [--seed 22000] [--runs 5]

Prints the median and every run's wall time of load_world, and of the GeoJSON reading alone
(uavplan.mapdata.load_buildings), in seconds, and the median CPU time of the process (the
steadier figure on a loaded machine: waiting for a core counts in the wall time only).
Prints the load average first.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from uavplan.mapdata import BuildingsSpec, load_buildings
from uavplan.mission.geo import enu_to_geodetic
from uavplan.mission.items import Home
from uavplan.world import load_world

ORIGIN = Home.from_degrees(60.1699, 24.9384, 10.0)
PITCH = 30.0  # metres between building centres


def footprint(rng: np.random.Generator, centre: np.ndarray) -> list[np.ndarray]:
    """Rings (shell, holes) in local metres of one building at ``centre``."""
    kind = rng.integers(3)
    w, d = rng.uniform(10, 22), rng.uniform(10, 22)
    if kind == 0:
        shell = np.array([[0, 0], [w, 0], [w, d], [0, d]])
        rings = [shell]
    elif kind == 1:
        t = min(w, d) * 0.4
        rings = [np.array([[0, 0], [w, 0], [w, t], [t, t], [t, d], [0, d]])]
    else:
        rings = [
            np.array([[0, 0], [w, 0], [w, d], [0, d]]),
            np.array(
                [[w * 0.3, d * 0.3], [w * 0.3, d * 0.7], [w * 0.7, d * 0.7], [w * 0.7, d * 0.3]]
            ),
        ]
    angle = rng.uniform(0, math.pi)
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    return [(ring - [w / 2, d / 2]) @ rotation.T + centre for ring in rings]


def city(count: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(count))
    features = []
    for index in range(count):
        centre = (np.array([index % side, index // side]) - side / 2) * PITCH
        rings = []
        for ring in footprint(rng, centre):
            geo = enu_to_geodetic(np.column_stack([ring, np.zeros(len(ring))]), ORIGIN)
            lonlat = geo[:, [1, 0]].tolist()
            rings.append(lonlat + [lonlat[0]])
        tags = {"building:levels": int(rng.integers(1, 9))} if rng.random() < 0.5 else {}
        features.append({"type": "Feature", "id": f"b{index}", "properties": tags,
                         "geometry": {"type": "Polygon", "coordinates": rings}})  # fmt: skip
    return {"type": "FeatureCollection", "features": features}, side * PITCH / 2 + PITCH


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=10000)
    parser.add_argument("--seed", type=int, default=22000)
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    print("load average " + " ".join(f"{v:.2f}" for v in os.getloadavg()))
    document, half = city(args.count, args.seed)
    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "city.geojson").write_text(json.dumps(document))
        world_file = Path(folder) / "city.yaml"
        world_file.write_text(
            f"origin: {{lat: {ORIGIN.lat}, lon: {ORIGIN.lon}, alt_amsl: 10.0}}\n"
            f"bounds: {{min: [{-half}, {-half}, 0], max: [{half}, {half}, 60]}}\n"
            f"start: [{-half + 1}, {-half + 1}, 50]\ngoal: [{half - 1}, {half - 1}, 50]\n"
            "buildings: {file: city.geojson}\n"
        )
        spec = BuildingsSpec(Path(folder) / "city.geojson")
        low, high = np.array([-half, -half, 0.0]), np.array([half, half, 60.0])
        for label, load in (
            ("load_buildings", lambda: load_buildings(spec, ORIGIN, low, high)),
            ("load_world", lambda: load_world(world_file)),
        ):
            times, cpu = [], []
            for _ in range(args.runs):
                began, began_cpu = time.perf_counter(), time.process_time()
                result = load()
                times.append(time.perf_counter() - began)
                cpu.append(time.process_time() - began_cpu)
            count = len(result.footprints) if label == "load_buildings" else len(result.prisms)
            runs = " ".join(f"{t:.3f}" for t in times)
            print(
                f"{label:<15} {count} footprints: median {statistics.median(times):.3f} s wall "
                f"({runs}), {statistics.median(cpu):.3f} s CPU"
            )


if __name__ == "__main__":
    main()

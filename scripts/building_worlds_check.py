"""Random building worlds x planners: colliding outputs at any stage, and crashes (issue 22:
300 worlds x {baifr, bi-rrt-star}, 0 colliding outputs, 0 crashes).

    python scripts/building_worlds_check.py [--worlds 300] [--seed 22000] [--planners baifr,bi-rrt-star]

World i is ``uavplan world generate buildings --seed SEED+i``, planned with the planner's seed
SEED+i to its first path (``--first-solution``), then post-processed and made a mission as
``uavplan plan`` does. Every stage (raw, pruned, smoothed, waypoint legs) is checked by a dense
test written here, independent of uavplan's geometry: points every SPACING metres along each
leg, their distance to each prism from shapely (footprint with holes) and the z range, against
the safety margin less 1e-6 x the world's scale. Prints one line per planner (solved,
unsolved, crashed, colliding per stage) and the seeds of any failure.
"""

from __future__ import annotations

import argparse
import os
import time
import traceback

import numpy as np
import shapely

from uavplan.run import RunSettings, plan_mission
from uavplan.settings import RunChoices
from uavplan.worldgen import generate_world

SPACING = 0.05  # metres between the dense check's points
STAGES = ("raw", "pruned", "smoothed", "waypoints")


def dense_points(path: np.ndarray, spacing: float) -> np.ndarray:
    """(M, 3) points along the polyline ``path`` (N, 3), at most ``spacing`` apart."""
    pieces = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        t = np.arange(1, count + 1)[:, None] / count
        pieces.append(a + t * (b - a))
    return np.vstack(pieces)


def least_clearance(world, path: np.ndarray) -> float:
    """The least distance from the dense points of ``path`` to any prism (0 inside one)."""
    points = dense_points(np.asarray(path, dtype=float), SPACING)
    flat = shapely.points(points[:, :2])
    least = np.inf
    p = world.prisms
    for shell, holes, low, high in zip(p.shells, p.holes, p.z_min, p.z_max):
        polygon = shapely.Polygon(shell, holes)
        d_xy = shapely.distance(flat, polygon)  # 0 inside the footprint (holes are outside)
        d_z = np.maximum(np.maximum(low - points[:, 2], points[:, 2] - high), 0.0)
        least = min(least, float(np.hypot(d_xy, d_z).min()))
    return least


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=300)
    parser.add_argument("--seed", type=int, default=22000)
    parser.add_argument("--planners", default="baifr,bi-rrt-star")
    args = parser.parse_args()
    print("load average " + " ".join(f"{v:.2f}" for v in os.getloadavg()))
    planners = args.planners.split(",")
    tally = {name: {"solved": 0, "unsolved": 0, "crashed": 0, **dict.fromkeys(STAGES, 0)}
             for name in planners}  # fmt: skip
    failures: list[str] = []
    began = time.perf_counter()
    for i in range(args.worlds):
        seed = args.seed + i
        world = generate_world("buildings", seed).world
        for name in planners:
            choices = RunChoices(planner=name, seed=seed, first_solution=True)
            try:
                run = plan_mission(world, RunSettings.resolve(overrides=choices))
            except Exception:  # a crash is what this script counts
                tally[name]["crashed"] += 1
                failures.append(f"{name} seed {seed}: crash\n{traceback.format_exc()}")
                continue
            if not run.solved:
                tally[name]["unsolved"] += 1
                failures.append(f"{name} seed {seed}: unsolved ({run.result.status.value})")
                continue
            tally[name]["solved"] += 1
            stages = run.stages
            paths = (stages.raw_path, stages.pruned_path, stages.smoothed_path, stages.waypoints)
            for stage, path in zip(STAGES, paths):
                clearance = least_clearance(world, path)
                if clearance < world.margin - 1e-6 * world.scale:
                    tally[name][stage] += 1
                    failures.append(f"{name} seed {seed}: {stage} clearance {clearance:.6f} m")
        if (i + 1) % 25 == 0:
            print(f"  {i + 1} worlds, {time.perf_counter() - began:.0f} s", flush=True)
    elapsed = time.perf_counter() - began
    print(f"{args.worlds} building worlds, seeds {args.seed}..{args.seed + args.worlds - 1}, "
          f"{elapsed:.0f} s")  # fmt: skip
    for name, counts in tally.items():
        colliding = ", ".join(f"{stage} {counts[stage]}" for stage in STAGES)
        print(f"{name:<12} solved {counts['solved']}, unsolved {counts['unsolved']}, "
              f"crashed {counts['crashed']}; colliding: {colliding}")  # fmt: skip
    for line in failures:
        print(line)


if __name__ == "__main__":
    main()

"""Random terrain worlds (issue 23's targets): plan each with baifr and bi-rrt-star, count the
points of every output stage (raw, pruned, smoothed, waypoint legs) below the terrain
clearance by the independent dense check of ``tests/terrain_reference.py``, count crashes,
and compare the time per sample with the world's flat twin (the same bounds, start and goal,
no terrain).

Each world, by default: a 1″ DEM (.npz grid, ~30 m posts) with a ridge across the start-goal
line (a random crest height and a pass), wavy foothills, 8 random towers (vertical cylinders,
also in the flat twin), and start and goal 30 m above the ground. With ``--kind terrain``: the
worlds of ``uavplan world generate terrain`` (world seeds SEED, SEED+1, ...; a synthetic
ground whose ridges stand above the ceiling but at their passes), the flat twin the same world
without its ground.

Usage: python scripts/terrain_worlds.py [--worlds 300] [--seed 23700] [--iterations 500]
       [--kind terrain] [--engine numpy|compiled]

``--engine`` runs both worlds of each pair with that engine's tests (``World.with_engine``).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from terrain_reference import reference_lowest  # noqa: E402

from uavplan.engines import ENGINES  # noqa: E402
from uavplan.run import RunSettings, plan_mission  # noqa: E402
from uavplan.settings import RunChoices  # noqa: E402
from uavplan.world import World, load_world, world_from_data  # noqa: E402
from uavplan.worldgen import generate_world  # noqa: E402

PLANNERS = ("baifr", "bi-rrt-star")
STEP = 1.0 / 3600.0  # 1″


def write_world(folder: Path, rng: np.random.Generator, index: int) -> tuple[Path, Path]:
    """A random ridge world and its flat twin in ``folder``."""
    lat0, lon0 = 36.5, -84.5
    side = float(rng.uniform(1500.0, 3000.0))
    metres_lon = 111_320.0 * np.cos(np.radians(lat0))
    rows = int(side / (STEP * 111_320.0)) + 8
    cols = int(side / (STEP * metres_lon)) + 8
    north, west = lat0 + (rows - 4) * STEP, lon0 - 4 * STEP
    y = (north - np.arange(rows) * STEP - lat0)[:, None] * 111_320.0
    x = (west + np.arange(cols) * STEP - lon0)[None, :] * metres_lon
    # The ridge: a band across the diagonal start -> goal, with a pass somewhere along it.
    u = (x + y) / np.sqrt(2.0) - side / np.sqrt(2.0)
    v = (x - y) / np.sqrt(2.0)
    crest = rng.uniform(80.0, 300.0)
    width = rng.uniform(0.05, 0.2) * side
    notch = 1.0 - rng.uniform(0.3, 0.8) * np.exp(
        -(((v - rng.uniform(-0.3, 0.3) * side) / (0.1 * side)) ** 2)
    )
    heights = crest * notch * np.exp(-((u / width) ** 2))
    for _ in range(3):
        k = 2.0 * np.pi / rng.uniform(200.0, 800.0)
        angle = rng.uniform(0.0, np.pi)
        heights = heights + rng.uniform(5.0, 25.0) * np.sin(
            k * (np.cos(angle) * x + np.sin(angle) * y) + rng.uniform(0, 6.3)
        )
    # z = 0 (the origin, the mission's home) at the lowest ground: every start is above home.
    heights = heights - heights.min()
    alt = 200.0
    grid = folder / f"dem{index}.npz"
    np.savez(
        grid, heights=np.round(heights + alt).astype(np.int16), north=north, west=west, step=STEP
    )
    clearance = float(rng.uniform(10.0, 30.0))
    top = float(heights.max()) + clearance + rng.uniform(40.0, 150.0)
    low_z = float(heights.min()) - 10.0
    towers = "".join(
        f"  - cylinder: {{center: [{cx:.1f}, {cy:.1f}], radius: {r:.1f}, z_min: {low_z:.1f}, "
        f"z_max: {low_z + h:.1f}}}\n"
        for cx, cy, r, h in zip(
            rng.uniform(0.2, 0.8, 8) * side,
            rng.uniform(0.2, 0.8, 8) * side,
            rng.uniform(15.0, 50.0, 8),
            rng.uniform(50.0, 400.0, 8),
        )
    )
    body = (
        f"bounds: {{min: [0, 0, {float(heights.min()) - 10:.1f}], max: [{side:.1f}, {side:.1f}, {top:.1f}]}}\n"
        f"start: [{0.05 * side:.1f}, {0.05 * side:.1f}, 0]\ngoal: [{0.95 * side:.1f}, {0.95 * side:.1f}, 0]\n"
        "obstacles:\n" + towers
    )
    world = folder / f"terrain{index}.yaml"
    world.write_text(
        f"origin: {{lat: {lat0}, lon: {lon0}, alt_amsl: {alt}}}\n"
        f"terrain: {{file: {grid.name}}}\nterrain_clearance: {clearance:.1f}\n"
        "start_agl: 30\ngoal_agl: 30\n" + body
    )
    terrain_world = load_world(world)
    flat = folder / f"flat{index}.yaml"
    flat.write_text(
        body.replace(
            f"start: [{0.05 * side:.1f}, {0.05 * side:.1f}, 0]",
            f"start: [{0.05 * side:.1f}, {0.05 * side:.1f}, {terrain_world.start[2]:.3f}]",
        ).replace(
            f"goal: [{0.95 * side:.1f}, {0.95 * side:.1f}, 0]",
            f"goal: [{0.95 * side:.1f}, {0.95 * side:.1f}, {terrain_world.goal[2]:.3f}]",
        )
    )
    return world, flat


def generated_pair(seed: int) -> tuple[World, World]:
    """The terrain kind's world of ``seed`` and its flat twin (the same data without ground)."""
    world = generate_world("terrain", seed).world
    data = world.to_dict()
    for key in ("terrain", "terrain_clearance"):
        data.pop(key)
    return world, world_from_data(data, source=f"{world.name} (flat)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=300)
    parser.add_argument("--seed", type=int, default=23_700)
    parser.add_argument("--iterations", type=int, default=500)
    parser.add_argument(
        "--kind",
        choices=("ridge", "terrain"),
        default="ridge",
        help="ridge: this script's DEM worlds; terrain: the terrain world kind",
    )
    parser.add_argument("--engine", choices=ENGINES, default="numpy")
    args = parser.parse_args()
    below = {p: 0 for p in PLANNERS}
    crashes = {p: 0 for p in PLANNERS}
    unsolved = {p: 0 for p in PLANNERS}
    ratios = {p: [] for p in PLANNERS}
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        for index in range(args.worlds):
            if args.kind == "terrain":
                world, flat = generated_pair(args.seed + index)
            else:
                rng = np.random.default_rng([args.seed, index])
                world_file, flat_file = write_world(folder, rng, index)
                world, flat = load_world(world_file), load_world(flat_file)
            world, flat = world.with_engine(args.engine), flat.with_engine(args.engine)
            band = 1e-9 * world.scale
            for planner in PLANNERS:
                choices = RunChoices(
                    planner=planner, seed=index, iterations=args.iterations, engine=args.engine
                )
                settings = RunSettings.resolve(overrides=choices)
                try:
                    run = plan_mission(world, settings)
                    twin = plan_mission(flat, settings)
                except Exception as error:  # a crash is counted, not raised
                    crashes[planner] += 1
                    print(f"world {index} {planner}: crash {error!r}", file=sys.stderr)
                    continue
                if not run.solved or run.stages is None:
                    unsolved[planner] += 1
                    continue
                s = run.stages
                for path in (s.raw_path, s.pruned_path, s.smoothed_path, s.waypoints):
                    lowest = reference_lowest(world.terrain, path[:-1], path[1:])
                    below[planner] += int((lowest < world.terrain.clearance - band).sum())
                # Per sample only where both runs drew the whole budget (a twin whose straight
                # line is free ends after a handful of samples: no per-sample cost to compare).
                if run.result.samples == twin.result.samples == args.iterations:
                    per = run.result.time_s / run.result.samples
                    ratios[planner].append(per / (twin.result.time_s / twin.result.samples))
            # Progress, one line a world (the summary comes at the end).
            print(f"world {index}: {world.terrain.shape} DEM nodes", file=sys.stderr, flush=True)
    for planner in PLANNERS:
        r = ratios[planner] or [float("nan")]
        print(
            f"{planner}: {args.worlds} {args.kind} worlds (seed {args.seed}, "
            f"{args.iterations} samples, {args.engine} engine): "
            f"segments below the clearance {below[planner]}, crashes {crashes[planner]}, "
            f"unsolved {unsolved[planner]}; time per sample / flat twin's, over the "
            f"{len(ratios[planner])} pairs that drew the whole budget: median "
            f"{statistics.median(r):.2f}, max {max(r):.2f}"
        )


if __name__ == "__main__":
    main()

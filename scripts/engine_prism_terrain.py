"""Per-call time of the prism and terrain tests, numpy engine against compiled (issue 24).

    python scripts/engine_prism_terrain.py [--calls 2000] [--repeats 3] [--seed 24]

The calls are the ones a growth step makes, at the sizes it makes them:
- prisms (``uavplan.prisms`` / ``uavplan.compiled.prisms`` on the world's ``CompiledPrisms``,
  as a compiled checker holds them): ``pairs_hit`` on 1, 10 and 40
  (segment, prism) pairs (segments of 2-20 m beside the buildings, the world's margin), and
  ``signed_distances`` and ``normals`` (3 prisms) of one point, on the bundled Helsinki block
  (``envs/helsinki``) and on a generated ``buildings`` world (``--seed``);
- terrain (``Terrain`` / its ``CompiledTerrain``): ``segments_clear`` on 1, 10 and 40
  segments (sample-sized: 1-20 cells, ends around the clearance), ``points_clear``,
  ``distance_bound`` and ``normal`` of one point, on the bundled 3″ Jacksboro DEM and on a 1″
  ridge world of ``scripts/terrain_worlds.py`` (``--seed``).
Every compiled answer is checked against numpy's before it is timed. Printed: the best of
``--repeats`` mean µs per call over ``--calls`` calls, per engine, and numpy / compiled.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
from terrain_worlds import write_world  # noqa: E402

from uavplan import prisms  # noqa: E402
from uavplan.compiled import prisms as compiled_prisms  # noqa: E402
from uavplan.compiled import terrain as compiled_terrain  # noqa: E402
from uavplan.geometry import inflation  # noqa: E402
from uavplan.world import World, load_world  # noqa: E402
from uavplan.worldgen import generate_world  # noqa: E402

SIZES = (1, 10, 40)


def per_call_us(call: Callable[[], object], calls: int, repeats: int) -> float:
    """The best of ``repeats`` mean µs per call over ``calls`` calls (after one warm call)."""
    call()
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            call()
        best = min(best, (time.perf_counter() - start) / calls)
    return best * 1e6


def same(x, y) -> bool:
    x, y = np.asarray(x), np.asarray(y)
    if x.dtype == bool:
        return np.array_equal(x, y)
    return x.shape == y.shape and np.array_equal(x.view(np.int64), y.view(np.int64))


def compare(name: str, numpy_call: Callable, compiled_call: Callable, args) -> None:
    """Check the compiled call's answer against numpy's, time both and print a table row."""
    assert same(compiled_call(), numpy_call()), name
    numpy_us = per_call_us(numpy_call, args.calls, args.repeats)
    compiled_us = per_call_us(compiled_call, args.calls, args.repeats)
    print(f"| {name} | {numpy_us:,.1f} | {compiled_us:,.1f} | {numpy_us / compiled_us:,.1f}× |")


def prism_rows(label: str, world: World, rng: np.random.Generator, args) -> None:
    p, delta = world.prisms, inflation(world)
    e = p.edges
    # Segments starting beside random walls (within 3 m), 2-20 m long, at the walls' heights.
    count = max(SIZES)
    edge = rng.integers(0, len(e.owner), count)
    owner = e.owner[edge]
    start_xy = e.start[edge] + rng.uniform(0, 1, (count, 1)) * e.step[edge]
    start_xy += rng.uniform(-3.0, 3.0, (count, 2))
    z = rng.uniform(p.z_min[owner], p.z_max[owner] + 5.0)
    a = np.column_stack([start_xy, z])
    direction = rng.normal(0, 1, (count, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    d = direction * rng.uniform(2.0, 20.0, (count, 1))
    point, near = a[:1], owner[:3]
    calls = [
        (f"pairs_hit, {size} pairs", "pairs_hit", (p, a[:size], d[:size], owner[:size], delta))
        for size in SIZES
    ]
    calls.append((f"signed_distances, 1 point × {len(p)} prisms", "signed_distances", (p, point)))
    calls.append(("normals, 1 point × 3 prisms", "normals", (p, point[0], near)))
    held = compiled_prisms.CompiledPrisms.of(p)  # what a compiled checker holds
    for name, function, arguments in calls:
        compare(
            f"{label}: {name}",
            partial(getattr(prisms, function), *arguments),
            partial(getattr(compiled_prisms, function), held, *arguments[1:]),
            args,
        )


def terrain_rows(label: str, world: World, rng: np.random.Generator, args) -> None:
    numpy_terrain = world.terrain
    fast = compiled_terrain.CompiledTerrain.of(numpy_terrain)
    ny, nx = numpy_terrain.shape
    cell = np.array([numpy_terrain.dx, numpy_terrain.dy])
    low = np.array([numpy_terrain.x0, numpy_terrain.y0]) + cell
    high = low + cell * [nx - 3, ny - 3]
    count = max(SIZES)
    ends = []
    for _ in range(2):  # sample-sized segments (1-20 cells), ends around the clearance
        xy = rng.uniform(low, high, (count, 2)) if not ends else ends[0][:, :2]
        if ends:
            angle = rng.uniform(0, 2 * np.pi, count)
            length = rng.uniform(1.0, 20.0, count)[:, None] * cell.min()
            xy = np.clip(xy + length * np.column_stack([np.cos(angle), np.sin(angle)]), low, high)
        relief = float(np.ptp(numpy_terrain.heights))
        z = numpy_terrain.ground(xy) + numpy_terrain.clearance
        ends.append(np.column_stack([xy, z + rng.normal(0, 0.1 * relief, count)]))
    a, b = ends
    scale, point = world.scale, a[:1]
    calls = [
        (f"segments_clear, {size} segments", "segments_clear", (a[:size], b[:size], scale))
        for size in SIZES
    ]
    calls.append(("points_clear, 1 point", "points_clear", (point, scale)))
    calls.append(("distance_bound, 1 point", "distance_bound", (point,)))
    calls.append(("normal, 1 point", "normal", (point[0],)))
    for name, method, arguments in calls:
        compare(
            f"{label}: {name}",
            partial(getattr(numpy_terrain, method), *arguments),
            partial(getattr(fast, method), *arguments),
            args,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=24)
    args = parser.parse_args()
    print("| call | numpy µs | compiled µs | numpy / compiled |")
    print("|---|---:|---:|---:|")
    rng = np.random.default_rng(args.seed)
    helsinki = load_world(ROOT / "envs/helsinki/helsinki.yaml")
    prism_rows("helsinki", helsinki, rng, args)
    buildings = generate_world("buildings", args.seed).world
    prism_rows(f"buildings-{args.seed}", buildings, rng, args)
    terrain_rows("jacksboro 3″", load_world(ROOT / "envs/jacksboro/jacksboro.yaml"), rng, args)
    with tempfile.TemporaryDirectory() as folder:
        world_file, _ = write_world(Path(folder), np.random.default_rng([23_700, args.seed]), 0)
        terrain_rows(f"ridge 1″ (seed {args.seed})", load_world(world_file), rng, args)


if __name__ == "__main__":
    main()

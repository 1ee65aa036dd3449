"""Shared test helpers: random worlds and an independent dense collision check.

Imported as ``from support import ...`` (not from conftest: each test folder may have its own).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from uavplan.world import World, world_from_data

ROOT = Path(__file__).resolve().parent.parent
BUNDLED_WORLDS = sorted((ROOT / "envs").glob("*.yaml"))
PAPER_LIKE_WORLDS = sorted((ROOT / "envs" / "paper-like").glob("*.yaml"))


def random_world(rng: np.random.Generator, margin: float | None = None, count: int = 8) -> World:
    """A random 10 m world with spheres, cylinders and boxes (start/goal corners kept clear)."""
    obstacles = []
    for _ in range(count):
        kind = rng.integers(3)
        if kind == 0:
            obstacles.append(
                {
                    "sphere": {
                        "center": rng.uniform(2, 8, 3).tolist(),
                        "radius": float(rng.uniform(0.3, 1.5)),
                    }
                }
            )
        elif kind == 1:
            z_min = float(rng.uniform(0, 5))
            obstacles.append(
                {
                    "cylinder": {
                        "center": rng.uniform(2, 8, 2).tolist(),
                        "radius": float(rng.uniform(0.3, 1.2)),
                        "z_min": z_min,
                        "z_max": z_min + float(rng.uniform(0.5, 5)),
                    }
                }
            )
        else:
            low = rng.uniform(2, 7, 3)
            obstacles.append(
                {"box": {"min": low.tolist(), "max": (low + rng.uniform(0.3, 2.0, 3)).tolist()}}
            )
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 1],
            "goal": [10, 10, 9],
            "safety_margin": float(rng.uniform(0, 0.4)) if margin is None else margin,
            "obstacles": obstacles,
        }
    )


def dense_path_clearance(world: World, path: np.ndarray, spacing: float = 0.002) -> float:
    """Least signed distance minus margin along a polyline, by dense sampling (independent of
    the exact segment tests: it uses only point distances)."""
    from uavplan.geometry import signed_distance

    path = np.asarray(path, dtype=float)
    worst = np.inf
    for a, b in zip(path[:-1], path[1:]):
        count = max(2, int(np.ceil(np.linalg.norm(b - a) / spacing)) + 1)
        points = a + np.linspace(0, 1, count)[:, None] * (b - a)
        worst = min(worst, float(signed_distance(world, points).min()) - world.margin)
    return worst


# The planner keeps every turn and climb of its path within the limits (the join at the middle
# point included); smoothing can still exceed them slightly. These runs do (searched for once;
# the first that still violates is used, and at least one must).
STRICT_CASES = [
    ["envs/paper-like/3.yaml", "--planner", "bi-rrt-star", "--seed", "3", "--param", "max_yaw_deg=20"],
    ["envs/paper-like/5.yaml", "--planner", "bi-rrt-star", "--seed", "3", "--param", "max_yaw_deg=20"],
    ["envs/C.yaml", "--planner", "bi-rrt-star", "--seed", "1", "--param", "max_climb_deg=15",
     "--param", "max_descent_deg=10"],
]


def violating_plan_args(runner, app) -> list[str]:
    """``plan`` arguments whose mission breaks a yaw or pitch limit, found among STRICT_CASES
    by running them through ``app`` (the uavplan Typer app) with ``runner``."""
    for case in STRICT_CASES:
        args = ["plan", str(ROOT / case[0]), *case[1:], "--iterations", "400"]
        reported = runner.invoke(app, [*args, "--json"])
        assert reported.exit_code == 0, reported.output
        if json.loads(reported.stdout)["constraints"]["violations"]:
            return args
    raise AssertionError("no STRICT_CASES run violates its limits any more: find a new one")

"""Shared test helpers: random worlds and an independent dense collision check.

Imported as ``from support import ...`` (not from conftest: each test folder may have its own).
"""

from __future__ import annotations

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

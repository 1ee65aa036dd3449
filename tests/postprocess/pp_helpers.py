"""Synthetic raw planner paths for the post-processing tests (there is no planner here).

``roadmap_path`` finds a shortest path on a random roadmap (a PRM: free samples joined to their
nearest neighbours by exactly free segments, then Dijkstra), then cuts its legs into short steps
and jitters the intermediate points — a tortuous, collision-free, RRT-like raw path from the
exact start to the exact goal that hugs obstacles where the roadmap does.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree
from support import random_world

from uavplan.geometry import path_free, points_free, segments_free
from uavplan.world import World, load_world, world_from_data


def roadmap_path(
    world: World,
    rng: np.random.Generator,
    nodes: int = 250,
    neighbours: int = 10,
    step: float | None = None,
    jitter: float | None = None,
) -> np.ndarray:
    """An (N, 3) collision-free path start → goal; raises AssertionError if none is found."""
    step = 0.08 * world.scale if step is None else step
    jitter = 0.02 * world.scale if jitter is None else jitter
    for attempt in range(4):
        samples = rng.uniform(world.bounds_min, world.bounds_max, (nodes * (attempt + 1), 3))
        samples = samples[points_free(world, samples)]
        vertices = np.vstack([world.start, world.goal, samples])
        count = min(neighbours + 1, len(vertices))
        _, index = cKDTree(vertices).query(vertices, k=count)
        a = np.repeat(np.arange(len(vertices)), count - 1)
        b = index[:, 1:].ravel()
        free = segments_free(world, vertices[a], vertices[b])
        a, b = a[free], b[free]
        weight = np.linalg.norm(vertices[a] - vertices[b], axis=1)
        graph = coo_matrix((weight, (a, b)), shape=(len(vertices),) * 2).tocsr()
        _, previous = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
        if previous[1] < 0:
            continue
        chain = [1]
        while chain[-1] != 0:
            chain.append(int(previous[chain[-1]]))
        path = vertices[chain[::-1]]
        path = _jittered(world, rng, _subdivided(path, step), jitter)
        assert path_free(world, path)
        assert np.array_equal(path[0], world.start) and np.array_equal(path[-1], world.goal)
        return path
    raise AssertionError("no roadmap path found")


def _subdivided(path: np.ndarray, step: float) -> np.ndarray:
    pieces = []
    for a, b in zip(path[:-1], path[1:], strict=True):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pieces.append(a + np.linspace(0, 1, count, endpoint=False)[:, None] * (b - a))
    return np.vstack(pieces + [path[-1:]])


def _jittered(world: World, rng: np.random.Generator, path: np.ndarray, size: float) -> np.ndarray:
    """Move interior points at random, odd then even indices, keeping each move only where the
    point and both of its legs stay free."""
    path = path.copy()
    for parity in (1, 2, 1, 2):
        index = np.arange(parity, len(path) - 1, 2)
        if len(index) == 0:
            continue
        moved = path[index] + rng.normal(0.0, size, (len(index), 3))
        ok = points_free(world, moved)
        ok &= segments_free(world, path[index - 1], moved)
        ok &= segments_free(world, moved, path[index + 1])
        path[index[ok]] = moved[ok]
    return path


def corner_world(
    margin: float = 0.0, start: tuple = (1, 3, 5), goal: tuple = (7.5, 9, 5)
) -> World:
    """A tall box x, y ∈ [4, 6]; paths in the plane z = 5 turn left around its edge (6, 4)."""
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": list(start),
            "goal": list(goal),
            "safety_margin": margin,
            "obstacles": [{"box": {"min": [4, 4, 0], "max": [6, 6, 10]}}],
        }
    )


@cache
def random_case(seed: int) -> tuple[World, np.ndarray]:
    """A random world (8 or 15 obstacles, random margin) and a roadmap raw path through it."""
    rng = np.random.default_rng(1000 + seed)
    world = random_world(rng, count=8 if seed % 2 else 15)
    return world, roadmap_path(world, rng)


@cache
def bundled_case(path: Path) -> tuple[World, np.ndarray]:
    """A bundled world (envs/*.yaml) and a roadmap raw path through it."""
    world = load_world(path)
    return world, roadmap_path(world, np.random.default_rng(7))


def slalom_world(rng: np.random.Generator) -> World:
    """Four walls across x with one gap each, on alternating sides, and a few spheres between:
    a path must zig-zag through the gaps, hugging their edges (many tight corners)."""
    margin = float(rng.uniform(0.0, 0.25))
    obstacles = []
    for index, x in enumerate((2.0, 4.0, 6.0, 8.0)):
        low, high = (0.5, 4.0) if index % 2 == 0 else (6.0, 9.5)
        gap = float(rng.uniform(low, high - 1.2))
        wall = {"min": [x, 0.0, 0.0], "max": [x + 0.4, 10.0, 10.0]}
        obstacles.append({"box": {**wall, "max": [x + 0.4, gap, 10.0]}})
        obstacles.append({"box": {**wall, "min": [x, gap + 1.2, 0.0]}})
    for x in (3.2, 5.2, 7.2):
        center = [x, float(rng.uniform(2, 8)), float(rng.uniform(2, 8))]
        obstacles.append({"sphere": {"center": center, "radius": float(rng.uniform(0.3, 0.6))}})
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0.5, 9.0, 2.0],
            "goal": [9.5, 9.0, 8.0],
            "safety_margin": margin,
            "obstacles": obstacles,
        }
    )


@cache
def slalom_case(seed: int) -> tuple[World, np.ndarray]:
    """A slalom world and a roadmap raw path through its gaps."""
    rng = np.random.default_rng(2000 + seed)
    world = slalom_world(rng)
    return world, roadmap_path(world, rng, nodes=600, neighbours=12)


SEEDS = range(24)
SLALOM_SEEDS = range(8)

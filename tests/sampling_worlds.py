"""Random worlds and search pairs for the compiled engine's tests: prisms, a ground, and the
same search pair in a numpy world and in its compiled twin."""

from __future__ import annotations

import numpy as np

from uavplan.geometry import Boxes, Cylinders, Spheres
from uavplan.planning.pair import SearchPair
from uavplan.prisms import Prisms
from uavplan.terrain import Terrain
from uavplan.world import World

# Obstacle kinds: one kind of shape, the three mixed, mixed with prisms, or over terrain.
KINDS = ("spheres", "cylinders", "boxes", "mixed", "prisms", "terrain")
SIDE = 10.0


def star_prisms(rng, count: int, side: float = SIDE) -> Prisms:
    """``count`` star-shaped (non-convex) prisms in a ``side`` m cube."""
    shells = []
    for _ in range(count):
        points = int(rng.integers(3, 9))
        angle = (np.arange(points) + rng.uniform(0, 0.8, points)) * (2 * np.pi / points)
        radius = rng.uniform(0.4, 1.5, points)
        centre = rng.uniform(0, side, 2)
        shells.append(centre + np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]))
    z_min = rng.uniform(0, 0.7 * side, count)
    return Prisms(tuple(shells), ((),) * count, z_min, z_min + rng.uniform(0.5, 4, count))


def rolling_ground(rng) -> Terrain:
    """A ground of 0-2.5 m under the 10 m cube, 1 m cells, with 0.3 m of clearance."""
    return Terrain(0.0, 0.0, 1.0, 1.0, rng.uniform(0.0, 2.5, (11, 11)), clearance=0.3)


def random_world(rng, kind: str, count: int, margin: float = 0.3) -> World:
    """A numpy-engine 10 m world of ``count`` obstacles of ``kind``: "prisms" adds as many
    prisms to mixed shapes, "terrain" puts mixed shapes (a third of them) over a ground."""
    prisms, terrain = Prisms.empty(), None
    if kind == "prisms":
        prisms = star_prisms(rng, count // 2)
        count -= count // 2
    if kind == "terrain":
        terrain = rolling_ground(rng)
        count = count // 3
    if kind in ("mixed", "prisms", "terrain"):
        ns, nc = int(rng.integers(0, count + 1)), 0
        nc = int(rng.integers(0, count - ns + 1))
        nb = count - ns - nc
    else:
        ns, nc, nb = (count if kind == name else 0 for name in KINDS[:3])
    z_min = rng.uniform(0, 7, nc)
    low = rng.uniform(0, SIDE, (nb, 3))
    return World(
        np.zeros(3),
        np.full(3, SIDE),
        np.full(3, 0.1),
        np.full(3, SIDE - 0.1),
        margin,
        spheres=Spheres(rng.uniform(0, SIDE, (ns, 3)), rng.uniform(0.3, 1.5, ns)),
        cylinders=Cylinders(
            rng.uniform(0, SIDE, (nc, 2)), rng.uniform(0.3, 1.2, nc), z_min, z_min + 3.0
        ),
        boxes=Boxes(low, low + rng.uniform(0.3, 2.0, (nb, 3))),
        prisms=prisms,
        terrain=terrain,
    )


def pairs(rng, world: World) -> tuple[SearchPair, SearchPair]:
    """The same pair in ``world`` (numpy) and in its compiled twin, solved at a random C_best."""
    compiled = world.with_engine("compiled")
    a, b = rng.uniform(0, SIDE, 3), rng.uniform(0, SIDE, 3)
    numpy_pair = SearchPair(world, a, b, ("a", "b"))
    compiled_pair = SearchPair(compiled, a, b, ("a", "b"))
    numpy_pair.bound = compiled_pair.bound = numpy_pair.c_min * rng.uniform(1.0, 1.6)
    return numpy_pair, compiled_pair


def same_sample(one, other) -> bool:
    if one.distances is None or other.distances is None:
        distances = one.distances is None and other.distances is None
    else:
        distances = np.array_equal(one.distances, other.distances)
    return bool(np.array_equal(one.point, other.point) and one.is_target == other.is_target) and (
        distances
    )

"""Random worlds and search pairs for the compiled engine's sampling and steering tests: the
same pair in a numpy world and in its compiled twin."""

from __future__ import annotations

import numpy as np

from uavplan.geometry import Boxes, Cylinders, Spheres
from uavplan.planning.pair import SearchPair
from uavplan.world import World

KINDS = ("spheres", "cylinders", "boxes", "mixed")
SIDE = 10.0


def random_world(rng, kind: str, count: int, margin: float = 0.3) -> World:
    """A numpy-engine 10 m world of ``count`` obstacles of ``kind``."""
    if kind == "mixed":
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

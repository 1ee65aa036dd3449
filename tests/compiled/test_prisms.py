"""The compiled prisms against the numpy engine, their specification: the same float64 bits
for distances, nearest points and normals, the same booleans for the segment test, over many
random seeds of convex, non-convex and courtyard prisms, margins 0 to 2, grazing segments
(the margin ± 1e-6 and exactly), degenerate, vertical and level segments, and empty inputs."""

from __future__ import annotations

import numpy as np
import pytest
from test_prisms import random_prism_world

from uavplan import prisms as reference
from uavplan.compiled import prisms as compiled

MARGINS = [0.0, 0.05, 0.3, 1.0, 2.0]


def same_bits(x: np.ndarray, y: np.ndarray) -> bool:
    """Equal shapes and float64 bits (a NaN equals itself, 0.0 differs from −0.0)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    return x.shape == y.shape and np.array_equal(x.view(np.int64), y.view(np.int64))


def grazing_segments(rng, p, delta: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    """(count, 3) starts and ends passing δ + ν from a random wall edge (ν in {−1e-6, 0,
    1e-6}), level and parallel to it, or along a vertical edge, or over a roof edge."""
    e = p.edges
    edge = rng.integers(0, len(e.owner), count)
    owner = e.owner[edge]
    z0, z1 = p.z_min[owner], p.z_max[owner]
    step = e.step[edge]
    length = np.linalg.norm(step, axis=1)
    outward = np.column_stack([step[:, 1], -step[:, 0]]) / length[:, None]
    outward *= rng.choice([-1.0, 1.0], count)[:, None]  # either side of the wall
    offset = max(delta, 0.0) + rng.choice([-1e-6, 0.0, 1e-6], count)
    at = e.start[edge] + rng.uniform(0.0, 1.0, count)[:, None] * step
    centre = at + offset[:, None] * outward
    half = rng.uniform(0.1, 2.0, count)[:, None] * step / length[:, None]
    z = rng.uniform(z0, z1)
    kind = rng.integers(0, 3, count)
    # kind 2: just above the roof, by the same offset.
    z = np.where(kind == 2, z1 + offset, z)
    a = np.column_stack([centre - half, z])
    b = np.column_stack([centre + half, z])
    # kind 1: a vertical segment by the edge's start corner.
    corner = e.start[edge] + offset[:, None] * outward
    vertical = kind == 1
    a[vertical] = np.column_stack([corner, z0 - 1.0])[vertical]
    b[vertical] = np.column_stack([corner, z1 + 1.0])[vertical]
    return a, b


def random_segments(rng, p, delta: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    a = rng.uniform(-8, 8, (count, 3))
    b = a + rng.normal(0, 3.0, (count, 3))
    b[: count // 8] = a[: count // 8] + rng.normal(0, 0.2, (count // 8, 3))  # short
    b[-4:] = a[-4:]  # points
    b[-8:-4, :2] = a[-8:-4, :2]  # vertical
    b[-12:-8, 2] = a[-12:-8, 2]  # level
    level = rng.integers(0, len(p), 4)
    a[-16:-12, 2] = b[-16:-12, 2] = p.z_max[level]  # level on a roof's plane
    ga, gb = grazing_segments(rng, p, delta, count)
    return np.vstack([a, ga]), np.vstack([b, gb])


@pytest.mark.parametrize("seed", range(10))
def test_pairs_hit_matches_numpy(seed):
    rng = np.random.default_rng(24_100 + seed)
    margin = MARGINS[seed % len(MARGINS)]
    world = random_prism_world(rng, 6, margin)
    p = world.prisms
    for delta in (margin - 1e-9 * world.scale, margin):
        a, b = random_segments(rng, p, delta, 150)
        d = b - a
        k = np.repeat(np.arange(len(a)), len(p))
        m = np.tile(np.arange(len(p)), len(a))
        expected = reference.pairs_hit(p, a[k], d[k], m, delta)
        for shapes in (p, compiled.CompiledPrisms.of(p)):
            got = compiled.pairs_hit(shapes, a[k], d[k], m, delta)
            assert got.dtype == bool
            assert np.array_equal(got, expected), np.flatnonzero(got != expected)[:5]
        assert 0 < expected.sum() < len(expected)


@pytest.mark.parametrize("seed", range(6))
def test_distances_nearest_points_and_normals_have_numpy_bits(seed):
    rng = np.random.default_rng(24_200 + seed)
    world = random_prism_world(rng, 7, 0.0)
    p = world.prisms
    points = rng.uniform(-8, 8, (300, 3))
    # Points on the walls, corners and roofs, and inside: ties and zeros.
    e = p.edges
    edge = rng.integers(0, len(e.owner), 60)
    points[:60, :2] = e.start[edge] + rng.choice([0.0, 0.5, 1.0], 60)[:, None] * e.step[edge]
    points[:30, 2] = p.z_max[e.owner[edge[:30]]]
    assert same_bits(compiled.signed_distances(p, points), reference.signed_distances(p, points))
    held = compiled.CompiledPrisms.of(p)
    assert compiled.CompiledPrisms.of(held) is held and len(held) == len(p)
    assert same_bits(compiled.signed_distances(held, points), reference.signed_distances(p, points))
    got, expected = (
        compiled.nearest_surface_points(p, points),
        reference.nearest_surface_points(p, points),
    )
    assert same_bits(got[0], expected[0]) and same_bits(got[1], expected[1])
    for point in points[::10]:
        index = rng.permutation(len(p))[: rng.integers(1, len(p) + 1)]
        expected = reference.normals(p, point, index)
        assert same_bits(compiled.normals(p, point, index), expected)
        assert same_bits(compiled.normals(held, point, index), expected)


def test_empty_inputs():
    world = random_prism_world(np.random.default_rng(1), 3, 0.5)
    p, none = world.prisms, reference.Prisms.empty()
    points = np.zeros((4, 3))
    assert compiled.signed_distances(none, points).shape == (4, 0)
    assert compiled.nearest_surface_points(none, points)[0].shape == (4, 0, 3)
    assert compiled.signed_distances(p, np.zeros((0, 3))).shape == (0, 3)
    assert compiled.normals(p, points[0], np.zeros(0, dtype=int)).shape == (0, 3)
    got = compiled.pairs_hit(p, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int), 0.5)
    assert got.shape == (0,) and got.dtype == bool

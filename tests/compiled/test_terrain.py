"""The compiled terrain against the numpy engine, its specification: the same float64 bits for
the lowest heights, ground heights, distance bounds and normals, the same booleans for the
segment and point clearance tests, over many random DEMs (slopes up to 60°, cells of 1 to
90 m), segments crossing many cells, along grid lines and through nodes, vertical and
zero-length ones, outside the grid, and grazing the clearance (± 1e-6 and exactly)."""

from __future__ import annotations

import numpy as np
import pytest
from terrain_reference import random_segments, random_terrain

from uavplan.compiled import terrain as compiled
from uavplan.terrain import Terrain


def same_bits(x: np.ndarray, y: np.ndarray) -> bool:
    """Equal shapes and float64 bits (a NaN equals itself, 0.0 differs from −0.0)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    return x.shape == y.shape and np.array_equal(x.view(np.int64), y.view(np.int64))


def long_segments(rng, terrain: Terrain, count: int) -> tuple[np.ndarray, np.ndarray]:
    """(count, 3) starts and ends across much of the grid or beyond it, along grid lines,
    through nodes on the diagonal, vertical and zero-length."""
    ny, nx = terrain.heights.shape
    low = np.array([terrain.x0, terrain.y0])
    cell = np.array([terrain.dx, terrain.dy])
    span = cell * [nx - 1, ny - 1]
    a_xy = low + rng.uniform(-0.2, 1.2, (count, 2)) * span
    b_xy = low + rng.uniform(-0.2, 1.2, (count, 2)) * span
    quarter = count // 4
    # Along grid lines (x, then y, fixed on a node line).
    a_xy[:quarter, 0] = b_xy[:quarter, 0] = low[0] + rng.integers(0, nx, quarter) * cell[0]
    a_xy[quarter : 2 * quarter, 1] = b_xy[quarter : 2 * quarter, 1] = (
        low[1] + rng.integers(0, ny, quarter) * cell[1]
    )
    # Node to node on a diagonal: the x and y crossings tie.
    steps = rng.integers(1, min(nx, ny), quarter)
    start = rng.integers(0, 1 + min(nx, ny) - 1 - steps)[:, None]
    a_xy[2 * quarter : 3 * quarter] = low + start * cell
    b_xy[2 * quarter : 3 * quarter] = low + (start + steps[:, None]) * cell
    relief = float(np.ptp(terrain.heights)) + 1.0
    base = float(terrain.heights.mean()) + terrain.clearance
    a = np.column_stack([a_xy, base + rng.normal(0, 0.4 * relief, count)])
    b = np.column_stack([b_xy, base + rng.normal(0, 0.4 * relief, count)])
    b[-3:, :2] = a[-3:, :2]  # vertical
    b[-6:-3] = a[-6:-3]  # points
    return a, b


def cases(first_seed: int, count: int):
    for seed in range(first_seed, first_seed + count):
        rng = np.random.default_rng(seed)
        terrain = random_terrain(rng)
        a1, b1 = random_segments(rng, terrain, 100)
        a2, b2 = long_segments(rng, terrain, 60)
        yield rng, terrain, np.vstack([a1, a2]), np.vstack([b1, b2])


@pytest.mark.parametrize("block", range(4))
def test_lowest_heights_and_segment_verdicts_match_numpy(block):
    for rng, terrain, a, b in cases(24_300 + 40 * block, 40):
        lowest = terrain.lowest_heights(a, b)
        assert same_bits(compiled.lowest_heights(terrain, a, b), lowest)
        scale = float(rng.uniform(1.0, 5000.0))
        need = terrain.clearance - 1e-9 * scale
        # The same segments shifted to graze the clearance: exactly, and ± 1e-6.
        shift = (need - lowest) + rng.choice([-1e-6, 0.0, 1e-6], len(a))
        grazing_a, grazing_b = a.copy(), b.copy()
        grazing_a[:, 2] += shift
        grazing_b[:, 2] += shift
        for ends in ((a, b), (grazing_a, grazing_b), (b, a)):
            expected = terrain.segments_clear(*ends, scale)
            got = compiled.segments_clear(terrain, *ends, scale)
            assert got.dtype == bool
            assert np.array_equal(got, expected), np.flatnonzero(got != expected)[:5]
        assert 0 < expected.sum() < len(expected)


@pytest.mark.parametrize("block", range(2))
def test_point_heights_and_normals_have_numpy_bits(block):
    for rng, terrain, a, _ in cases(24_500 + 40 * block, 40):
        scale = float(rng.uniform(1.0, 5000.0))
        assert same_bits(compiled.ground(terrain, a[:, :2]), terrain.ground(a[:, :2]))
        assert same_bits(compiled.ground(terrain, a), terrain.ground(a))
        assert same_bits(compiled.height_above(terrain, a), terrain.height_above(a))
        assert same_bits(compiled.distance_bound(terrain, a), terrain.distance_bound(a))
        assert same_bits(compiled.vertical_clearance(terrain, a), terrain.vertical_clearance(a))
        assert np.array_equal(
            compiled.points_clear(terrain, a, scale), terrain.points_clear(a, scale)
        )
        for point in a[::7]:
            assert same_bits(compiled.normal(terrain, point), terrain.normal(point))


def test_empty_inputs():
    terrain = random_terrain(np.random.default_rng(5))
    none = np.zeros((0, 3))
    assert compiled.segments_clear(terrain, none, none, 10.0).shape == (0,)
    assert compiled.lowest_heights(terrain, none, none).shape == (0,)
    assert compiled.ground(terrain, np.zeros((0, 2))).shape == (0,)
    assert compiled.points_clear(terrain, none, 10.0).shape == (0,)


def test_a_compiled_terrain_answers_as_the_numpy_one():
    for rng, terrain, a, b in cases(24_600, 20):
        fast = compiled.CompiledTerrain.of(terrain)
        assert compiled.CompiledTerrain.of(fast) is fast
        scale = float(rng.uniform(1.0, 5000.0))
        assert np.array_equal(fast.segments_clear(a, b, scale), terrain.segments_clear(a, b, scale))
        assert np.array_equal(fast.points_clear(a, scale), terrain.points_clear(a, scale))
        assert same_bits(fast.lowest_heights(a, b), terrain.lowest_heights(a, b))
        assert same_bits(fast.distance_bound(a), terrain.distance_bound(a))
        assert same_bits(fast.ground(a[:, :2]), terrain.ground(a[:, :2]))
        assert same_bits(fast.normal(a[0]), terrain.normal(a[0]))
        low, high = np.minimum(a[0, :2], b[0, :2]), np.maximum(a[0, :2], b[0, :2])
        assert fast.ground_range(low, high) == terrain.ground_range(low, high)

"""Compiled terrain: ``uavplan.terrain.Terrain``'s exact clearance tests and per-point
heights as kernels, the same formulas in the same order of operations (the numpy module is the
specification; its docstring explains the bilinear surface and the grid walk).

A segment is walked cell by cell: its grid-line crossings in x and in y, each sequence already
in order along the segment, are merged (the sorted parameters numpy builds with a lexsort, zero
-length pieces included), and each piece's lowest height comes from the same closed form. The
block broad phase (``Terrain._block_highest``) and the cells' bilinear coefficients
(``Terrain._cells``) are the numpy engine's own cached arrays, so a compiled test adds no
per-world set-up.

``CompiledTerrain`` is a ``Terrain`` whose tests are these kernels: a compiled world's geometry
holds one in place of its terrain, and every caller runs compiled unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

from uavplan.compiled import jit
from uavplan.compiled.ufuncs import kernel_array
from uavplan.compiled.ufuncs import maximum as _max
from uavplan.compiled.ufuncs import minimum as _min
from uavplan.terrain import BLOCK, TOLERANCE, Terrain


@jit
def _crossing_range(start, step, nodes):
    """The first interior grid line a segment's coordinate crosses and how many it crosses
    (``uavplan.terrain._crossings``)."""
    end = start + step
    low = _max(math.floor(_min(start, end)) + 1.0, 1.0)
    high = _min(math.ceil(_max(start, end)) - 1.0, nodes - 2.0)
    count = int(_max(high - low + 1.0, 0.0))
    return low, (0 if step == 0 else count)


@jit
def _crossing(low, count, start, step, i):
    """The i-th crossing parameter in order along the segment (lines ascend with t when the
    step is positive, descend when it is negative), clamped to [0, 1]."""
    line = low + (i if step > 0 else count - 1 - i)
    return _min(_max((line - start) / step, 0.0), 1.0)


@jit
def _piece_lowest(cells, nx, ny, sx, sy, du, dv, az, dz, t0, t1):
    """The least height above the ground over the piece t0..t1 of one segment (grid start
    (sx, sy), grid step (du, dv), z = az + t dz): ``Terrain.lowest_heights``' closed form."""
    at_x, at_y = sx + t0 * du, sy + t0 * dv
    half = 0.5 * (t1 - t0)
    middle_x, middle_y = at_x + half * du, at_y + half * dv
    i = int(_min(_max(math.floor(middle_x), 0.0), nx - 2.0))
    j = int(_min(_max(math.floor(middle_y), 0.0), ny - 2.0))
    big_a, big_b, big_c, big_d = cells[j, i, 0], cells[j, i, 1], cells[j, i, 2], cells[j, i, 3]
    u, v = at_x - i, at_y - j
    c0 = az + t0 * dz - (big_a + big_b * u + (big_c + big_d * u) * v)
    c1 = dz - big_b * du - big_c * dv - big_d * (u * dv + v * du)
    c2 = -big_d * du * dv
    length = t1 - t0
    vertex = -c1 / (2.0 * c2) if c2 > 0 else 0.0
    vertex = _min(_max(vertex, 0.0), length)
    return _min(_min(c0, c0 + length * (c1 + length * c2)), c0 + vertex * (c1 + vertex * c2))


@jit
def _lowest(cells, x0, y0, dx, dy, a, b, k, stop_below):
    """Segment k's least height above the ground (``Terrain.lowest_heights`` for one row);
    or, once a piece is lower than ``stop_below``, that piece's (enough for a verdict)."""
    ny, nx = cells.shape[0] + 1, cells.shape[1] + 1
    scale_x, scale_y = 1.0 / dx, 1.0 / dy
    sx, sy = (a[k, 0] - x0) * scale_x, (a[k, 1] - y0) * scale_y
    du, dv = (b[k, 0] - a[k, 0]) * scale_x, (b[k, 1] - a[k, 1]) * scale_y
    az, dz = a[k, 2], b[k, 2] - a[k, 2]
    low_x, count_x = _crossing_range(sx, du, nx)
    low_y, count_y = _crossing_range(sy, dv, ny)
    # The pieces: consecutive parameters of {0, the crossings merged in order, 1}.
    ix = iy = 0
    tx = _crossing(low_x, count_x, sx, du, 0) if count_x else 2.0
    ty = _crossing(low_y, count_y, sy, dv, 0) if count_y else 2.0
    lowest = 0.0
    t0 = 0.0
    for piece_index in range(count_x + count_y + 1):
        if ix < count_x and (iy >= count_y or tx <= ty):
            t1 = tx
            ix += 1
            tx = _crossing(low_x, count_x, sx, du, ix) if ix < count_x else 2.0
        elif iy < count_y:
            t1 = ty
            iy += 1
            ty = _crossing(low_y, count_y, sy, dv, iy) if iy < count_y else 2.0
        else:
            t1 = 1.0
        piece = _piece_lowest(cells, nx, ny, sx, sy, du, dv, az, dz, t0, t1)
        if piece < stop_below:
            return piece
        lowest = piece if piece_index == 0 else _min(lowest, piece)
        t0 = t1
    return lowest


@jit
def lowest_heights_kernel(cells, x0, y0, dx, dy, a, b):
    """(K,) least height above the ground along each segment a[k]→b[k] ((K, 3) each)."""
    out = np.empty(a.shape[0])
    for k in range(a.shape[0]):
        out[k] = _lowest(cells, x0, y0, dx, dy, a, b, k, -np.inf)
    return out


@jit
def segments_clear_kernel(cells, blocks, highest, x0, y0, dx, dy, need, a, b):
    """(K,) does segment a[k]→b[k] keep ``need`` above the ground everywhere? The block broad
    phase (``Terrain._highest_under``) first, the exact walk for the rest."""
    out = np.empty(a.shape[0], dtype=np.bool_)
    by, bx = blocks.shape
    span_x, span_y = BLOCK * dx, BLOCK * dy
    for k in range(a.shape[0]):
        low_x = int(math.floor((_min(a[k, 0], b[k, 0]) - x0) / span_x))
        low_y = int(math.floor((_min(a[k, 1], b[k, 1]) - y0) / span_y))
        high_x = int(math.floor((_max(a[k, 0], b[k, 0]) - x0) / span_x))
        high_y = int(math.floor((_max(a[k, 1], b[k, 1]) - y0) / span_y))
        low_x, low_y = min(max(low_x, 0), bx - 1), min(max(low_y, 0), by - 1)
        high_x, high_y = min(max(high_x, 0), bx - 1), min(max(high_y, 0), by - 1)
        if high_x - low_x <= 1 and high_y - low_y <= 1:
            bound = _max(
                _max(blocks[low_y, low_x], blocks[low_y, high_x]),
                _max(blocks[high_y, low_x], blocks[high_y, high_x]),
            )
        else:
            bound = highest
        if _min(a[k, 2], b[k, 2]) >= bound + need:
            out[k] = True
        else:
            out[k] = _lowest(cells, x0, y0, dx, dy, a, b, k, need) >= need
    return out


@jit
def ground_at(heights, x0, y0, dx, dy, x, y):
    """The bilinear ground z under (x, y) (``Terrain.ground`` of one point)."""
    ny, nx = heights.shape
    gx = (x - x0) / dx
    gy = (y - y0) / dy
    i = int(min(max(math.floor(gx), 0.0), nx - 2.0))
    j = int(min(max(math.floor(gy), 0.0), ny - 2.0))
    u, v = gx - i, gy - j
    h00, h10 = heights[j, i], heights[j, i + 1]
    h01, h11 = heights[j + 1, i], heights[j + 1, i + 1]
    return (h00 * (1.0 - u) + h10 * u) * (1.0 - v) + (h01 * (1.0 - u) + h11 * u) * v


@jit
def ground_kernel(heights, x0, y0, dx, dy, points):
    """(N,) the bilinear ground z under each (N, 2 or 3) point (``Terrain.ground``)."""
    out = np.empty(points.shape[0])
    for n in range(points.shape[0]):
        out[n] = ground_at(heights, x0, y0, dx, dy, points[n, 0], points[n, 1])
    return out


@jit
def height_above_kernel(heights, x0, y0, dx, dy, points):
    """(N,) height of each (N, 3) point above the ground (``Terrain.height_above``)."""
    ground = ground_kernel(heights, x0, y0, dx, dy, points)
    for n in range(points.shape[0]):
        ground[n] = points[n, 2] - ground[n]
    return ground


@jit
def normal_kernel(heights, x0, y0, dx, dy, point):
    """(3,) the unit upward normal of the ground under the (3,) point (``Terrain.normal``)."""
    ny, nx = heights.shape
    gx = (point[0] - x0) / dx
    gy = (point[1] - y0) / dy
    i = int(min(max(math.floor(gx), 0.0), nx - 2.0))
    j = int(min(max(math.floor(gy), 0.0), ny - 2.0))
    u, v = gx - i, gy - j
    h00, h10 = heights[j, i], heights[j, i + 1]
    h01, h11 = heights[j + 1, i], heights[j + 1, i + 1]
    slope_x = ((h10 - h00) * (1.0 - v) + (h11 - h01) * v) / dx
    slope_y = ((h01 - h00) * (1.0 - u) + (h11 - h10) * u) / dy
    up = np.empty(3)
    up[0], up[1], up[2] = -slope_x, -slope_y, 1.0
    # np.linalg.norm of a 3-vector: sqrt((x0² + x1²) + x2²).
    norm = math.sqrt((up[0] * up[0] + up[1] * up[1]) + up[2] * up[2])
    for c in range(3):
        up[c] = up[c] / norm
    return up


def _rows(points: np.ndarray, width: int = 3) -> np.ndarray:
    return kernel_array(np.asarray(points, dtype=np.float64).reshape(-1, width))


@dataclass(frozen=True)
class _Arrays:
    """A terrain's kernel arguments: ``heights`` (NY, NX), ``cells`` (NY−1, NX−1, 4) the
    cells' bilinear coefficients, ``blocks`` (BY, BX) the blocks' highest nodes (float64,
    C-contiguous), the highest node and the grid's origin and spacing."""

    heights: np.ndarray
    cells: np.ndarray
    blocks: np.ndarray
    highest: float
    frame: tuple[float, float, float, float]  # x0, y0, dx, dy

    @staticmethod
    def of(terrain: Terrain) -> _Arrays:
        return _Arrays(
            heights=kernel_array(terrain.heights),
            cells=kernel_array(terrain._cells),
            blocks=kernel_array(terrain._block_highest),
            highest=terrain.highest,
            frame=(float(terrain.x0), float(terrain.y0), float(terrain.dx), float(terrain.dy)),
        )


def _arrays(terrain: Terrain) -> _Arrays:
    return terrain.kernel_arrays if isinstance(terrain, CompiledTerrain) else _Arrays.of(terrain)


def lowest_heights(terrain: Terrain, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K,) ``Terrain.lowest_heights``, bit for bit."""
    arrays = _arrays(terrain)
    return lowest_heights_kernel(arrays.cells, *arrays.frame, _rows(a), _rows(b))


def segments_clear(terrain: Terrain, a: np.ndarray, b: np.ndarray, scale: float) -> np.ndarray:
    """(K,) ``Terrain.segments_clear``: the same booleans on every input."""
    arrays = _arrays(terrain)
    need = terrain.clearance - TOLERANCE * scale
    return segments_clear_kernel(
        arrays.cells, arrays.blocks, arrays.highest, *arrays.frame, float(need), _rows(a), _rows(b)
    )


def ground(terrain: Terrain, xy: np.ndarray) -> np.ndarray:
    """(N,) ``Terrain.ground``, bit for bit."""
    arrays = _arrays(terrain)
    return ground_kernel(arrays.heights, *arrays.frame, _rows(xy, np.shape(xy)[-1]))


def height_above(terrain: Terrain, points: np.ndarray) -> np.ndarray:
    """(N,) ``Terrain.height_above``, bit for bit."""
    arrays = _arrays(terrain)
    return height_above_kernel(arrays.heights, *arrays.frame, _rows(points))


def points_clear(terrain: Terrain, points: np.ndarray, scale: float) -> np.ndarray:
    """(N,) ``Terrain.points_clear``: the same booleans."""
    return height_above(terrain, points) >= terrain.clearance - TOLERANCE * scale


def vertical_clearance(terrain: Terrain, points: np.ndarray) -> np.ndarray:
    """(N,) ``Terrain.vertical_clearance``, bit for bit."""
    return height_above(terrain, points) - terrain.clearance


def distance_bound(terrain: Terrain, points: np.ndarray) -> np.ndarray:
    """(N,) ``Terrain.distance_bound``, bit for bit."""
    return vertical_clearance(terrain, points) / math.sqrt(1.0 + terrain.steepest**2)


def normal(terrain: Terrain, point: np.ndarray) -> np.ndarray:
    """(3,) ``Terrain.normal``, bit for bit."""
    arrays = _arrays(terrain)
    p = kernel_array(np.asarray(point, dtype=np.float64).reshape(-1)[:3])
    return normal_kernel(arrays.heights, *arrays.frame, p)


@dataclass(frozen=True, eq=False)
class CompiledTerrain(Terrain):
    """A ``Terrain`` whose point and segment tests run the kernels above: the same values
    and verdicts, so a compiled world's geometry can hold it in place of the numpy one and
    every caller (the segment checker, ``geometry.points_free`` and ``ground_gap``, the
    potential field's ``normal``) runs compiled without knowing it."""

    @staticmethod
    def of(terrain: Terrain) -> CompiledTerrain:
        if isinstance(terrain, CompiledTerrain):
            return terrain
        return CompiledTerrain(**{f.name: getattr(terrain, f.name) for f in fields(Terrain)})

    @cached_property
    def kernel_arrays(self) -> _Arrays:
        return _Arrays.of(self)

    def ground(self, xy: np.ndarray) -> np.ndarray:
        return ground(self, xy)

    def height_above(self, points: np.ndarray) -> np.ndarray:
        return height_above(self, points)

    def normal(self, point: np.ndarray) -> np.ndarray:
        return normal(self, point)

    def segments_clear(self, a: np.ndarray, b: np.ndarray, scale: float) -> np.ndarray:
        return segments_clear(self, a, b, scale)

    def lowest_heights(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return lowest_heights(self, a, b)


def warm_up() -> None:
    """Compile (or load from the cache) this module's kernels on a small synthetic ground, so
    that a world's first ground test pays no compile inside a timed search
    (``uavplan.compiled.load`` calls it)."""
    from uavplan.world import world_from_data

    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [200, 200, 100]},
            "start": [10, 10, 50],
            "goal": [190, 190, 50],
            "terrain": {
                "synthetic": {
                    "cell": 25.0,
                    "ridges": [{"through": [100, 100], "angle_deg": 45, "height": 20, "width": 40}],
                }
            },
            "terrain_clearance": 5.0,
        },
        source="warm-up",
    )
    ground = CompiledTerrain.of(world.terrain)
    points = np.array([[10.0, 10.0, 50.0], [190.0, 190.0, 50.0]])
    ground.segments_clear(points[:1], points[1:], world.scale)
    ground.lowest_heights(points[:1], points[1:])
    ground.ground(points[:, :2])
    ground.height_above(points)
    ground.points_clear(points, world.scale)
    ground.vertical_clearance(points)
    ground.distance_bound(points)
    ground.normal(points[0])

"""An independent check of uavplan.terrain's segment test, and random DEMs to run it on.

Independent of the module under test in each part: the pieces come from every grid line of
the DEM (no walk), heights from scipy's RegularGridInterpolator (bilinear on a 2D grid), and
each piece's minimum from dense samples plus the vertex of the parabola through three of
them (exact: the height along a piece is a quadratic). Used by tests/test_terrain.py and
scripts/terrain_exactness.py. Also a synthetic ridge tile and a world on it, for the tests.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from uavplan.terrain import HGT_VOID, Terrain

DENSE = 65  # uniform samples per segment, besides the pieces' ends, middles and vertices


def random_terrain(rng: np.random.Generator) -> Terrain:
    """A random DEM: 3 to 24 nodes a side, cells of 1 to 90 m, edge slopes up to 60°.

    The heights sample a plane plus three random waves whose gradients add up to at most
    tan(slope), so no cell edge is steeper than that slope."""
    nx, ny = (int(n) for n in rng.integers(3, 25, size=2))
    dx, dy = (float(c) for c in np.exp(rng.uniform(np.log(1.0), np.log(90.0), size=2)))
    gradient = np.tan(np.radians(rng.uniform(0.0, 60.0)))
    x = dx * np.arange(nx)[None, :]
    y = dy * np.arange(ny)[:, None]
    share = rng.dirichlet(np.ones(4)) * gradient  # of the plane and of each wave
    angle = rng.uniform(0.0, 2.0 * np.pi)
    heights = share[0] * (np.cos(angle) * x + np.sin(angle) * y)
    for part in share[1:]:
        wavelength = rng.uniform(1.5, 10.0) * max(dx, dy)
        direction = rng.uniform(0.0, 2.0 * np.pi)
        k = 2.0 * np.pi / wavelength
        phase = k * (np.cos(direction) * x + np.sin(direction) * y)
        heights = heights + part / k * np.sin(phase + rng.uniform(0.0, 2.0 * np.pi))
    heights = heights + rng.uniform(-500.0, 1500.0)
    return Terrain(
        x0=float(rng.uniform(-1000, 1000)),
        y0=float(rng.uniform(-1000, 1000)),
        dx=dx,
        dy=dy,
        heights=heights,
        clearance=float(rng.uniform(0.0, 30.0)),
    )


def random_segments(
    rng: np.random.Generator, terrain: Terrain, count: int
) -> tuple[np.ndarray, np.ndarray]:
    """(count, 3) starts and ends over the grid, near the ground (some through it), a few
    vertical or a single point."""
    ny, nx = terrain.heights.shape
    span = np.array([(nx - 1) * terrain.dx, (ny - 1) * terrain.dy])
    low = np.array([terrain.x0, terrain.y0])
    ends = []
    for _ in range(2):
        xy = low + rng.uniform(0.0, 1.0, size=(count, 2)) * span
        # Snap some ends onto grid lines and nodes, where pieces degenerate.
        snap = rng.random(count) < 0.1
        cells = np.round((xy[snap] - low) / [terrain.dx, terrain.dy])
        xy[snap] = low + cells * [terrain.dx, terrain.dy]
        relief = float(np.ptp(terrain.heights)) + 1.0
        z = terrain.ground(xy) + terrain.clearance + rng.normal(0.0, 0.3 * relief, count)
        ends.append(np.column_stack([xy, z]))
    a, b = ends
    vertical = rng.random(count) < 0.03
    b[vertical, :2] = a[vertical, :2]
    point = rng.random(count) < 0.01
    b[point] = a[point]
    return a, b


def reference_lowest(terrain: Terrain, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K,) the least height above the ground along each segment, computed independently."""
    ny, nx = terrain.heights.shape
    xs = terrain.x0 + terrain.dx * np.arange(nx)
    ys = terrain.y0 + terrain.dy * np.arange(ny)
    surface = RegularGridInterpolator((ys, xs), terrain.heights, method="linear")
    d = b - a

    def height(t: np.ndarray) -> np.ndarray:
        points = a[:, None, :] + t[..., None] * d[:, None, :]
        yx = np.stack([points[..., 1], points[..., 0]], axis=-1)
        yx[..., 0] = np.clip(yx[..., 0], ys[0], ys[-1])
        yx[..., 1] = np.clip(yx[..., 1], xs[0], xs[-1])
        return points[..., 2] - surface(yx.reshape(-1, 2)).reshape(t.shape)

    with np.errstate(divide="ignore", invalid="ignore"):
        tx = (xs[None, :] - a[:, :1]) / d[:, :1]
        ty = (ys[None, :] - a[:, 1:2]) / d[:, 1:2]
    breaks = np.concatenate([np.zeros((len(a), 1)), np.ones((len(a), 1)), tx, ty], axis=1)
    breaks = np.where(np.isfinite(breaks) & (breaks >= 0) & (breaks <= 1), breaks, 1.0)
    breaks = np.sort(breaks, axis=1)
    t0, t1 = breaks[:, :-1], breaks[:, 1:]
    tm = 0.5 * (t0 + t1)
    h0, h1, hm = height(t0), height(t1), height(tm)
    # The parabola through (t0, h0), (tm, hm), (t1, h1): its vertex where it opens upward.
    half = 0.5 * (t1 - t0)
    curvature = h0 - 2.0 * hm + h1
    with np.errstate(divide="ignore", invalid="ignore"):
        offset = np.where(curvature > 0, half * (h0 - h1) / (2.0 * curvature), 0.0)
    vertex = np.clip(tm + np.nan_to_num(offset), t0, t1)
    dense = np.broadcast_to(np.linspace(0.0, 1.0, DENSE), (len(a), DENSE))
    candidates = [h0.min(1), h1.min(1), hm.min(1), height(vertex).min(1), height(dense).min(1)]
    return np.min(candidates, axis=0)


def world_scale(terrain: Terrain) -> float:
    """The length the tolerance band is a multiple of: the grid's diagonal or its relief."""
    ny, nx = terrain.heights.shape
    diagonal = float(np.hypot((nx - 1) * terrain.dx, (ny - 1) * terrain.dy))
    return max(diagonal, float(np.ptp(terrain.heights)), float(np.abs(terrain.heights).max()))


# ----------------------------------------------------------------------------------------------
# A world on a synthetic ridge


RIDGE_WORLD = """\
origin: {lat: 36.5, lon: -84.2, alt_amsl: 300.0}
terrain: {file: N36W085.hgt}
terrain_clearance: 20.0
bounds: {min: [0, 0, -100], max: [2000, 1000, 500]}
start: [100, 500, 0]
goal: [1900, 500, 0]
start_agl: 30
goal_agl: 30
obstacles:
  - sphere: {center: [1000, 200, 250], radius: 60}
"""


def write_ridge_tile(path: Path, voids: tuple[slice, slice] | None = None) -> Path:
    """A 3″ tile with a north-south ridge 250 m high (crest at 84.19W, ~900 m east of
    84.2W) on a wavy plain at 300 m."""
    index = np.arange(1201)
    lon = -85.0 + index / 1200.0
    lat = 37.0 - index / 1200.0
    heights = 300.0 + 250.0 * np.exp(-(((lon[None, :] + 84.19) / 0.004) ** 2))
    heights = heights + 50.0 * np.sin((lat[:, None] - 36.5) * 300.0)
    heights = np.round(heights).astype(">i2")
    if voids is not None:
        heights[voids] = HGT_VOID
    heights.tofile(path)
    return path

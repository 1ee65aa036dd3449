"""Compiled prisms: the exact distances, nearest points, normals and segment test of
``uavplan.prisms``, one loop over the edges of each (point or segment, prism) instead of numpy
calls over (rows, edges) arrays; the same formulas in the same order of operations, so the same
float64 bits and the same booleans (the numpy module is the specification; its docstring
explains the formulas).

The kernels take the flattened edge arrays ``Prisms.edges`` already holds (a kernel cannot
take the dataclass): ``start`` (E, 2), ``step`` (E, 2), ``inv_length2`` (E,), ``slope`` (E,),
each prism's ``first`` edge and edge ``count`` (P,) int64, and ``z_min``, ``z_max`` (P,). The
wrappers convert every argument to float64 (int64 for indices) C-contiguous arrays, so each
kernel has one signature and compiles once; ``CompiledPrisms`` holds a world's converted edge
arrays, for callers that test the same prisms many times.

``_max`` and ``_min`` are numpy's ``maximum`` and ``minimum`` (``uavplan.compiled.ufuncs``), so
that even the sign of a zero matches. numpy's three-term ``einsum`` adds (x0·y0 + x2·y2) + x1·y1;
``_dot`` adds in that order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavplan.compiled import jit
from uavplan.compiled.ufuncs import kernel_array
from uavplan.compiled.ufuncs import maximum as _max
from uavplan.compiled.ufuncs import minimum as _min
from uavplan.prisms import Prisms

# An edge is left out of the segment test when its box is farther from the segment's box than
# δ + _SKIP_SLACK × (1 + the largest coordinate): far more than the rounding of a computed gap
# (a few units in the last place of the coordinates), so leaving it out changes no verdict.
_SKIP_SLACK = 1e-9


@jit
def _dot(x0, x1, x2, y0, y1, y2):
    """numpy's ``einsum("rj,rj->r")`` of one 3-vector row: (x0 y0 + x2 y2) + x1 y1."""
    return (x0 * y0 + x2 * y2) + x1 * y1


@jit
def _edge_term(px, py, start, step, inv_length2, slope, k):
    """``uavplan.prisms._edge_terms`` for one point and edge k: squared distance, the edge
    parameter of the nearest point, and whether the +x ray crosses the edge."""
    sx, sy = start[k, 0], start[k, 1]
    ux, uy = step[k, 0], step[k, 1]
    wx, wy = px - sx, py - sy
    t = _min(_max((wx * ux + wy * uy) * inv_length2[k], 0.0), 1.0)
    gx, gy = wx - t * ux, wy - t * uy
    crosses = ((sy > py) != (sy + uy > py)) & (px < sx + (py - sy) * slope[k])
    return gx * gx + gy * gy, t, crosses


@jit
def _horizontal(px, py, j, start, step, inv_length2, slope, first, count):
    """Prism j's signed horizontal distance at (px, py) (negative inside the footprint), its
    nearest edge (the first whose squared distance is the least) and that edge's parameter."""
    least = np.inf
    best = first[j]
    best_t = 0.0
    inside = False
    for k in range(first[j], first[j] + count[j]):
        d2, t, crosses = _edge_term(px, py, start, step, inv_length2, slope, k)
        if d2 < least:
            least, best, best_t = d2, k, t
        inside ^= crosses
    horizontal = math.sqrt(least)
    return (-horizontal if inside else horizontal), best, best_t


@jit
def _footprint(px, py, j, start, step, inv_length2, slope, first, count):
    """The least squared distance from (px, py) to prism j's edges, and whether the point is
    inside the footprint (odd crossings); no branch in the loop."""
    least = np.inf
    inside = False
    for k in range(first[j], first[j] + count[j]):
        d2, _, crosses = _edge_term(px, py, start, step, inv_length2, slope, k)
        least = _min(least, d2)
        inside ^= crosses
    return least, inside


@jit
def _horizontal_distance(px, py, j, start, step, inv_length2, slope, first, count):
    """Prism j's signed horizontal distance at (px, py) (``_horizontal`` without the nearest
    edge, for the distances alone)."""
    least, inside = _footprint(px, py, j, start, step, inv_length2, slope, first, count)
    horizontal = math.sqrt(least)
    return -horizontal if inside else horizontal


@jit
def _capped(radial, vertical):
    """``uavplan.prisms._capped``: the signed distance of a product shape."""
    r, v = _max(radial, 0.0), _max(vertical, 0.0)
    return math.sqrt(r * r + v * v) + _min(_max(radial, vertical), 0.0)


@jit
def _vertical(z, z0, z1):
    """|z − z_mid| − half height, as ``uavplan.prisms`` forms it."""
    return abs(z - 0.5 * (z0 + z1)) - 0.5 * (z1 - z0)


@jit
def signed_distances_kernel(start, step, inv_length2, slope, first, count, z_min, z_max, points):
    """(N, P) signed distances of the (N, 3) points to the P prisms."""
    out = np.empty((points.shape[0], first.shape[0]))
    for n in range(points.shape[0]):
        px, py, pz = points[n, 0], points[n, 1], points[n, 2]
        for j in range(first.shape[0]):
            horizontal = _horizontal_distance(
                px, py, j, start, step, inv_length2, slope, first, count
            )
            out[n, j] = _capped(horizontal, _vertical(pz, z_min[j], z_max[j]))
    return out


@jit
def _nearest_point(px, py, pz, j, start, step, inv_length2, slope, first, count, z_min, z_max):
    """Prism j's nearest surface point (x, y, z) to (px, py, pz) and the signed distance
    (``uavplan.prisms._nearest`` for one pair)."""
    horizontal, best, t = _horizontal(px, py, j, start, step, inv_length2, slope, first, count)
    z0, z1 = z_min[j], z_max[j]
    distance = _capped(horizontal, _vertical(pz, z0, z1))
    wall_x = start[best, 0] + t * step[best, 0]
    wall_y = start[best, 1] + t * step[best, 1]
    if distance < 0:  # inside: the nearest of the walls, the floor and the roof
        to_wall, to_floor, to_roof = -horizontal, pz - z0, z1 - pz
        if to_wall <= to_floor and to_wall <= to_roof:
            return wall_x, wall_y, pz, distance
        return px, py, (z0 if to_floor < to_roof else z1), distance
    # Outside: the projection onto the solid (the footprint, then the z range).
    z = _min(_max(pz, z0), z1)
    if horizontal <= 0:
        return px, py, z, distance
    return wall_x, wall_y, z, distance


@jit
def nearest_kernel(start, step, inv_length2, slope, first, count, z_min, z_max, points):
    """(N, P, 3) nearest surface points and (N, P) signed distances."""
    n_points, n_prisms = points.shape[0], first.shape[0]
    nearest = np.empty((n_points, n_prisms, 3))
    distance = np.empty((n_points, n_prisms))
    for n in range(n_points):
        px, py, pz = points[n, 0], points[n, 1], points[n, 2]
        for j in range(n_prisms):
            x, y, z, sd = _nearest_point(
                px, py, pz, j, start, step, inv_length2, slope, first, count, z_min, z_max
            )
            nearest[n, j, 0], nearest[n, j, 1], nearest[n, j, 2] = x, y, z
            distance[n, j] = sd
    return nearest, distance


@jit
def normals_kernel(start, step, inv_length2, slope, first, count, z_min, z_max, point, index):
    """(K, 3) outward unit normals at the nearest surface points of prisms ``index`` (K,) to
    the (3,) point: (point − nearest) / sd, +z where sd is 0."""
    out = np.empty((index.shape[0], 3))
    px, py, pz = point[0], point[1], point[2]
    for q in range(index.shape[0]):
        x, y, z, sd = _nearest_point(
            px, py, pz, index[q], start, step, inv_length2, slope, first, count, z_min, z_max
        )
        if sd != 0:
            out[q, 0], out[q, 1], out[q, 2] = (px - x) / sd, (py - y) / sd, (pz - z) / sd
        else:
            out[q, 0], out[q, 1], out[q, 2] = 0.0, 0.0, 1.0
    return out


@jit
def _segments_gap2(p0, p1, p2, e0, e1, e2, q0, q1, q2, f0, f1, f2):
    """``uavplan.prisms._segments_gap2`` for one pair: the squared distance between segments
    p + s e and q + t f (s, t in [0, 1])."""
    r0, r1, r2 = p0 - q0, p1 - q1, p2 - q2
    a = _dot(e0, e1, e2, e0, e1, e2)
    e = _dot(f0, f1, f2, f0, f1, f2)
    f = _dot(f0, f1, f2, r0, r1, r2)
    c = _dot(e0, e1, e2, r0, r1, r2)
    b = _dot(e0, e1, e2, f0, f1, f2)
    denom = a * e - b * b
    safe_a = a if a > 0 else 1.0
    safe_e = e if e > 0 else 1.0
    s = (b * f - c * e) / denom if denom > 0 else 0.0
    s = _min(_max(s, 0.0), 1.0) if a > 0 else 0.0
    t = (b * s + f) / safe_e if e > 0 else 0.0
    # t outside [0, 1]: clamp it and take the best s for that t.
    low, high = t < 0, t > 1
    t = _min(_max(t, 0.0), 1.0)
    if low:
        s = -c / safe_a
    elif high:
        s = (b - c) / safe_a
    s = _min(_max(s, 0.0), 1.0) if a > 0 else 0.0
    g0 = r0 + s * e0 - t * f0
    g1 = r1 + s * e1 - t * f1
    g2 = r2 + s * e2 - t * f2
    return _dot(g0, g1, g2, g0, g1, g2)


@jit
def _strictly_inside(x, y, j, start, step, inv_length2, slope, first, count):
    """Is (x, y) strictly inside prism j's footprint (odd crossings, off every edge)?"""
    least, inside = _footprint(x, y, j, start, step, inv_length2, slope, first, count)
    return inside and least > 0


@jit
def _enters_open(ax, ay, cx, cy, j, start, step, inv_length2, slope, first, count, buffer):
    """Without a margin: does the slab part (ax, ay) + u (cx, cy), u in [0, 1], have a piece
    between consecutive boundary hits whose midpoint is strictly inside prism j's footprint?
    ``buffer``: scratch of at least count[j] + 2 floats."""
    # The hits' parameters, kept sorted by insertion (a handful: no sort routine to compile).
    buffer[0], buffer[1] = 0.0, 1.0
    hits = 2
    for k in range(first[j], first[j] + count[j]):
        sx, sy = start[k, 0], start[k, 1]
        ux, uy = step[k, 0], step[k, 1]
        px, py = ax - sx, ay - sy
        denom = cx * uy - cy * ux
        if denom != 0:
            u = (py * ux - px * uy) / denom
            v = (py * cx - px * cy) / denom
            if u >= 0 and u <= 1 and v >= 0 and v <= 1:
                at = hits
                while at > 0 and buffer[at - 1] > u:
                    buffer[at] = buffer[at - 1]
                    at -= 1
                buffer[at] = u
                hits += 1
    for i in range(hits - 1):
        u0, u1 = buffer[i], buffer[i + 1]
        if u1 > u0:
            half = 0.5 * (u0 + u1)
            if _strictly_inside(
                ax + half * cx, ay + half * cy, j, start, step, inv_length2, slope, first, count
            ):
                return True
    return False


@jit
def pairs_hit_kernel(start, step, inv_length2, slope, first, count, z_min, z_max, a, d, m, delta):
    """(Q,) does segment a[q] + t d[q] come closer than ``delta`` to prism m[q] (enter the
    open prism when δ ≤ 0)? ``uavplan.prisms.pairs_hit``'s terms, each pair stopping at its
    first term that decides it."""
    out = np.zeros(m.shape[0], dtype=np.bool_)
    longest = 0  # the most edges among the pairs' prisms: the no-margin test's scratch
    for q in range(m.shape[0]):
        longest = max(longest, count[m[q]])
    buffer = np.empty(longest + 2)
    delta2 = delta * delta
    for q in range(m.shape[0]):
        j = m[q]
        z0, z1 = z_min[j], z_max[j]
        az, dz = a[q, 2], d[q, 2]
        # The part of the segment within the slab: closed with a margin, open without.
        moving = dz != 0
        safe_dz = dz if moving else 1.0
        s0, s1 = (z0 - az) / safe_dz, (z1 - az) / safe_dz
        lo = _max(_min(s0, s1), 0.0) if moving else 0.0
        hi = _min(_max(s0, s1), 1.0) if moving else 1.0
        if delta > 0:
            within = (lo <= hi) if moving else (az >= z0 and az <= z1)
        else:
            within = (lo < hi) if moving else (az > z0 and az < z1)
        start_x = a[q, 0] + lo * d[q, 0]
        start_y = a[q, 1] + lo * d[q, 1]
        chord_x = (hi - lo) * d[q, 0]
        chord_y = (hi - lo) * d[q, 1]
        if delta <= 0:
            out[q] = within and _enters_open(
                start_x, start_y, chord_x, chord_y, j, start, step, inv_length2, slope,
                first, count, buffer,
            )  # fmt: skip
            continue
        # Meeting the solid: a proper crossing of a wall, or the midpoint inside.
        if within:
            mid_x, mid_y = start_x + 0.5 * chord_x, start_y + 0.5 * chord_y
            proper = False
            crossings = False
            for k in range(first[j], first[j] + count[j]):
                sx, sy = start[k, 0], start[k, 1]
                ux, uy = step[k, 0], step[k, 1]
                px, py = start_x - sx, start_y - sy
                o1 = ux * py - uy * px
                o2 = ux * (py + chord_y) - uy * (px + chord_x)
                o3 = chord_x * -py - chord_y * -px
                o4 = chord_x * (uy - py) - chord_y * (ux - px)
                if o1 * o2 < 0 and o3 * o4 < 0:
                    proper = True
                    break
                _, _, crosses = _edge_term(mid_x, mid_y, start, step, inv_length2, slope, k)
                crossings ^= crosses
            if proper or crossings:
                out[q] = True
                continue
        # Ends within δ (their exact distances).
        hit = False
        for end in range(2):
            ex, ey, ez = a[q, 0], a[q, 1], a[q, 2]
            if end == 1:
                ex, ey, ez = ex + d[q, 0], ey + d[q, 1], ez + d[q, 2]
            horizontal = _horizontal_distance(
                ex, ey, j, start, step, inv_length2, slope, first, count
            )
            if _capped(horizontal, _vertical(ez, z0, z1)) < delta:
                hit = True
                break
        if hit:
            out[q] = True
            continue
        # An edge within δ: the vertical edges, the floor's and the roof's. An edge whose
        # box is farther than δ + slack from the segment's box is skipped: its exact gap is
        # larger, by far more than the rounding of its computed one, so it cannot decide.
        ax, ay = a[q, 0], a[q, 1]
        dx, dy = d[q, 0], d[q, 1]
        rise = z1 - z0
        roof_z = z0 + rise
        low_x, high_x = min(ax, ax + dx), max(ax, ax + dx)
        low_y, high_y = min(ay, ay + dy), max(ay, ay + dy)
        low_z, high_z = min(az, az + dz), max(az, az + dz)
        size = max(max(abs(low_x), abs(high_x)), max(abs(low_y), abs(high_y)))
        size = max(size, max(max(abs(low_z), abs(high_z)), max(abs(z0), abs(z1))))
        reach = delta + _SKIP_SLACK * (1.0 + size)
        # The z gap is the same for every edge of the prism.
        gap_z = max(max(z0 - high_z, low_z - max(z1, roof_z)), 0.0)
        for k in range(first[j], first[j] + count[j]):
            sx, sy = start[k, 0], start[k, 1]
            ux, uy = step[k, 0], step[k, 1]
            gap_x = max(max(min(sx, sx + ux) - high_x, low_x - max(sx, sx + ux)), 0.0)
            gap_y = max(max(min(sy, sy + uy) - high_y, low_y - max(sy, sy + uy)), 0.0)
            if gap_x * gap_x + gap_y * gap_y + gap_z * gap_z > reach * reach:
                continue
            gap2 = _min(
                _min(
                    _segments_gap2(ax, ay, az, dx, dy, dz, sx, sy, z0, 0.0, 0.0, rise),
                    _segments_gap2(ax, ay, az, dx, dy, dz, sx, sy, z0, ux, uy, 0.0),
                ),
                _segments_gap2(ax, ay, az, dx, dy, dz, sx + 0.0, sy + 0.0, roof_z, ux, uy, 0.0),
            )
            if gap2 < delta2:
                hit = True
                break
        out[q] = hit
    return out


def edge_arrays(prisms: Prisms) -> tuple[np.ndarray, ...]:
    """The kernels' first eight arguments for ``prisms``: start (E, 2), step (E, 2),
    inv_length2 (E,), slope (E,), first (P,), count (P,), z_min (P,), z_max (P,)."""
    e = prisms.edges
    return (
        *(kernel_array(x) for x in (e.start, e.step, e.inv_length2, e.slope)),
        kernel_array(e.first, np.int64),
        kernel_array(e.count, np.int64),
        kernel_array(prisms.z_min),
        kernel_array(prisms.z_max),
    )


@dataclass(frozen=True, eq=False)
class CompiledPrisms:
    """``prisms`` with their kernel arguments (``edge_arrays``) built once: what a compiled
    checker or point field holds, so that a call costs the kernel and not the conversions.
    Every function below takes it in place of the ``Prisms``."""

    prisms: Prisms
    arrays: tuple[np.ndarray, ...]

    @staticmethod
    def of(prisms: Prisms | CompiledPrisms) -> CompiledPrisms:
        if isinstance(prisms, CompiledPrisms):
            return prisms
        return CompiledPrisms(prisms, edge_arrays(prisms))

    def __len__(self) -> int:
        return len(self.prisms)


Shapes = Prisms | CompiledPrisms  # what the functions below take


def _arrays(prisms: Shapes) -> tuple[np.ndarray, ...]:
    return prisms.arrays if isinstance(prisms, CompiledPrisms) else edge_arrays(prisms)


def _points(points: np.ndarray) -> np.ndarray:
    return kernel_array(np.asarray(points, dtype=np.float64).reshape(-1, 3))


def signed_distances(prisms: Shapes, points: np.ndarray) -> np.ndarray:
    """(N, P) ``uavplan.prisms.signed_distances``, bit for bit."""
    p = _points(points)
    if len(prisms) == 0:
        return np.zeros((len(p), 0))
    return signed_distances_kernel(*_arrays(prisms), p)


def nearest_surface_points(prisms: Shapes, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, P, 3) and (N, P): ``uavplan.prisms.nearest_surface_points``, bit for bit."""
    p = _points(points)
    if len(prisms) == 0:
        return np.zeros((len(p), 0, 3)), np.zeros((len(p), 0))
    return nearest_kernel(*_arrays(prisms), p)


def normals(prisms: Shapes, point: np.ndarray, index: np.ndarray) -> np.ndarray:
    """(K, 3) ``uavplan.prisms.normals``, bit for bit."""
    index = kernel_array(np.asarray(index, dtype=np.int64).reshape(-1), np.int64)
    if len(index) == 0:
        return np.zeros((0, 3))
    p = kernel_array(np.asarray(point, dtype=np.float64).reshape(3))
    return normals_kernel(*_arrays(prisms), p, index)


def pairs_hit(prisms: Shapes, a: np.ndarray, d: np.ndarray, j: np.ndarray, delta: float):
    """(Q,) ``uavplan.prisms.pairs_hit``: the same booleans on every input."""
    j = kernel_array(np.asarray(j, dtype=np.int64).reshape(-1), np.int64)
    if len(j) == 0:
        return np.zeros(0, dtype=bool)
    return pairs_hit_kernel(*_arrays(prisms), _points(a), _points(d), j, float(delta))


def warm_up() -> None:
    """Compile (or load from the cache) this module's kernels on one small prism, so that a
    world's first prism test pays no compile inside a timed search (``uavplan.compiled.load``
    calls it)."""
    square = np.array([[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]])
    held = CompiledPrisms.of(Prisms((square,), ((),), np.zeros(1), np.full(1, 5.0)))
    points = np.array([[1.0, 1.0, 1.0], [9.0, 9.0, 9.0]])
    index = np.zeros(1, dtype=np.int64)
    signed_distances(held, points)
    nearest_surface_points(held, points)
    normals(held, points[0], index)
    for delta in (0.5, 0.0):  # with a margin, and "enters the open prism"
        pairs_hit(held, points[:1], points[1:] - points[:1], index, delta)

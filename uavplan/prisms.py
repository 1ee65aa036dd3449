"""Vertical prisms (a polygon footprint, possibly with holes, between z_min and z_max): the
value, and its exact distances and segment test, vectorised over every edge of every prism.

Every ring edge of every prism is flattened into arrays with an owner index (prisms in order,
each prism's edges contiguous), so a query is a handful of numpy calls over (points, edges)
or (pairs, edges) rows, reduced per prism with ``reduceat``: no loop over prisms or edges.

Point distances. With d_xy the distance from (x, y) to the footprint's boundary, signed
(negative inside the footprint, by the crossing number, which handles holes), and
q_z = |z − z_mid| − half height, the signed distance is that of a product shape:
|max((d_xy, q_z), 0)| + min(max(d_xy, q_z), 0). Outside, d² = d_xy² + d(z, [z_min, z_max])².

Segments. The segment's distance to the solid prism is the least of: its ends' distances, its
distances to the prism's edge segments (vertical edges at the vertices, floor and roof edges),
and 0 when it meets the solid (the closest pair lies on an edge, or at an end of the segment,
or the segment runs parallel to a face, where an edge or an end ties). Meeting the solid:
the part of the segment within the z slab crosses a wall properly, or its midpoint lies inside
the footprint (without a proper crossing the part is inside or outside throughout, except where
it touches an edge, which an edge distance of 0 or an end catches). With inflation δ > 0 the
segment collides when that distance is < δ: the inflated prism is the Minkowski sum with a
ball (offset walls, cylinders at vertical edges and along roof and floor edges, spheres at the
corners). With δ ≤ 0 (no margin: the tolerance only), it collides when it enters the open
prism: the open slab part is cut where it meets or touches a wall (vertices included), and
it enters iff the midpoint of one of its pieces lies strictly inside the footprint.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True, eq=False)
class Prisms:
    """Vertical prisms. ``shells``: per prism an (n, 2) ring (x, y), either winding, not closed
    (the first vertex is not repeated); ``holes``: per prism a tuple of such rings;
    ``z_min``, ``z_max``: (P,)."""

    shells: tuple[np.ndarray, ...]
    holes: tuple[tuple[np.ndarray, ...], ...]
    z_min: np.ndarray
    z_max: np.ndarray

    @staticmethod
    def empty() -> Prisms:
        return Prisms((), (), np.zeros(0), np.zeros(0))

    def __len__(self) -> int:
        return len(self.shells)

    @cached_property
    def edges(self) -> PrismEdges:
        return PrismEdges.of(self)

    @cached_property
    def xy_low(self) -> np.ndarray:
        """(P, 2) the footprints' lower corners (the shells hold every hole)."""
        return np.array([shell.min(axis=0) for shell in self.shells]).reshape(-1, 2)

    @cached_property
    def xy_high(self) -> np.ndarray:
        """(P, 2) the footprints' upper corners."""
        return np.array([shell.max(axis=0) for shell in self.shells]).reshape(-1, 2)


@dataclass(frozen=True, eq=False)
class PrismEdges:
    """Every ring edge of every prism: ``start`` (E, 2), ``step`` = end − start (E, 2),
    ``inv_length2`` (E,) 1 / |step|², ``slope`` (E,) dx/dy (0 for horizontal edges, which the
    crossing number never uses), ``owner`` (E,) ascending; ``first`` (P,) each prism's first
    edge, ``count`` (P,) its edges (≥ 3)."""

    start: np.ndarray
    step: np.ndarray
    inv_length2: np.ndarray
    slope: np.ndarray
    owner: np.ndarray
    first: np.ndarray
    count: np.ndarray

    @staticmethod
    def of(prisms: Prisms) -> PrismEdges:
        starts, ends, counts = [], [], []
        for shell, holes in zip(prisms.shells, prisms.holes, strict=True):
            rings = (shell, *holes)
            starts.extend(rings)
            ends.extend(np.roll(ring, -1, axis=0) for ring in rings)
            counts.append(sum(len(ring) for ring in rings))
        count = np.array(counts, dtype=np.int64)
        start = np.concatenate(starts).reshape(-1, 2) if starts else np.zeros((0, 2))
        step = (np.concatenate(ends).reshape(-1, 2) if ends else np.zeros((0, 2))) - start
        dy = step[:, 1]
        return PrismEdges(
            start=start,
            step=step,
            inv_length2=1.0 / np.einsum("ej,ej->e", step, step),
            slope=np.divide(step[:, 0], dy, out=np.zeros(len(dy)), where=dy != 0),
            owner=np.repeat(np.arange(len(count)), count),
            first=np.cumsum(count) - count,
            count=count,
        )


def _edge_terms(
    px: np.ndarray, py: np.ndarray, e: PrismEdges, index=slice(None)
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For points (px, py) against edges ``e`` (``index`` picks them; broadcast shapes):
    squared distance to the edge, the edge parameter of the nearest point, and whether a ray
    from the point toward +x crosses the edge (half-open in y: each crossing counted once)."""
    sx, sy = e.start[index, 0], e.start[index, 1]
    ux, uy = e.step[index, 0], e.step[index, 1]
    wx, wy = px - sx, py - sy
    t = np.minimum(np.maximum((wx * ux + wy * uy) * e.inv_length2[index], 0.0), 1.0)
    gx, gy = wx - t * ux, wy - t * uy
    crosses = ((sy > py) != (sy + uy > py)) & (px < sx + (py - sy) * e.slope[index])
    return gx * gx + gy * gy, t, crosses


def _capped(radial: np.ndarray, vertical: np.ndarray) -> np.ndarray:
    """Signed distance of a product shape from its horizontal and vertical excesses."""
    r, v = np.maximum(radial, 0.0), np.maximum(vertical, 0.0)
    return np.sqrt(r * r + v * v) + np.minimum(np.maximum(radial, vertical), 0.0)


def signed_distances(prisms: Prisms, points: np.ndarray) -> np.ndarray:
    """(N, P) exact signed distance from each (N, 3) point to each prism's surface."""
    return _point_terms(prisms, np.asarray(points, dtype=float).reshape(-1, 3))[0]


def _point_terms(prisms: Prisms, p: np.ndarray):
    """Signed distances (N, P) and what the nearest points need: the per-(point, edge) squared
    distances and parameters (N, E), the signed horizontal distances (N, P)."""
    e = prisms.edges
    if len(prisms) == 0:
        empty = np.zeros((len(p), 0))
        return empty, empty, empty, empty
    d2, t, crosses = _edge_terms(p[:, :1], p[:, 1:2], e)
    inside = np.logical_xor.reduceat(crosses, e.first, axis=1)
    horizontal = np.sqrt(np.minimum.reduceat(d2, e.first, axis=1))
    horizontal = np.where(inside, -horizontal, horizontal)
    mid, half = 0.5 * (prisms.z_min + prisms.z_max), 0.5 * (prisms.z_max - prisms.z_min)
    vertical = np.abs(p[:, 2:3] - mid) - half
    return _capped(horizontal, vertical), d2, t, horizontal


def nearest_surface_points(prisms: Prisms, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, P, 3) nearest point on each prism's surface and (N, P) signed distances, inside
    and out (inside: the nearest of the walls, the floor and the roof)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    distance, d2, t, horizontal = _point_terms(prisms, p)
    if len(prisms) == 0:
        return np.zeros((len(p), 0, 3)), distance
    e = prisms.edges
    # Each prism's nearest edge: the first whose distance is the prism's least.
    least = np.repeat(np.minimum.reduceat(d2, e.first, axis=1), e.count, axis=1)
    column = np.where(d2 == least, np.arange(d2.shape[1]), d2.shape[1])
    best = np.minimum.reduceat(column, e.first, axis=1)  # (N, P)
    tb = np.take_along_axis(t, best, axis=1)
    wall_xy = e.start[best] + tb[..., None] * e.step[best]  # (N, P, 2)
    xy = np.broadcast_to(p[:, None, :2], wall_xy.shape)
    z = np.broadcast_to(p[:, None, 2], distance.shape)
    z_min, z_max = prisms.z_min, prisms.z_max
    # Outside: the projection onto the solid (the footprint, then the z range).
    xy_out = np.where((horizontal <= 0)[..., None], xy, wall_xy)
    z_out = np.minimum(np.maximum(z, z_min), z_max)
    # Inside: the nearest of the walls, the floor and the roof.
    to_wall, to_floor, to_roof = -horizontal, z - z_min, z_max - z
    wall_wins = (to_wall <= to_floor) & (to_wall <= to_roof)
    xy_in = np.where(wall_wins[..., None], wall_xy, xy)
    z_in = np.where(wall_wins, z, np.where(to_floor < to_roof, z_min, z_max))
    inside = distance < 0
    nearest_xy = np.where(inside[..., None], xy_in, xy_out)
    nearest_z = np.where(inside, z_in, z_out)
    return np.concatenate([nearest_xy, nearest_z[..., None]], axis=-1), distance


_UP = np.array([0.0, 0.0, 1.0])


def normals(prisms: Prisms, point: np.ndarray, index: np.ndarray) -> np.ndarray:
    """(K, 3) outward unit normal at the nearest surface point of prisms ``index`` (K,) to one
    (3,) point: (point − nearest) / sd, the signed distance's gradient; +z where sd is 0."""
    nearest, distance = nearest_surface_points(prisms, point)
    nearest, distance = nearest[0, index], distance[0, index]
    offset = np.asarray(point, dtype=float) - nearest
    safe = np.where(distance != 0, distance, 1.0)[:, None]
    return np.where((distance != 0)[:, None], offset / safe, _UP)


def _segments_gap2(p1, d1, p2, d2) -> np.ndarray:
    """(R,) squared distance between segments p1 + s d1 and p2 + t d2 (s, t in [0, 1]; (R, 3)
    each): the convex quadratic's exact minimiser (Ericson, Real-Time Collision Detection
    5.1.9), degenerate segments included; the gap is measured between the two points."""
    r = p1 - p2
    a = np.einsum("rj,rj->r", d1, d1)
    e = np.einsum("rj,rj->r", d2, d2)
    f = np.einsum("rj,rj->r", d2, r)
    c = np.einsum("rj,rj->r", d1, r)
    b = np.einsum("rj,rj->r", d1, d2)
    denom = a * e - b * b
    safe_a = np.where(a > 0, a, 1.0)
    safe_e = np.where(e > 0, e, 1.0)
    s = np.where(denom > 0, (b * f - c * e) / np.where(denom > 0, denom, 1.0), 0.0)
    s = np.where(a > 0, np.minimum(np.maximum(s, 0.0), 1.0), 0.0)
    t = np.where(e > 0, (b * s + f) / safe_e, 0.0)
    # t outside [0, 1]: clamp it and take the best s for that t.
    low, high = t < 0, t > 1
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    s = np.where(low, -c / safe_a, np.where(high, (b - c) / safe_a, s))
    s = np.where(a > 0, np.minimum(np.maximum(s, 0.0), 1.0), 0.0)
    gap = r + s[:, None] * d1 - t[:, None] * d2
    return np.einsum("rj,rj->r", gap, gap)


def _rows(e: PrismEdges, j: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(item, edge) rows for items of prisms j (Q,): each row's item (R,), each item's first
    row (Q,), each row's edge (R,)."""
    count = e.count[j]
    rows = np.repeat(np.arange(len(j)), count)
    group = np.cumsum(count) - count
    return rows, group, np.arange(len(rows)) - np.repeat(group - e.first[j], count)


def _piece_inside(e, j, start_xy, chord, hit_pair, hit_u) -> np.ndarray:
    """(Q,) is the midpoint of some piece of chord q (start_xy + u chord, u in [0, 1]; (Q, 2)
    each) between consecutive parameters of {0, 1, its hits ``hit_u`` (with ``hit_pair``)}
    strictly inside prism j[q]'s footprint (odd crossings, off every edge)?"""
    count = len(j)
    pair = np.concatenate([np.arange(count), np.arange(count), hit_pair])
    u = np.concatenate([np.zeros(count), np.ones(count), hit_u])
    order = np.lexsort((u, pair))
    pair, u = pair[order], u[order]
    piece = (pair[1:] == pair[:-1]) & (u[1:] > u[:-1])
    owner = pair[:-1][piece]
    mid = start_xy[owner] + (0.5 * (u[:-1] + u[1:]))[piece, None] * chord[owner]
    rows, group, edge = _rows(e, j[owner])
    if len(rows) == 0:
        return np.zeros(count, dtype=bool)
    d2, _, crosses = _edge_terms(mid[rows, 0], mid[rows, 1], e, edge)
    inside = np.logical_xor.reduceat(crosses, group) & (np.minimum.reduceat(d2, group) > 0)
    return np.bincount(owner[inside], minlength=count) > 0


def pairs_hit(prisms: Prisms, a: np.ndarray, d: np.ndarray, j: np.ndarray, delta: float):
    """(Q,) does segment a[q] + t d[q] (t in [0, 1]; (Q, 3) each) come closer than ``delta``
    to prism j[q] (enter the open prism when δ ≤ 0)? See the module docstring."""
    if len(j) == 0:
        return np.zeros(0, dtype=bool)
    e = prisms.edges
    rows, group, edge = _rows(e, j)
    z0, z1 = prisms.z_min[j], prisms.z_max[j]
    az, dz = a[:, 2], d[:, 2]
    # The part of the segment within the slab: closed with a margin, open without.
    moving = dz != 0
    safe_dz = np.where(moving, dz, 1.0)
    s0, s1 = (z0 - az) / safe_dz, (z1 - az) / safe_dz
    lo = np.where(moving, np.maximum(np.minimum(s0, s1), 0.0), 0.0)
    hi = np.where(moving, np.minimum(np.maximum(s0, s1), 1.0), 1.0)
    if delta > 0:
        within = np.where(moving, lo <= hi, (az >= z0) & (az <= z1))
    else:
        within = np.where(moving, lo < hi, (az > z0) & (az < z1))
    start_xy = a[:, :2] + lo[:, None] * d[:, :2]
    chord = (hi - lo)[:, None] * d[:, :2]
    mid_xy = start_xy + 0.5 * chord
    # Proper crossings of the slab part with a wall, by orientations (strict).
    sx, sy = e.start[edge, 0], e.start[edge, 1]
    ux, uy = e.step[edge, 0], e.step[edge, 1]
    px, py = start_xy[rows, 0] - sx, start_xy[rows, 1] - sy
    cx, cy = chord[rows, 0], chord[rows, 1]
    o1 = ux * py - uy * px
    o2 = ux * (py + cy) - uy * (px + cx)
    o3 = cx * -py - cy * -px
    o4 = cx * (uy - py) - cy * (ux - px)
    if delta <= 0:
        # The slab part's pieces between its boundary hits (walls met or touched, vertices
        # included) are inside or outside throughout: it enters iff a piece's midpoint is.
        denom = cx * uy - cy * ux
        safe = np.where(denom != 0, denom, 1.0)
        u, v = (py * ux - px * uy) / safe, (py * cx - px * cy) / safe
        touch = (denom != 0) & (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
        return within & _piece_inside(e, j, start_xy, chord, rows[touch], u[touch])
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    _, _, crosses = _edge_terms(mid_xy[rows, 0], mid_xy[rows, 1], e, edge)
    meets = within & (
        np.logical_or.reduceat(proper, group) | np.logical_xor.reduceat(crosses, group)
    )
    # Ends within δ (their exact distances) or an edge within δ.
    hit = meets.copy()
    mid, half = 0.5 * (z0 + z1), 0.5 * (z1 - z0)
    for end in (a, a + d):
        d2, _, inside = _edge_terms(end[rows, 0], end[rows, 1], e, edge)
        horizontal = np.sqrt(np.minimum.reduceat(d2, group))
        horizontal = np.where(np.logical_xor.reduceat(inside, group), -horizontal, horizontal)
        hit |= _capped(horizontal, np.abs(end[:, 2] - mid) - half) < delta
    aa, dd = a[rows], d[rows]
    zr0, zr1 = z0[rows], z1[rows]
    corner = np.column_stack([sx, sy, zr0])
    up = np.zeros((len(rows), 3))
    up[:, 2] = zr1 - zr0
    along = np.column_stack([ux, uy, np.zeros(len(rows))])
    roof = corner + up
    gap2 = np.minimum(
        np.minimum(_segments_gap2(aa, dd, corner, up), _segments_gap2(aa, dd, corner, along)),
        _segments_gap2(aa, dd, roof, along),
    )
    return hit | (np.minimum.reduceat(gap2, group) < delta * delta)


def ring_problem(ring: np.ndarray) -> str | None:
    """What is wrong with one (n, 2) ring (not closed, no vertex repeated in a row), if any."""
    if len(ring) < 3:
        return f"has {len(ring)} vertices, a ring needs at least 3"
    offset = ring[1:] - ring[0]
    if not (offset[:, 0] * offset[1:, 1, None] - offset[:, 1] * offset[1:, 0, None]).any():
        return "encloses no area"  # every vertex on one line
    import shapely  # only worlds with prisms pay for it

    closed = shapely.linearrings(ring)
    if not shapely.is_simple(closed):
        reason = shapely.is_valid_reason(shapely.polygons(closed))
        at = reason[reason.find("[") :] if "[" in reason else ""
        return f"crosses itself{' at ' + at if at else ''}"
    return None


def footprint_problem(shell: np.ndarray, holes: list[np.ndarray]) -> tuple[str, str] | None:
    """(field, problem) for a footprint that is not a simple polygon with holes inside it:
    ``field`` is "footprint" or "holes[i]"; None when it is valid."""
    problem = ring_problem(shell)
    if problem:
        return "footprint", problem
    for index, hole in enumerate(holes):
        problem = ring_problem(hole)
        if problem:
            return f"holes[{index}]", problem
    if not holes:
        return None
    import shapely

    outer = shapely.polygons(shell)
    for index, hole in enumerate(holes):
        if not shapely.covers(outer, shapely.polygons(hole)):
            return f"holes[{index}]", "lies outside its footprint"
    # shapely.Polygon, not shapely.polygons: holes of different lengths are not one array.
    reason = shapely.is_valid_reason(shapely.Polygon(shell, holes))
    if reason != "Valid Geometry":
        return "holes", f"do not form a valid polygon with the footprint ({reason})"
    return None

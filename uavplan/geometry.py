"""Exact collision geometry, vectorised over all obstacles: no loop over obstacles, no stepping.

Signed distance is negative inside an obstacle. A point is free when its signed distance to
every obstacle is at least the world's margin; a segment is free when every point of it is.
The margin inflates each obstacle as a Minkowski sum with a ball (rounded edges).

Obstacles are ordered spheres, then cylinders, then boxes, then prisms wherever a per-obstacle
axis appears. Prisms (polygon footprints) have their own module, ``prisms.py``.

Tangency is free: a segment that grazes an inflated surface, or ends on it, does not collide.
To make that robust against rounding, every test uses the margin less a tolerance of
``TOLERANCE × scale`` (1e-8 m in a 10 m world).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Protocol

import numpy as np

from uavplan.prisms import Prisms
from uavplan.prisms import nearest_surface_points as prism_nearest
from uavplan.prisms import normals as prism_normals
from uavplan.prisms import pairs_hit as prisms_hit
from uavplan.prisms import signed_distances as prism_distances

if TYPE_CHECKING:
    from uavplan.terrain import Terrain

TOLERANCE = 1e-9
# Point-obstacle pairs from which PointField computes distances kind by kind (fewer
# operations, more calls: measured faster from about 1,000 pairs).
SPLIT_MIN = 1000


# ----------------------------------------------------------------------------------------------
# The value: obstacles by kind, bounds, margin and scale


@dataclass(frozen=True, eq=False)
class Spheres:
    """``centers`` (S, 3) and ``radii`` (S,)."""

    centers: np.ndarray
    radii: np.ndarray

    @staticmethod
    def empty() -> Spheres:
        return Spheres(np.zeros((0, 3)), np.zeros(0))


@dataclass(frozen=True, eq=False)
class Cylinders:
    """Vertical capped cylinders: ``centers`` (C, 2) in x, y; ``radii``, ``z_min``, ``z_max`` (C,)."""

    centers: np.ndarray
    radii: np.ndarray
    z_min: np.ndarray
    z_max: np.ndarray

    @staticmethod
    def empty() -> Cylinders:
        return Cylinders(np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0))


@dataclass(frozen=True, eq=False)
class Boxes:
    """Axis-aligned boxes: ``mins`` and ``maxs`` (B, 3)."""

    mins: np.ndarray
    maxs: np.ndarray

    @staticmethod
    def empty() -> Boxes:
        return Boxes(np.zeros((0, 3)), np.zeros((0, 3)))


@dataclass(frozen=True, eq=False)
class Geometry:
    """What the collision tests read: the obstacles kind by kind, the bounds (``bounds_min``,
    ``bounds_max``: (3,)), the margin and the length ``scale`` (tolerances are multiples of
    it). The world builds it; a new kind is a new field here and its functions. Its exact
    tests, with their per-geometry arrays, are built once, on first use."""

    bounds_min: np.ndarray
    bounds_max: np.ndarray
    margin: float
    scale: float
    spheres: Spheres = field(default_factory=Spheres.empty)
    cylinders: Cylinders = field(default_factory=Cylinders.empty)
    boxes: Boxes = field(default_factory=Boxes.empty)
    prisms: Prisms = field(default_factory=Prisms.empty)
    # The ground (uavplan.terrain), kept apart from the obstacles: it is not one of the M
    # obstacles of the distance arrays; the point and segment tests below add it.
    terrain: Terrain | None = None
    # Which engine runs the tests (uavplan.engines): "numpy", the specification, or
    # "compiled", the same formulas compiled by uavplan.compiled (same answers, bit for bit).
    engine: str = "numpy"

    @cached_property
    def point_field(self) -> PointField:
        if self.engine == "compiled":
            from uavplan.compiled.geometry import CompiledPointField

            return CompiledPointField(self)
        return PointField(self)

    @cached_property
    def segment_checker(self) -> SegmentChecker:
        if self.engine == "compiled":
            from uavplan.compiled.geometry import CompiledSegmentChecker

            return CompiledSegmentChecker(self)
        return SegmentChecker(self)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(N,) True where the (N, 3) points lie inside the bounds (inclusive)."""
        points = np.asarray(points, dtype=float)
        return ((points >= self.bounds_min) & (points <= self.bounds_max)).all(axis=-1)


class HasGeometry(Protocol):
    """Anything that carries a ``Geometry`` (a world)."""

    @property
    def geometry(self) -> Geometry: ...


Space = Geometry | HasGeometry  # what the functions below accept


def geometry_of(space: Space) -> Geometry:
    return space if isinstance(space, Geometry) else space.geometry


def inflation(space: Space) -> float:
    """The margin less the tangency tolerance: a segment collides when it comes closer than this."""
    g = geometry_of(space)
    return g.margin - TOLERANCE * g.scale


# ----------------------------------------------------------------------------------------------
# Points


class PointField:
    """Signed distances of points to every obstacle in one vectorised formula.

    Each obstacle m is a centre c_m, a mixing matrix W_m (3, 3) and half-extents h_m (3,):
    with d² the squared offsets from the centre, q = sqrt(d² W_m) − h_m and
    sd = |max(q, 0)| + min(max q, 0). A box has W = I (q per axis); a vertical cylinder has
    q = (radial − r, |dz| − half height, −∞); a sphere q = (|d| − r, −∞, −∞). One formula for
    all shapes keeps the per-point cost to a handful of numpy calls however the obstacles mix.
    """

    _UNUSED = 1e30  # a half-extent that makes its q component −∞ in effect

    def __init__(self, space: Space):
        g = geometry_of(space)
        s, c, b = g.spheres, g.cylinders, g.boxes
        ns, nc, nb = len(s.radii), len(c.radii), len(b.mins)
        # Prisms come last, by their own formulas (prisms.py).
        self.prisms = g.prisms
        self.first_prism = ns + nc + nb
        self.centers = np.concatenate(
            [
                s.centers,
                np.column_stack([c.centers, 0.5 * (c.z_min + c.z_max)]).reshape(-1, 3),
                0.5 * (b.mins + b.maxs),
            ]
        )
        mixing = np.zeros((ns + nc + nb, 3, 3))
        mixing[:ns, :, 0] = 1.0
        mixing[ns : ns + nc, 0, 0] = mixing[ns : ns + nc, 1, 0] = 1.0
        mixing[ns : ns + nc, 2, 1] = 1.0
        mixing[ns + nc :] = np.eye(3)
        self.mixing = mixing
        unused = self._UNUSED
        self.half = np.concatenate(
            [
                np.column_stack([s.radii, np.full(ns, unused), np.full(ns, unused)]).reshape(-1, 3),
                np.column_stack([c.radii, 0.5 * (c.z_max - c.z_min), np.full(nc, unused)]).reshape(
                    -1, 3
                ),
                0.5 * (b.maxs - b.mins),
            ]
        )
        # The same arrays coordinate-major, for signed_distances: centres (3, M), mixing
        # (3 j, 3 k, 1, M) and half-extents (3 k, 1, M), shaped once for (3, N, M) planes.
        self._centers_t = np.ascontiguousarray(self.centers.T)[:, None, :]
        mixing_t = np.ascontiguousarray(self.mixing.transpose(1, 2, 0))
        self._mixing_t = tuple(mixing_t[j][:, None, :] for j in range(3))
        self._half_t = np.ascontiguousarray(self.half.T)[:, None, :]
        self._kinds = (ns, nc, nb)
        # One kind alone: kind by kind is one kind's formula, fewer operations and no more
        # calls than the general one, so it is taken however few the pairs.
        self._one_kind = sum(n > 0 for n in self._kinds) == 1

    def signed_distances(self, points: np.ndarray) -> np.ndarray:
        """(N, M) signed distance from each of the (N, 3) points to each obstacle."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(self.prisms):
            prisms = prism_distances(self.prisms, p)
            if len(self.half) == 0:
                return prisms
            return np.concatenate([self._analytic_distances(p), prisms], axis=1)
        return self._analytic_distances(p)

    def _analytic_distances(self, p: np.ndarray) -> np.ndarray:
        """(N, M') signed distances to the spheres, cylinders and boxes, for (N, 3) points."""
        if len(self.half) == 0:
            return np.zeros((len(p), 0))
        if self._one_kind or len(p) * len(self.half) >= SPLIT_MIN:
            return self._split_distances(p)
        return self._general_distances(p)

    def _general_distances(self, p: np.ndarray) -> np.ndarray:
        """``signed_distances`` by the general formula, for (N, 3) points."""
        # Coordinate-major (3, N, M) planes: numpy is slow on a trailing axis of length 3. The
        # points are copied coordinate-major first, so that every plane below is C-contiguous
        # (p.T's strides would make them column-major, and each operation slower).
        offset = np.ascontiguousarray(p.T)[:, :, None] - self._centers_t
        squared = offset * offset
        mix0, mix1, mix2 = self._mixing_t
        q = np.sqrt(squared[0] * mix0 + squared[1] * mix1 + squared[2] * mix2)
        q -= self._half_t
        positive = np.maximum(q, 0.0)
        positive *= positive
        return np.sqrt(positive[0] + positive[1] + positive[2]) + np.minimum(
            np.maximum(np.maximum(q[0], q[1]), q[2]), 0.0
        )

    def _split_distances(self, p: np.ndarray) -> np.ndarray:
        """``signed_distances`` kind by kind, for many pairs or one kind: the mixing weights are 0 or
        1, so the general formula's products by 0 and sums with 0, and the components at
        −1e30 that never win a max, drop out exactly. The bits are the general formula's
        (x·1 = x, x + 0 = x for x ≥ 0, max(q, −1e30) = q); a test holds the two equal."""
        ns, nc, nb = self._kinds
        out = np.empty((len(p), ns + nc + nb))
        offset = np.ascontiguousarray(p.T)[:, :, None] - self._centers_t  # (3, N, M)
        squared = offset * offset
        half = self._half_t
        if ns:
            s = squared[:, :, :ns]
            q0 = np.sqrt(s[0] + s[1] + s[2]) - half[0, :, :ns]
            positive = np.maximum(q0, 0.0)
            positive *= positive
            np.add(np.sqrt(positive), np.minimum(q0, 0.0), out=out[:, :ns])
        if nc:
            s = squared[:, :, ns : ns + nc]
            q0 = np.sqrt(s[0] + s[1]) - half[0, :, ns : ns + nc]
            q1 = np.sqrt(s[2]) - half[1, :, ns : ns + nc]
            p0, p1 = np.maximum(q0, 0.0), np.maximum(q1, 0.0)
            p0 *= p0
            p1 *= p1
            np.add(np.sqrt(p0 + p1), np.minimum(np.maximum(q0, q1), 0.0), out=out[:, ns : ns + nc])
        if nb:
            q = np.sqrt(squared[:, :, ns + nc :]) - half[:, :, ns + nc :]
            positive = np.maximum(q, 0.0)
            positive *= positive
            np.add(
                np.sqrt(positive[0] + positive[1] + positive[2]),
                np.minimum(np.maximum(np.maximum(q[0], q[1]), q[2]), 0.0),
                out=out[:, ns + nc :],
            )
        return out

    def normals(self, point: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
        """(K, 3) unit gradient of the signed distance at one (3,) point for each of the (K,)
        obstacle indices: the outward normal at the obstacle's nearest surface point.

        The signed distance is exact and Euclidean, so its gradient is the unit vector from
        the nearest surface point toward ``point`` (away from it when inside), and that
        nearest point is ``point − sd · normal``. Outside, ∇sd = Σ_k (q⁺_k / |q⁺|) ∇q_k;
        inside, ∇sd = ∇q_k of the largest q_k; with s_k = sqrt(Σ_j d_j² W_jk),
        ∂q_k/∂p_j = W_jk d_j / s_k. Where it is undefined (a sphere's centre), +z. Prisms:
        from their nearest surface points (prisms.py).
        """
        obstacles = np.asarray(obstacles)
        if len(self.prisms) and (obstacles >= self.first_prism).any():
            out = np.empty((len(obstacles), 3))
            prism = obstacles >= self.first_prism
            out[prism] = prism_normals(self.prisms, point, obstacles[prism] - self.first_prism)
            if not prism.all():
                out[~prism] = self.normals(point, obstacles[~prism])
            return out
        offset = np.asarray(point, dtype=float) - self.centers[obstacles]  # (K, 3)
        mixing = self.mixing[obstacles]  # (K, 3, 3)
        root = np.sqrt(np.einsum("kj,kjm->km", offset * offset, mixing))  # s, (K, 3)
        q = root - self.half[obstacles]
        largest = q.max(axis=1, keepdims=True)
        # Weights up to a positive factor per obstacle, which the final normalisation removes.
        weight = np.where(largest > 0, np.maximum(q, 0.0), q == largest)
        per_root = np.divide(weight, root, out=np.zeros_like(root), where=root > 0)
        gradient = offset * np.einsum("kjm,km->kj", mixing, per_root)
        norm = np.sqrt(np.einsum("kj,kj->k", gradient, gradient))[:, None]
        return np.where(norm > 0, gradient / np.where(norm > 0, norm, 1.0), _UP)


_UP = np.array([0.0, 0.0, 1.0])


def orthonormal_frame(axis: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose first column is the unit (3,) ``axis``; the other two span the
    plane perpendicular to it (written out: numpy's cross costs ~20 µs a call)."""
    ax, ay, az = (float(v) for v in axis)
    # Cross with the basis vector least aligned with the axis, for a well-conditioned frame.
    smallest = min(range(3), key=lambda i: abs((ax, ay, az)[i]))
    if smallest == 0:
        second = (0.0, az, -ay)
    elif smallest == 1:
        second = (-az, 0.0, ax)
    else:
        second = (ay, -ax, 0.0)
    norm = math.sqrt(second[0] ** 2 + second[1] ** 2 + second[2] ** 2)
    sx, sy, sz = (v / norm for v in second)
    third = (ay * sz - az * sy, az * sx - ax * sz, ax * sy - ay * sx)
    return np.array([[ax, sx, third[0]], [ay, sy, third[1]], [az, sz, third[2]]])


def signed_distances(space: Space, points: np.ndarray) -> np.ndarray:
    """(N, M) signed distance from each of the (N, 3) points to each obstacle's surface."""
    return geometry_of(space).point_field.signed_distances(points)


def _capped_distance(radial: np.ndarray, vertical: np.ndarray) -> np.ndarray:
    """Signed distance of a product shape from its radial and vertical excesses."""
    r, v = np.maximum(radial, 0.0), np.maximum(vertical, 0.0)
    outside = np.sqrt(r * r + v * v)
    return outside + np.minimum(np.maximum(radial, vertical), 0.0)


def signed_distance(space: Space, points: np.ndarray) -> np.ndarray:
    """(N,) signed distance from each (N, 3) point to the nearest obstacle surface (inf if none).

    With terrain, the ground counts as one more surface at the margin plus ``ground_gap``: a
    point keeps the margin from it exactly when it keeps the terrain clearance."""
    g = geometry_of(space)
    distances = signed_distances(g, points)
    nearest = distances.min(axis=1) if distances.shape[1] else np.full(distances.shape[0], np.inf)
    if g.terrain is not None:
        nearest = np.minimum(nearest, g.margin + ground_gap(g, points))
    return nearest


def ground_gap(space: Space, points: np.ndarray) -> np.ndarray:
    """(N,) the signed "distance" of each (N, 3) point to the ground raised by the terrain
    clearance (``Terrain.distance_bound``: exact in sign, a lower bound of the Euclidean
    distance above), inf without terrain."""
    terrain = geometry_of(space).terrain
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.full(len(p), np.inf) if terrain is None else terrain.distance_bound(p)


def clearance(space: Space, points: np.ndarray) -> np.ndarray:
    """(N,) signed distance less the margin: negative where a point violates the margin."""
    return signed_distance(space, points) - geometry_of(space).margin


def points_free(space: Space, points: np.ndarray) -> np.ndarray:
    """(N,) True where a point lies inside the bounds and keeps the margin from every obstacle."""
    return points_free_and_distances(space, points)[0]


def points_free_and_distances(space: Space, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``points_free`` (N,) and the (N, M) signed distances it was judged by."""
    g = geometry_of(space)
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    distances = signed_distances(g, p)
    nearest = distances.min(axis=1) if distances.shape[1] else np.full(len(p), np.inf)
    free = g.contains(p) & (nearest >= inflation(g))
    if g.terrain is not None:
        free &= g.terrain.points_clear(p, g.scale)
    return free, distances


def nearest_surface_points(space: Space, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest point on each obstacle's surface (no margin) to each point.

    Returns ``(nearest, distance)``: (N, M, 3) surface points and (N, M) signed distances.
    Exact for spheres, capped cylinders (rims and caps included), boxes and prisms, inside and
    out.
    """
    g = geometry_of(space)
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    s, c, b = g.spheres, g.cylinders, g.boxes
    nearest_parts, distance_parts = [], []
    if len(s.radii):
        offset = p[:, None, :] - s.centers[None]
        norm = np.linalg.norm(offset, axis=-1)
        # At the very centre every direction is nearest; take +z.
        direction = np.where(
            norm[..., None] > 0, offset / np.where(norm > 0, norm, 1.0)[..., None], [0.0, 0.0, 1.0]
        )
        nearest_parts.append(s.centers[None] + s.radii[None, :, None] * direction)
        distance_parts.append(norm - s.radii)
    if len(c.radii):
        nearest, distance = _nearest_on_cylinders(p, c)
        nearest_parts.append(nearest)
        distance_parts.append(distance)
    if len(b.mins):
        nearest, distance = _nearest_on_boxes(p, b)
        nearest_parts.append(nearest)
        distance_parts.append(distance)
    if len(g.prisms):
        nearest, distance = prism_nearest(g.prisms, p)
        nearest_parts.append(nearest)
        distance_parts.append(distance)
    if not nearest_parts:
        return np.zeros((len(p), 0, 3)), np.zeros((len(p), 0))
    return np.concatenate(nearest_parts, axis=1), np.concatenate(distance_parts, axis=1)


def _nearest_on_cylinders(p: np.ndarray, c) -> tuple[np.ndarray, np.ndarray]:
    offset = p[:, None, :2] - c.centers[None]  # (N, C, 2)
    rho = np.linalg.norm(offset, axis=-1)
    unit = np.where(rho[..., None] > 0, offset / np.where(rho > 0, rho, 1.0)[..., None], [1.0, 0.0])
    z = np.broadcast_to(p[:, None, 2], rho.shape)
    radial = rho - c.radii
    vertical = np.maximum(c.z_min - z, z - c.z_max)
    distance = _capped_distance(radial, vertical)
    # Outside: the projection onto the solid (clamp radius and height).
    xy_out = c.centers[None] + unit * np.minimum(rho, c.radii)[..., None]
    z_out = np.clip(z, c.z_min, c.z_max)
    # Inside: the nearest of the side wall, the bottom cap and the top cap.
    to_side = c.radii - rho
    to_bottom = z - c.z_min
    to_top = c.z_max - z
    side_wins = (to_side <= to_bottom) & (to_side <= to_top)
    xy_in = np.where(
        side_wins[..., None], c.centers[None] + unit * c.radii[None, :, None], p[:, None, :2]
    )
    z_in = np.where(side_wins, z, np.where(to_bottom < to_top, c.z_min, c.z_max))
    inside = distance < 0
    xy = np.where(inside[..., None], xy_in, xy_out)
    zz = np.where(inside, z_in, z_out)
    return np.concatenate([xy, zz[..., None]], axis=-1), distance


def _nearest_on_boxes(p: np.ndarray, b) -> tuple[np.ndarray, np.ndarray]:
    q = p[:, None, :]
    excess = np.maximum(b.mins[None] - q, q - b.maxs[None])  # (N, B, 3)
    distance = np.linalg.norm(np.maximum(excess, 0.0), axis=-1) + np.minimum(
        excess.max(axis=-1), 0.0
    )
    outside_point = np.clip(q, b.mins[None], b.maxs[None])
    # Inside: push the coordinate of the nearest face out to that face.
    to_low = q - b.mins[None]
    to_high = b.maxs[None] - q
    face_gap = np.minimum(to_low, to_high)
    axis = np.argmin(face_gap, axis=-1)  # (N, B)
    onto = np.where(to_low < to_high, b.mins[None], b.maxs[None])  # (N, B, 3)
    inside_point = np.broadcast_to(q, onto.shape).copy()
    pick = np.eye(3, dtype=bool)[axis]
    inside_point[pick] = onto[pick]
    inside = (distance < 0)[..., None]
    return np.where(inside, inside_point, outside_point), distance


# ----------------------------------------------------------------------------------------------
# Segments


GRID_MIN = 48  # obstacles from which segments go through the grid's broad phase
CELL_FACTOR = 0.5
MAX_GRID_ENTRIES = 2_000_000  # (cell, obstacle) entries a grid may hold


class ObstacleGrid:
    """A uniform grid over axis-aligned obstacle bounds, for a broad phase that only ever adds
    candidates (never drops an obstacle a segment comes near).

    Each obstacle is listed in every cell its bounds, widened by ``pad`` = 0.55 cell, overlap.
    A segment is sampled at spacing s < one cell; every point of it lies within s/2 of a
    sample, so an obstacle whose bounds the segment enters is listed in some sample's cell,
    with 0.05 cell to spare for rounding. Samples off the grid clamp to its edge cells, which
    only adds candidates: the clipped cell ranges keep their order.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray):
        """``low``, ``high``: (M, 3) each obstacle's bounds."""
        count = len(low)
        self.obstacles = count
        self.origin = low.min(axis=0)
        extent = np.maximum(high.max(axis=0) - self.origin, 1e-12)
        # About one obstacle's worth of volume per cell, at most 64 cells a side.
        cell = max(
            CELL_FACTOR * float(np.prod(extent) / count) ** (1.0 / 3.0), float(extent.max()) / 64.0
        )
        while True:
            dims = np.maximum(np.ceil(extent / cell).astype(np.int64), 1)
            pad = 0.55 * cell
            first = np.clip(
                np.floor((low - pad - self.origin) / cell).astype(np.int64), 0, dims - 1
            )
            last = np.clip(
                np.floor((high + pad - self.origin) / cell).astype(np.int64), 0, dims - 1
            )
            # Large, overlapping obstacles would fill every cell: coarser cells keep the lists
            # within MAX_GRID_ENTRIES (the answers do not depend on the cell size).
            if np.prod(last - first + 1, axis=1).sum() <= MAX_GRID_ENTRIES or dims.max() == 1:
                break
            cell *= 2.0
        self.cell = cell
        self.dims = dims
        self.cells = int(np.prod(dims))
        members: list[np.ndarray] = []
        owners: list[np.ndarray] = []
        for index in range(count):  # once per world
            ranges = [np.arange(first[index, j], last[index, j] + 1) for j in range(3)]
            ix, iy, iz = np.meshgrid(*ranges, indexing="ij")
            flat = ((ix * self.dims[1] + iy) * self.dims[2] + iz).ravel()
            members.append(flat)
            owners.append(np.full(len(flat), index, dtype=np.int64))
        cells = np.concatenate(members)
        order = np.argsort(cells, kind="stable")
        self.items = np.concatenate(owners)[order]  # obstacles, cell by cell, ascending
        self.starts = np.searchsorted(cells[order], np.arange(self.cells + 1))

    def segment_pairs(self, a: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P,) segment and (P,) obstacle indices, sorted and unique: every obstacle whose
        bounds segment a[k] + t d[k] (t in [0, 1]) may enter; ``a``, ``d``: (K, 3)."""
        length = np.sqrt(np.einsum("kj,kj->k", d, d))
        samples = (length / self.cell).astype(np.int64) + 2  # spacing < one cell
        segment = np.repeat(np.arange(len(a)), samples)
        step = np.arange(len(segment)) - np.repeat(np.cumsum(samples) - samples, samples)
        t = step / (samples - 1)[segment]
        points = a[segment] + t[:, None] * d[segment]
        index = np.floor((points - self.origin) / self.cell).astype(np.int64)
        np.minimum(np.maximum(index, 0, out=index), self.dims - 1, out=index)  # np.clip's values
        cell = (index[:, 0] * self.dims[1] + index[:, 1]) * self.dims[2] + index[:, 2]
        # Repeated (segment, cell) visits only repeat pairs, which the mask below merges.
        start = self.starts[cell]
        count = self.starts[cell + 1] - start
        total = int(count.sum())
        if total == 0:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty
        offset = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
        obstacle = self.items[np.repeat(start, count) + offset]
        # Sorted unique pairs by a mask: cheaper than np.unique at these sizes.
        mask = np.zeros(len(a) * self.obstacles, dtype=bool)
        mask[np.repeat(segment, count) * self.obstacles + obstacle] = True
        return np.divmod(np.flatnonzero(mask), self.obstacles)


class SegmentChecker:
    """Exact segment-vs-obstacle tests for one world, with its per-world arrays built once.

    Every obstacle gets a bounding sphere (inflated by the margin); a segment is tested exactly
    only against the obstacles whose bounding sphere it reaches, so the common case (far from
    everything) costs one vectorised distance computation.
    """

    def __init__(self, space: Space):
        g = geometry_of(space)
        self.delta = inflation(g)
        self.terrain, self.scale = g.terrain, g.scale
        # 2δ plus a slack far above the rounding of the exact tests (see free).
        self.certificate_offset = 2.0 * self.delta + 1e-6 * g.scale
        self.xy_reach = max(self.delta, 0.0) + 1e-6 * g.scale
        reach = max(self.delta, 0.0)
        s, c, b = g.spheres, g.cylinders, g.boxes
        self.sphere_count = len(s.radii)
        self.cylinder_count = len(c.radii)
        self.cylinders = c
        self.boxes = b
        self.prisms = g.prisms
        self.first_prism = self.sphere_count + self.cylinder_count + len(b.mins)
        # A prism's bounds: its footprint's box between z_min and z_max.
        prism_low = np.column_stack([self.prisms.xy_low, self.prisms.z_min]).reshape(-1, 3)
        prism_high = np.column_stack([self.prisms.xy_high, self.prisms.z_max]).reshape(-1, 3)
        half_height = 0.5 * (c.z_max - c.z_min)
        self.bound_centers = np.concatenate(
            [
                s.centers,
                np.column_stack([c.centers, 0.5 * (c.z_min + c.z_max)]).reshape(-1, 3),
                0.5 * (b.mins + b.maxs),
                0.5 * (prism_low + prism_high),
            ]
        )
        self.bound_radii = (
            np.concatenate(
                [
                    s.radii,
                    np.hypot(c.radii, half_height),
                    0.5 * np.linalg.norm(b.maxs - b.mins, axis=-1),
                    0.5 * np.linalg.norm(prism_high - prism_low, axis=-1),
                ]
            )
            + reach
        )
        # Axis-aligned bounds of every inflated obstacle: tall cylinders and long boxes have
        # loose bounding spheres, and a segment whose own box misses these needs no exact test.
        self.box_low = (
            np.concatenate(
                [
                    s.centers - s.radii[:, None],
                    np.column_stack([c.centers - c.radii[:, None], c.z_min]).reshape(-1, 3),
                    b.mins,
                    prism_low,
                ]
            )
            - reach
        )
        self.box_high = (
            np.concatenate(
                [
                    s.centers + s.radii[:, None],
                    np.column_stack([c.centers + c.radii[:, None], c.z_max]).reshape(-1, 3),
                    b.maxs,
                    prism_high,
                ]
            )
            + reach
        )
        # Spheres are their own bounding spheres: the prefilter is their exact test.
        self.exact_radii = self.bound_radii.copy()
        self.exact_radii[: self.sphere_count] = np.maximum(s.radii + self.delta, 0.0)
        # Squared once per world (np.square of an element is the same whichever array holds it).
        self.bound_radii2 = np.square(self.bound_radii)
        self.exact_radii2 = np.square(self.exact_radii)
        self.cylinder_reach2 = np.square(c.radii + self.xy_reach)
        self.box_planes = _box_prefilter_planes(b.mins, b.maxs, self.delta, 1e-6 * g.scale)
        # Many obstacles: a uniform grid finds each segment's few candidates, so a segment
        # costs about the same among 1,000 obstacles as among 10 (same answers, see free).
        self.grid = (
            ObstacleGrid(self.box_low, self.box_high) if self.obstacle_count >= GRID_MIN else None
        )

    @property
    def obstacle_count(self) -> int:
        return len(self.bound_radii)

    def collide_each(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(K, M) True where segment a[k]→b[k] comes closer than the margin to obstacle m."""
        a = np.asarray(a, dtype=float).reshape(-1, 3)
        d = np.asarray(b, dtype=float).reshape(-1, 3) - a
        hit = np.zeros((len(a), self.obstacle_count), dtype=bool)
        if self.obstacle_count == 0:
            return hit
        gap = _segment_center_gap2(a, d, self.bound_centers)
        b = a + d
        overlap = (
            (np.minimum(a, b)[:, None, :] <= self.box_high)
            & (np.maximum(a, b)[:, None, :] >= self.box_low)
        ).all(axis=-1)
        near = (gap < np.square(self.bound_radii)) & overlap
        spheres = self.sphere_count
        hit[:, :spheres] = near[:, :spheres] & (
            gap[:, :spheres] < np.square(self.exact_radii[:spheres])
        )
        first_box = spheres + self.cylinder_count
        k, m = np.nonzero(near[:, spheres:first_box])
        if len(k):
            c = self.cylinders
            hit[k, m + spheres] = _pairs_hit_cylinders(
                a[k], d[k], c.centers[m], c.radii[m], c.z_min[m], c.z_max[m], self.delta
            )
        k, m = np.nonzero(near[:, first_box : self.first_prism])
        if len(k):
            hit[k, m + first_box] = self._pairs_hit_boxes(a[k], d[k], m)
        k, m = np.nonzero(near[:, self.first_prism :])
        if len(k):
            hit[k, m + self.first_prism] = prisms_hit(self.prisms, a[k], d[k], m, self.delta)
        return hit

    def _pairs_hit_boxes(self, a: np.ndarray, d: np.ndarray, j: np.ndarray) -> np.ndarray:
        """(P,) ``_pairs_hit_boxes`` for segment p (a, d: (P, 3)) and box j[p], its answers
        exactly: the prefilter (``_box_verdicts``) decides most pairs, the exact test the rest."""
        low, high = self.box_planes
        hit, undecided = _box_verdicts(a, d, low[:, j], high[:, j])
        if undecided.any():
            hit[undecided] = _pairs_hit_boxes(
                a[undecided],
                d[undecided],
                self.boxes.mins[j[undecided]],
                self.boxes.maxs[j[undecided]],
                self.delta,
            )
        return hit

    def free(
        self,
        a: np.ndarray,
        b: np.ndarray,
        distances_a: np.ndarray | None = None,
        distances_b: np.ndarray | None = None,
    ) -> np.ndarray:
        """(K,) True where segment a[k]→b[k] keeps the margin from every obstacle and, with
        terrain, the clearance above the ground (``Terrain.segments_clear``, exact; tested only
        on the segments the obstacles leave free). See ``obstacles_free`` for the distances."""
        free = self.obstacles_free(a, b, distances_a, distances_b)
        if self.terrain is not None and free.any():
            rows = np.flatnonzero(free)
            a = np.asarray(a, dtype=float).reshape(-1, 3)
            b = np.asarray(b, dtype=float).reshape(-1, 3)
            free[rows] = self.terrain.segments_clear(a[rows], b[rows], self.scale)
        return free

    def obstacles_free(
        self,
        a: np.ndarray,
        b: np.ndarray,
        distances_a: np.ndarray | None = None,
        distances_b: np.ndarray | None = None,
    ) -> np.ndarray:
        """(K,) True where segment a[k]→b[k] keeps the margin from every obstacle.

        ``distances_a``, ``distances_b``: the ends' signed distances to every obstacle, (K, M)
        or (M,), if known (lower bounds will do). An obstacle m both ends keep clear of,
        |b − a| ≤ (sd_a − δ) + (sd_b − δ), cannot come within δ of the segment: the balls of
        those radii around the ends cover it and sd is 1-Lipschitz. Such pairs skip the exact
        test, whose answer for them is "free" (``slack`` keeps the certificate well clear of
        the exact test's rounding), so the result is the same with or without distances.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 3)
        if self.obstacle_count == 0:
            return np.ones(len(a), dtype=bool)
        if self.grid is None and distances_a is None:
            return ~self.collide_each(a, b).any(axis=1)
        d = np.asarray(b, dtype=float).reshape(-1, 3) - a
        dd = np.einsum("kj,kj->k", d, d)  # (K,) squared lengths, for the certificate and gaps
        free = np.ones(len(a), dtype=bool)
        if distances_a is not None:
            reach = np.sqrt(dd) + self.certificate_offset
            if self.grid is not None:
                # The certificate on the broad phase's pairs only: (K, M) would cost O(M).
                k, m = self.grid.segment_pairs(a, d)
                sides = [
                    side[k, m] if side.ndim == 2 else side[m] for side in (distances_a, distances_b)
                ]
                keep = np.add(sides[0], sides[1]) < reach[k]
                k, m = k[keep], m[keep]
            else:
                k, m = np.nonzero(np.add(distances_a, distances_b) < reach[:, None])
        else:
            k, m = self.grid.segment_pairs(a, d)
        if len(k):
            free[k[self._pairs_collide(a, d, dd, k, m)]] = False
        return free

    def _pairs_collide(
        self, a: np.ndarray, d: np.ndarray, dd: np.ndarray, k: np.ndarray, m: np.ndarray
    ):
        """(P,) hits such that segment k collides iff some pair of it is hit: ``collide_each``'s
        answer for segment k[p] and obstacle m[p], by the same prefilter and exact tests and
        formulas, on the broad phase's pairs only, except that the pairs of a segment already
        hit are skipped (``dd`` (K,): the segments' squared lengths, einsum's)."""
        b = a + d
        low, high = np.minimum(a, b), np.maximum(a, b)
        gap = _pairs_center_gap2(a, d, dd, k, self.bound_centers[m])
        near = (gap < self.bound_radii2[m]) & (
            (low[k] <= self.box_high[m]) & (high[k] >= self.box_low[m])
        ).all(axis=-1)
        spheres = self.sphere_count
        first_box = spheres + self.cylinder_count
        # Only whether each segment is free is asked: once one obstacle is hit, the segment's
        # other pairs need no exact test (their answer cannot change it). A kind the world
        # lacks is skipped outright (the same pairs, the same answers, fewer numpy calls).
        settled = np.zeros(len(a), dtype=bool)
        if spheres:
            # Spheres are their own bounding spheres: the same gap decides (as in collide_each).
            hit = near & (m < spheres) & (gap < self.exact_radii2[m])
            settled[k[hit]] = True
        else:
            hit = np.zeros(len(m), dtype=bool)
        if self.cylinder_count:
            pick = (near & (m >= spheres) & (m < first_box) & ~settled[k]).nonzero()[0]
            if len(pick):
                c, j, kk = self.cylinders, m[pick] - spheres, k[pick]
                # A tall cylinder's bounding sphere is loose: first drop the pairs whose
                # segment stays, seen from above, farther from the axis than the inflated
                # radius (plus a slack well above rounding), which the exact test would find
                # free.
                far = _xy_gap2(a[kk], d[kk], c.centers[j]) >= self.cylinder_reach2[j]
                pick, j, kk = pick[~far], j[~far], kk[~far]
                if len(pick):
                    hit[pick] = _pairs_hit_cylinders(
                        a[kk], d[kk], c.centers[j], c.radii[j], c.z_min[j], c.z_max[j], self.delta
                    )
            settled[k[hit]] = True
        if len(self.prisms):
            pick = (near & (m >= self.first_prism) & ~settled[k]).nonzero()[0]
            if len(pick):
                hit[pick] = prisms_hit(
                    self.prisms, a[k[pick]], d[k[pick]], m[pick] - self.first_prism, self.delta
                )
                settled[k[hit]] = True
            near = near & (m < self.first_prism)
        pick = (
            (near & (m >= first_box) & ~settled[k]).nonzero()[0] if first_box else near.nonzero()[0]
        )
        if len(pick):
            j, kk = m[pick] - first_box, k[pick]
            corners_low, corners_high = self.box_planes
            certain, undecided = _box_verdicts(a[kk], d[kk], corners_low[:, j], corners_high[:, j])
            hit[pick] = certain
            # The prefilter's hits settle their segments before any exact test.
            settled[kk[certain]] = True
            undecided &= ~settled[kk]
            if undecided.any():
                pick, j, kk = pick[undecided], j[undecided], kk[undecided]
                hit[pick] = _pairs_hit_boxes(
                    a[kk], d[kk], self.boxes.mins[j], self.boxes.maxs[j], self.delta
                )
        return hit


def segments_free(space: Space, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K,) True where the segment a[k]→b[k] keeps the margin from every obstacle.

    ``a``, ``b``: (K, 3). Exact closed-form tests: segment-sphere, segment vs capped vertical
    cylinder (side, caps and the toroidal rims of the inflated cylinder), segment-box distance.
    Bounds are not checked here: the bounds are convex, so endpoints inside keep the segment in.
    """
    return geometry_of(space).segment_checker.free(a, b)


def segment_free(space: Space, a: np.ndarray, b: np.ndarray) -> bool:
    """One segment a→b, each (3,)."""
    return bool(geometry_of(space).segment_checker.free(a, b)[0])


def path_free(space: Space, path: np.ndarray) -> bool:
    """True when every vertex of the (N, 3) polyline is free and every leg between them is."""
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    if not points_free(space, path).all():
        return False
    return bool(len(path) < 2 or segments_free(space, path[:-1], path[1:]).all())


def _into_unit(x: np.ndarray) -> np.ndarray:
    """``x`` clipped to [0, 1] in place: np.clip's values (only a zero's sign may differ, and every
    clipped value here is squared or compared, never kept) without np.clip's Python wrappers,
    which cost more than the arithmetic on these few elements."""
    return np.minimum(np.maximum(x, 0.0, out=x), 1.0, out=x)


def _xy_gap2(a: np.ndarray, d: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """(P,) squared horizontal distance from segment p's projection (a, d: (P, 3)) to the
    (P, 2) points ``centers``."""
    qx, qy = centers[:, 0] - a[:, 0], centers[:, 1] - a[:, 1]
    dx, dy = d[:, 0], d[:, 1]
    dd = dx * dx + dy * dy
    t = _into_unit(np.divide(qx * dx + qy * dy, dd, out=np.zeros_like(dd), where=dd > 0))
    gx, gy = qx - t * dx, qy - t * dy
    return gx * gx + gy * gy


def _pairs_center_gap2(
    a: np.ndarray, d: np.ndarray, dd: np.ndarray, k: np.ndarray, centers: np.ndarray
) -> np.ndarray:
    """(P,) ``_segment_center_gap2`` for segment k[p] and centre p alone, term by term in the
    same order (so the same bits: a test holds the two equal); ``dd`` (K,) is
    ``einsum("kj,kj->k", d, d)``."""
    dd = dd[k]
    d = d[k]
    offset = centers - a[k]
    # einsum, not a written-out sum: einsum's 3-term kernel rounds differently (fused).
    t = np.einsum("pj,pj->p", offset, d)
    if dd.all():  # no degenerate segment: the masked divide below, without its mask
        t /= dd
    else:
        t = np.divide(t, dd, out=np.zeros_like(t), where=dd > 0)
    t = _into_unit(t)
    gap = offset - t[:, None] * d
    return np.einsum("pj,pj->p", gap, gap)


def _segment_center_gap2(a: np.ndarray, d: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """(K, M) squared distance from centre m to segment k (a[k] + t d[k], t in [0, 1])."""
    dd = np.einsum("kj,kj->k", d, d)[:, None]
    offset = centers[None] - a[:, None, :]
    t = np.einsum("kmj,kj->km", offset, d)
    t = np.clip(np.divide(t, dd, out=np.zeros_like(t), where=dd > 0), 0.0, 1.0)
    gap = offset - t[..., None] * d[:, None, :]
    return np.einsum("kmj,kmj->km", gap, gap)


def _pairs_enter_open_cylinder(a, d, centers, radius, z_low, z_high) -> np.ndarray:
    """(P,): does segment p enter the open capped cylinder (centre, radius, z_low..z_high)?"""
    return _entered(_radial_span(a, d, centers, radius), _vertical_span(a, d, z_low, z_high))


def _radial_span(a, d, centers, radius) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t0, t1, ok), each (P,): segment p's line is inside the infinite vertical cylinder
    (centre, radius) for t0 < t < t1, where ok; pair by pair, so a subset's span is the
    whole set's span indexed."""
    qx = a[:, 0] - centers[:, 0]
    qy = a[:, 1] - centers[:, 1]
    dx, dy = d[:, 0], d[:, 1]
    qa = dx * dx + dy * dy
    qb = 2.0 * (qx * dx + qy * dy)
    qc = qx * qx + qy * qy - radius * radius
    moving = qa > 0
    disc = qb * qb - 4.0 * qa * qc
    root = np.sqrt(np.maximum(disc, 0.0))
    safe_qa = np.where(moving, 2.0 * qa, 1.0)
    t0 = np.where(moving, (-qb - root) / safe_qa, -np.inf)
    t1 = np.where(moving, (-qb + root) / safe_qa, np.inf)
    return t0, t1, np.where(moving, disc > 0, qc < 0)


def _vertical_span(a, d, z_low, z_high) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lo, hi, ok), each (P,): segment p's line is inside the open slab z_low..z_high for
    lo < t < hi, where ok."""
    az, dz = a[:, 2], d[:, 2]
    climbing = dz != 0
    safe_dz = np.where(climbing, dz, 1.0)
    s0 = (z_low - az) / safe_dz
    s1 = (z_high - az) / safe_dz
    lo_z = np.where(climbing, np.minimum(s0, s1), -np.inf)
    hi_z = np.where(climbing, np.maximum(s0, s1), np.inf)
    return lo_z, hi_z, climbing | ((az > z_low) & (az < z_high))


def _entered(radial, vertical) -> np.ndarray:
    """(P,): does segment p (t in [0, 1]) enter the intersection of its radial and vertical
    spans?"""
    t0, t1, radial_ok = radial
    lo_z, hi_z, vertical_ok = vertical
    lo = np.maximum(np.maximum(t0, lo_z), 0.0)
    hi = np.minimum(np.minimum(t1, hi_z), 1.0)
    return radial_ok & vertical_ok & (lo < hi)


def _pairs_hit_cylinders(a, d, centers, radii, z_min, z_max, delta: float) -> np.ndarray:
    if delta <= 0:
        # The set closer than a non-positive inflation is the cylinder shrunk by |delta|.
        return _pairs_enter_open_cylinder(
            a, d, centers, radii + delta, z_min - delta, z_max + delta
        )
    # The inflated capped cylinder is the union of the radially widened cylinder, the
    # vertically stretched one, and two solid tori around the rims. Each of those tests, and
    # the rims' rings, says "enters" only where the widened and stretched cylinder that holds
    # them all does (same arithmetic on a narrower radius or z range, and every operation is
    # monotone in those), so the pairs that miss it are free, and the rest go on only while
    # not yet hit (every test is pair by pair: a pair's answer is the same in a subset).
    # The widened radius is the holder's, the widened piece's and the rims' rings': its
    # radial span is computed once and indexed (the same bits as computed on each subset).
    hit = np.zeros(len(a), dtype=bool)
    widened = _radial_span(a, d, centers, radii + delta)
    pick = np.flatnonzero(_entered(widened, _vertical_span(a, d, z_min - delta, z_max + delta)))
    for piece in ("widened", "stretched", "rim low", "rim high"):
        if len(pick) == 0:
            break
        aa, dd, cc, rr = a[pick], d[pick], centers[pick], radii[pick]
        low, high = z_min[pick], z_max[pick]
        if piece != "stretched":
            span = tuple(part[pick] for part in widened)
        if piece == "widened":
            inside = _entered(span, _vertical_span(aa, dd, low, high))
        elif piece == "stretched":
            inside = _pairs_enter_open_cylinder(aa, dd, cc, rr, low - delta, high + delta)
        else:
            rim_z = low if piece == "rim low" else high
            # Only pairs that reach the rim's bounding ring need the quartic.
            near = _entered(span, _vertical_span(aa, dd, rim_z - delta, rim_z + delta))
            inside = np.zeros(len(pick), dtype=bool)
            if near.any():
                rim_centers = np.column_stack([cc[near], rim_z[near]])
                inside[near] = _pairs_enter_tori(aa[near], dd[near], rim_centers, rr[near], delta)
        hit[pick[inside]] = True
        pick = pick[~inside]
    return hit


def _pairs_enter_tori(a, d, centers, major, tube: float) -> np.ndarray:
    """(P,) does segment p enter the open solid torus (horizontal, centre p, radii major, tube)?

    Inside the torus f(t) = (|p|² + R² − r²)² − 4R²(x² + y²) < 0, a quartic in t. Its minimum on
    [0, 1] lies at an end or a real root of the cubic f′; the candidates are judged by the exact
    distance to the rim circle, which is better conditioned than f itself.
    """
    p0 = a - centers
    qa = np.einsum("pj,pj->p", d, d)
    qb = 2.0 * np.einsum("pj,pj->p", p0, d)
    qc = np.einsum("pj,pj->p", p0, p0) + major**2 - tube**2
    sa = np.einsum("pj,pj->p", d[:, :2], d[:, :2])
    sb = 2.0 * np.einsum("pj,pj->p", p0[:, :2], d[:, :2])
    r2 = 4.0 * major**2
    c4 = qa * qa
    c3 = 2.0 * qa * qb
    c2 = qb * qb + 2.0 * qa * qc - r2 * sa
    c1 = 2.0 * qb * qc - r2 * sb
    # f'(t) = 4c4 t³ + 3c3 t² + 2c2 t + c1; monic companion matrices, batched.
    lead = np.where(c4 > 0, 4.0 * c4, 1.0)
    companion = np.zeros((len(a), 3, 3))
    companion[:, 0, :] = -np.column_stack([3.0 * c3, 2.0 * c2, c1]) / lead[:, None]
    companion[:, 1, 0] = 1.0
    companion[:, 2, 1] = 1.0
    roots = np.linalg.eigvals(companion).real
    candidates = _into_unit(np.column_stack([np.zeros(len(a)), np.ones(len(a)), roots]))
    points = p0[:, None, :] + candidates[..., None] * d[:, None, :]
    ring = np.hypot(np.hypot(points[..., 0], points[..., 1]) - major[:, None], points[..., 2])
    return (ring < tube).any(axis=1)


def _box_prefilter_planes(
    mins: np.ndarray, maxs: np.ndarray, delta: float, slack: float
) -> tuple[np.ndarray, np.ndarray]:
    """(3, B, S) low and high corners, coordinate-major, of the S boxes ``_box_verdicts``
    tests each of the B boxes' segments against: first the box ``_pairs_hit_boxes`` measures
    (the obstacle shrunk by max(−δ, 0)) grown by reach + slack on every side (reach =
    max(δ, 0)), then that box shrunk by ``slack``, then, when reach ≥ 2 slack, the box grown
    by reach − slack along one axis only (three boxes: their union lies within reach − slack
    of the box)."""
    shrink, reach = max(-delta, 0.0), max(delta, 0.0)
    low, high = mins + shrink, maxs - shrink
    grow = [np.full(3, reach + slack), np.full(3, -slack)]
    if reach >= 2.0 * slack:
        grow += list((reach - slack) * np.eye(3))
    grow = np.array(grow).T[:, None, :]  # (3, 1, S)
    return low.T[:, :, None] - grow, high.T[:, :, None] + grow


def _box_verdicts(
    a: np.ndarray, d: np.ndarray, low: np.ndarray, high: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(P,) hit and (P,) undecided: a conservative prefilter for ``_pairs_hit_boxes``, whose
    answer it gives wherever it decides (``low``, ``high``: (3, P, S), ``_box_prefilter_planes``).

    A slab test says whether segment p meets each closed box s. Its rounding moves the planes
    by ε, a few units in the last place of the coordinates (a crossing t in [0, 1] is off by
    about 2u·|t·d|, u = 2⁻⁵³), far below the slack σ = 1e-6·scale. Free: the segment misses the
    box grown by reach + σ, so its Euclidean distance to the measured box exceeds reach + σ − ε,
    and every candidate point of the exact test (a point of the segment, up to rounding) gives
    a gap above reach² and above 0. Hit, through the box shrunk by σ: the depth along the
    chord is concave (a minimum of linear functions), so at the chord's midpoint it is at least
    (σ − ε)/2; the exact test's piece around that midpoint has its ends within rounding of the
    chord's (no breakpoint lies inside a chord), so its midpoint lies in the box as computed,
    no face is active there, and its gap is exactly 0 (a hit for any δ). Hit, through a box
    grown along one axis (only when reach ≥ 2σ): the distance is at most reach − σ + ε, and
    the exact test's gap is the squared distance up to rounding (the convention of the other
    slacks here), below reach². Everything else is undecided and goes to the exact test.
    """
    a3, d3 = a.T[:, :, None], d.T[:, :, None]  # coordinate-major: fast on the short axes
    # A stationary coordinate divides by a tiny positive number: its slab is then all t or
    # none as a lies in it or not (to within 1e-300, far below ε), with no inf − inf or 0/0.
    step = np.where(d3 != 0, d3, 1e-300)
    to_low = (low - a3) / step
    to_high = (high - a3) / step
    forward = step > 0
    first = np.maximum(np.where(forward, to_low, to_high).max(0), 0.0)  # (P, S)
    last = np.minimum(np.where(forward, to_high, to_low).min(0), 1.0)
    meets = first <= last
    hit = meets[:, 1:].any(-1)
    return hit, meets[:, 0] & ~hit


def _pairs_hit_boxes(a, d, mins, maxs, delta: float) -> np.ndarray:
    """(P,): is the segment closer to the box than delta? Exact squared distance.

    The squared distance along the segment is convex and piecewise quadratic in t: breakpoints
    where a coordinate crosses a face split [0, 1] into at most seven pieces; on each, the
    active faces are fixed and the quadratic's minimiser is closed form.
    """
    shrink = max(-delta, 0.0)
    low = mins + shrink
    high = maxs - shrink
    reach = max(delta, 0.0)
    moving = d != 0
    safe_d = np.where(moving, d, 1.0)
    breaks = np.concatenate(
        [np.where(moving, (low - a) / safe_d, 0.0), np.where(moving, (high - a) / safe_d, 0.0)],
        axis=-1,
    )  # (P, 6)
    count = len(a)
    edges = np.sort(
        np.concatenate([np.zeros((count, 1)), _into_unit(breaks), np.ones((count, 1))], -1),
        axis=-1,
    )  # (P, 8)
    mid = 0.5 * (edges[:, :-1] + edges[:, 1:])  # (P, 7)
    a3, d3, low3, high3 = a[:, None, :], d[:, None, :], low[:, None, :], high[:, None, :]
    at_mid = a3 + mid[..., None] * d3  # (P, 7, 3)
    below = at_mid < low3
    above = at_mid > high3
    bound = np.where(below, low3, high3)
    active = below | above
    dd = np.where(active, d3 * d3, 0.0).sum(-1)
    pull = np.where(active, d3 * (bound - a3), 0.0).sum(-1)
    t = np.where(dd > 0, pull / np.where(dd > 0, dd, 1.0), mid)
    t = np.minimum(np.maximum(t, edges[:, :-1]), edges[:, 1:])  # np.clip's values, see _into_unit
    at_t = a3 + t[..., None] * d3
    excess = np.maximum(np.maximum(low3 - at_t, at_t - high3), 0.0)
    gap = np.square(excess).sum(-1).min(-1)  # (P,)
    return (gap <= 0.0) | (gap < reach * reach)

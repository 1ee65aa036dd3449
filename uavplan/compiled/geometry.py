"""The compiled engine's geometry: ``SegmentChecker`` and ``PointField`` with their hot methods
run by the kernels of ``_segments`` and ``_points`` (the same answers, the same bits).

The segment test runs segment by segment in one kernel call: the broad phase (every obstacle
below ``GRID_MIN``, the numpy checker's grid from it on), the end-distance certificate, the
bounding sphere and box, and the exact tests of spheres, cylinders and boxes, stopping at a
segment's first hit. Two pair tests stay numpy's and are handed back by the kernel: the rim tori
(their candidates are LAPACK's eigenvalues, whose bits a kernel cannot promise) and prisms
(``uavplan.compiled.prisms``, on the world's ``CompiledPrisms``). The ground is the
geometry's terrain: a compiled world holds a ``uavplan.compiled.terrain.CompiledTerrain``.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from uavplan import geometry
from uavplan.compiled import _points, _segments, as_rows
from uavplan.compiled import prisms as compiled_prisms
from uavplan.compiled.prisms import CompiledPrisms
from uavplan.geometry import SPLIT_MIN, PointField, SegmentChecker, Space

_NO_DISTANCES = np.zeros((1, 0))  # no distances known
_NO_GRID = np.zeros(1, dtype=np.int64)


class CompiledSegmentChecker(SegmentChecker):
    """``SegmentChecker`` whose ``obstacles_free`` runs compiled (``free`` is numpy's, which
    calls it, then the ground's test, compiled in a compiled world's ``CompiledTerrain``);
    ``collide_each`` (not on the search's path) stays numpy's."""

    def __init__(self, space: Space):
        super().__init__(space)
        self._prisms = CompiledPrisms.of(self.prisms)
        c, b, s = self.cylinders, self.boxes, _segments
        # The world in four arrays: the kernel's dispatch costs about as much per argument as
        # a numpy call, so it takes few (their columns: uavplan.compiled._segments).
        table = np.zeros((self.obstacle_count, s.OBSTACLE_COLUMNS))
        table[:, s.CENTER : s.CENTER + 3] = self.bound_centers
        table[:, s.BOUND2] = self.bound_radii2
        table[:, s.EXACT2] = self.exact_radii2
        table[:, s.BOX_LOW : s.BOX_LOW + 3] = self.box_low
        table[:, s.BOX_HIGH : s.BOX_HIGH + 3] = self.box_high
        first_box = self.sphere_count + self.cylinder_count
        cylinders = table[self.sphere_count : first_box, s.SHAPE :]
        cylinders[:, :2] = c.centers.reshape(-1, 2)
        cylinders[:, 2:6] = np.column_stack([c.radii, c.z_min, c.z_max, self.cylinder_reach2])
        boxes = table[first_box : self.first_prism, s.SHAPE :]
        boxes[:, :3], boxes[:, 3:6] = b.mins, b.maxs
        low, high = self.box_planes  # (3, B, S) each
        slabs = low.shape[2]
        for slab in range(slabs):
            base = s.PLANES - s.SHAPE + 6 * slab
            boxes[:, base : base + 3] = low[:, :, slab].T
            boxes[:, base + 3 : base + 6] = high[:, :, slab].T
        params = np.zeros(s.ORIGIN + 3)
        params[s.DELTA] = self.delta
        params[s.OFFSET] = self.certificate_offset
        ints = np.zeros(s.INTS, dtype=np.int64)
        ints[: s.DIMS] = [self.sphere_count, self.cylinder_count, len(b.mins), len(self.prisms)]
        ints[s.SLABS] = slabs
        grid = _NO_GRID
        if self.grid is not None:
            params[s.CELL] = self.grid.cell
            params[s.ORIGIN :] = self.grid.origin
            ints[s.DIMS : s.DIMS + 3] = self.grid.dims
            ints[s.STARTS] = len(self.grid.starts)
            grid = np.concatenate([self.grid.starts, self.grid.items]).astype(np.int64)
        self._world = (table, params, ints, np.ascontiguousarray(grid))
        self._count = self.obstacle_count

    def obstacles_free(
        self,
        a: np.ndarray,
        b: np.ndarray,
        distances_a: np.ndarray | None = None,
        distances_b: np.ndarray | None = None,
    ) -> np.ndarray:
        """``SegmentChecker.obstacles_free``: (K,) True where segment a[k]→b[k] keeps the
        margin from every obstacle; ``distances_a``, ``distances_b``: (K, M) or (M,), or None."""
        a, b = as_rows(a), as_rows(b)
        if self._count == 0:
            return np.ones(len(a), dtype=bool)
        if distances_a is not None:
            side_a, side_b = as_rows(distances_a), as_rows(distances_b)
        else:
            side_a = side_b = _NO_DISTANCES
        free, tori, pairs = _segments.obstacles_free(a, b, side_a, side_b, *self._world)
        if len(tori):
            self._settle_tori(a, b, free, tori)
        if len(pairs):
            k = pairs[:, 0]
            keep = free[k]  # a torus may have settled some segments since
            if keep.any():
                k, j = k[keep], pairs[keep, 1]
                hit = compiled_prisms.pairs_hit(self._prisms, a[k], b[k] - a[k], j, self.delta)
                free[k[hit]] = False
        return free

    def _settle_tori(self, a, b, free, tori) -> None:
        """Marks not free the segments whose rim torus pair (``tori``: (T, 5) rows segment,
        centre x, y, z, major radius) numpy's quartic test finds entered."""
        k = tori[:, 0].astype(np.int64)
        d = b[k] - a[k]
        hit = geometry._pairs_enter_tori(
            a[k], d, np.ascontiguousarray(tori[:, 1:4]), tori[:, 4].copy(), self.delta
        )
        free[k[hit]] = False


class CompiledPointField(PointField):
    """``PointField`` whose ``signed_distances`` and ``normals`` run compiled (prisms: numpy's)."""

    def __init__(self, space: Space):
        super().__init__(space)
        self._prisms = CompiledPrisms.of(self.prisms)
        contiguous = np.ascontiguousarray
        self._centers = contiguous(self.centers, dtype=np.float64).reshape(-1, 3)
        self._mixing = contiguous(self.mixing, dtype=np.float64).reshape(-1, 3, 3)
        self._half = contiguous(self.half, dtype=np.float64).reshape(-1, 3)
        self._counts = np.array(self._kinds, dtype=np.int64)
        self._geometry = geometry.geometry_of(space)
        self.obstacle_columns = self.first_prism + len(self.prisms)  # M

    @cached_property
    def kernel_space(self) -> tuple:
        """The sampling and steering kernels' arguments for this world's obstacles and ground
        (``uavplan.compiled.sampling.space_of``), built once."""
        from uavplan.compiled.sampling import space_of

        return space_of(self, self._geometry)

    def signed_distances(self, points: np.ndarray) -> np.ndarray:
        """``PointField.signed_distances``: (N, M) for the (N, 3) points."""
        if len(self.prisms):  # the prisms' columns after the rest, as numpy's field has them
            p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
            prisms = compiled_prisms.signed_distances(self._prisms, p)
            if len(self.half) == 0:
                return prisms
            return np.concatenate([self._analytic_distances(p), prisms], axis=1)
        return self._analytic_distances(points)

    def _analytic_distances(self, p: np.ndarray) -> np.ndarray:
        """(N, M') signed distances to the spheres, cylinders and boxes, for (N, 3) points: the
        formula numpy's field would take for these points, compiled."""
        p = as_rows(p)
        if len(self._half) == 0:
            return np.zeros((len(p), 0))
        if self._one_kind or len(p) * len(self._half) >= SPLIT_MIN:
            return _points.split_distances(p, self._centers, self._half, self._counts)
        return _points.general_distances(p, self._centers, self._mixing, self._half)

    def normals(self, point: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
        """``PointField.normals``: (K, 3) outward unit normals at one (3,) point. A (K, 3)
        point per obstacle (the corridor's certification, once per plan) is numpy's."""
        if np.ndim(point) > 1:
            return super().normals(point, obstacles)
        obstacles = np.asarray(obstacles, dtype=np.int64).reshape(-1)
        if len(self.prisms) and (obstacles >= self.first_prism).any():
            point = np.ascontiguousarray(np.asarray(point, dtype=np.float64).reshape(3))
            out = np.empty((len(obstacles), 3))
            prism = obstacles >= self.first_prism
            out[prism] = compiled_prisms.normals(
                self._prisms, point, obstacles[prism] - self.first_prism
            )
            if not prism.all():
                out[~prism] = self.normals(point, obstacles[~prism])
            return out
        point = np.ascontiguousarray(np.asarray(point, dtype=np.float64).reshape(3))
        return _points.normals(point, obstacles, self._centers, self._mixing, self._half)


def warm_up() -> None:
    """Compile (or load from the cache) every kernel of this module, on a world of one sphere,
    one cylinder and one box: each kernel has one signature, so later worlds reuse them."""
    from uavplan.geometry import Boxes, Cylinders, Geometry, Spheres

    world = Geometry(
        np.zeros(3),
        np.full(3, 10.0),
        0.5,
        10.0,
        spheres=Spheres(np.full((1, 3), 2.0), np.ones(1)),
        cylinders=Cylinders(np.full((1, 2), 5.0), np.ones(1), np.zeros(1), np.full(1, 3.0)),
        boxes=Boxes(np.full((1, 3), 7.0), np.full((1, 3), 8.0)),
        engine="compiled",
    )
    points = np.array([[0.5, 0.5, 0.5], [9.5, 9.5, 9.5]])
    field, checker = world.point_field, world.segment_checker
    distances = field.signed_distances(points)  # the general formula (few pairs)
    field.signed_distances(np.zeros((SPLIT_MIN, 3)))  # the kind-by-kind one
    field.normals(points[0], np.arange(3))
    checker.free(points[:1], points[1:], distances[:1], distances[1:])

"""The compiled engine's geometry: ``SegmentChecker`` and ``PointField`` with their hot methods
run by the kernels of ``_segments`` and ``_points`` (the same answers, the same bits).

The segment test runs segment by segment in one kernel call: the broad phase (every obstacle
below ``GRID_MIN``, the numpy checker's grid from it on), the end-distance certificate, the
bounding sphere and box, and the exact tests of spheres, cylinders and boxes, stopping at a
segment's first hit. Two pair tests stay numpy's and are handed back by the kernel: the rim tori
(their candidates are LAPACK's eigenvalues, whose bits a kernel cannot promise) and prisms
(``uavplan.compiled.prisms.pairs_hit`` when that module exists, else ``uavplan.prisms``).
Terrain likewise: ``uavplan.compiled.terrain.segments_clear``, else ``Terrain.segments_clear``.
"""

from __future__ import annotations

import numpy as np

from uavplan import geometry
from uavplan.compiled import _points, _segments
from uavplan.geometry import SPLIT_MIN, PointField, SegmentChecker, Space

try:  # the compiled prism test, once its module lands
    from uavplan.compiled.prisms import pairs_hit as _prisms_hit
except ImportError:
    from uavplan.prisms import pairs_hit as _prisms_hit

try:  # the compiled terrain test, once its module lands
    from uavplan.compiled.terrain import segments_clear as _terrain_clear
except ImportError:

    def _terrain_clear(terrain, a, b, scale):
        return terrain.segments_clear(a, b, scale)


def _rows(values) -> np.ndarray:
    """``values`` as a float64 C-contiguous (K, 3) array (one kernel signature)."""
    return np.ascontiguousarray(np.asarray(values, dtype=np.float64).reshape(-1, 3))


_NO_DISTANCES = np.zeros((1, 1))
_NO_GRID = (np.zeros(3), 0.0, np.ones(3, dtype=np.int64), np.zeros(1, dtype=np.int64))


class CompiledSegmentChecker(SegmentChecker):
    """``SegmentChecker`` whose ``free`` and ``obstacles_free`` run compiled; ``collide_each``
    (not on the search's path) stays numpy's."""

    def __init__(self, space: Space):
        super().__init__(space)
        c, b = self.cylinders, self.boxes
        self._counts = np.array(
            [self.sphere_count, self.cylinder_count, len(b.mins), len(self.prisms)], dtype=np.int64
        )
        contiguous = np.ascontiguousarray
        self._arrays = (
            contiguous(self.bound_centers, dtype=np.float64).reshape(-1, 3),
            contiguous(self.bound_radii2, dtype=np.float64),
            contiguous(self.exact_radii2, dtype=np.float64),
            contiguous(self.box_low, dtype=np.float64).reshape(-1, 3),
            contiguous(self.box_high, dtype=np.float64).reshape(-1, 3),
            self._counts,
            contiguous(c.centers, dtype=np.float64).reshape(-1, 2),
            contiguous(c.radii, dtype=np.float64),
            contiguous(np.column_stack([c.z_min, c.z_max]), dtype=np.float64).reshape(-1, 2),
            contiguous(self.cylinder_reach2, dtype=np.float64),
            contiguous(self.box_planes[0], dtype=np.float64),
            contiguous(self.box_planes[1], dtype=np.float64),
            contiguous(b.mins, dtype=np.float64).reshape(-1, 3),
            contiguous(b.maxs, dtype=np.float64).reshape(-1, 3),
            float(self.delta),
        )
        grid = self.grid
        if grid is None:
            self._grid = _NO_GRID
        else:
            self._grid = (
                contiguous(grid.origin, dtype=np.float64),
                float(grid.cell),
                contiguous(grid.dims, dtype=np.int64),
                contiguous(grid.starts, dtype=np.int64),
            )
            self._grid_items = contiguous(grid.items, dtype=np.int64)

    def free(
        self,
        a: np.ndarray,
        b: np.ndarray,
        distances_a: np.ndarray | None = None,
        distances_b: np.ndarray | None = None,
    ) -> np.ndarray:
        """``SegmentChecker.free``: (K,) True where segment a[k]→b[k] keeps the margin from
        every obstacle and, with terrain, the clearance above the ground."""
        a, b = _rows(a), _rows(b)
        free = self.obstacles_free(a, b, distances_a, distances_b)
        if self.terrain is not None and free.any():
            rows = np.flatnonzero(free)
            free[rows] = _terrain_clear(self.terrain, a[rows], b[rows], self.scale)
        return free

    def obstacles_free(
        self,
        a: np.ndarray,
        b: np.ndarray,
        distances_a: np.ndarray | None = None,
        distances_b: np.ndarray | None = None,
    ) -> np.ndarray:
        """``SegmentChecker.obstacles_free``: (K,) True where segment a[k]→b[k] keeps the
        margin from every obstacle; ``distances_a``, ``distances_b``: (K, M) or (M,), or None."""
        a, b = _rows(a), _rows(b)
        if self.obstacle_count == 0:
            return np.ones(len(a), dtype=bool)
        use = distances_a is not None
        if use:
            sides = [
                np.ascontiguousarray(
                    np.asarray(side, dtype=np.float64).reshape(-1, self.obstacle_count)
                )
                for side in (distances_a, distances_b)
            ]
        else:
            sides = [_NO_DISTANCES, _NO_DISTANCES]
        origin, cell, dims, starts = self._grid
        items = self._grid_items if self.grid is not None else starts
        free, tori, pairs = _segments.obstacles_free(
            a,
            b,
            sides[0],
            sides[1],
            use,
            float(self.certificate_offset),
            *self._arrays,
            origin,
            cell,
            dims,
            starts,
            items,
        )
        if len(tori):
            self._settle_tori(a, b, free, tori)
        if len(pairs):
            k = pairs[:, 0]
            keep = free[k]  # a torus may have settled some segments since
            if keep.any():
                k, j = k[keep], pairs[keep, 1]
                hit = _prisms_hit(self.prisms, a[k], b[k] - a[k], j, self.delta)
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
        contiguous = np.ascontiguousarray
        self._centers = contiguous(self.centers, dtype=np.float64).reshape(-1, 3)
        self._mixing = contiguous(self.mixing, dtype=np.float64).reshape(-1, 3, 3)
        self._half = contiguous(self.half, dtype=np.float64).reshape(-1, 3)
        self._counts = np.array(self._kinds, dtype=np.int64)

    def _analytic_distances(self, p: np.ndarray) -> np.ndarray:
        """(N, M') signed distances to the spheres, cylinders and boxes, for (N, 3) points: the
        formula numpy's field would take for these points, compiled."""
        p = _rows(p)
        if len(self._half) == 0:
            return np.zeros((len(p), 0))
        if self._one_kind or len(p) * len(self._half) >= SPLIT_MIN:
            return _points.split_distances(p, self._centers, self._half, self._counts)
        return _points.general_distances(p, self._centers, self._mixing, self._half)

    def normals(self, point: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
        """``PointField.normals``: (K, 3) outward unit normals at one (3,) point."""
        obstacles = np.asarray(obstacles, dtype=np.int64).reshape(-1)
        if len(self.prisms) and (obstacles >= self.first_prism).any():
            return super().normals(point, obstacles)  # its non-prism part comes back here
        point = np.ascontiguousarray(np.asarray(point, dtype=np.float64).reshape(3))
        return _points.normals(point, obstacles, self._centers, self._mixing, self._half)

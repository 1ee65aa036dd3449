"""Kernels of ``PointField``: signed distances of points to spheres, cylinders and boxes (the
general mixing formula and the kind-by-kind one, each exactly as numpy evaluates it) and the
outward normals (``PointField.normals``), in numpy's order of operations.
"""

from __future__ import annotations

import math

import numpy as np

from uavplan.compiled import jit
from uavplan.compiled._segments import _maximum, _minimum


@jit
def general_distances(points, centers, mixing, half):
    """``PointField._general_distances``: (N, M) for (N, 3) points, (M, 3) centres, (M, 3, 3)
    mixing and (M, 3) half-extents."""
    count = points.shape[0]
    obstacles = centers.shape[0]
    out = np.empty((count, obstacles))
    q = np.empty(3)
    for n in range(count):
        for m in range(obstacles):
            s0 = points[n, 0] - centers[m, 0]
            s1 = points[n, 1] - centers[m, 1]
            s2 = points[n, 2] - centers[m, 2]
            s0 *= s0
            s1 *= s1
            s2 *= s2
            for k in range(3):
                q[k] = (
                    math.sqrt(s0 * mixing[m, 0, k] + s1 * mixing[m, 1, k] + s2 * mixing[m, 2, k])
                    - half[m, k]
                )
            p0 = _maximum(q[0], 0.0)
            p1 = _maximum(q[1], 0.0)
            p2 = _maximum(q[2], 0.0)
            out[n, m] = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2) + _minimum(
                _maximum(_maximum(q[0], q[1]), q[2]), 0.0
            )
    return out


@jit
def kind_distance(s0, s1, s2, m, spheres, first_box, half):
    """Obstacle m's signed distance from the squared offsets (s0, s1, s2) of a point from its
    centre, by its kind's formula (``PointField._split_distances``): spheres below
    ``spheres``, cylinders below ``first_box``, then boxes."""
    if m < spheres:
        q0 = math.sqrt(s0 + s1 + s2) - half[m, 0]
        p0 = _maximum(q0, 0.0)
        return math.sqrt(p0 * p0) + _minimum(q0, 0.0)
    if m < first_box:
        q0 = math.sqrt(s0 + s1) - half[m, 0]
        q1 = math.sqrt(s2) - half[m, 1]
        p0 = _maximum(q0, 0.0)
        p1 = _maximum(q1, 0.0)
        return math.sqrt(p0 * p0 + p1 * p1) + _minimum(_maximum(q0, q1), 0.0)
    q0 = math.sqrt(s0) - half[m, 0]
    q1 = math.sqrt(s1) - half[m, 1]
    q2 = math.sqrt(s2) - half[m, 2]
    p0 = _maximum(q0, 0.0)
    p1 = _maximum(q1, 0.0)
    p2 = _maximum(q2, 0.0)
    return math.sqrt(p0 * p0 + p1 * p1 + p2 * p2) + _minimum(_maximum(_maximum(q0, q1), q2), 0.0)


@jit
def split_distances(points, centers, half, counts):
    """``PointField._split_distances``: (N, M) kind by kind; ``counts``: (spheres, cylinders,
    boxes)."""
    count = points.shape[0]
    spheres = counts[0]
    first_box = spheres + counts[1]
    obstacles = first_box + counts[2]
    out = np.empty((count, obstacles))
    for n in range(count):
        for m in range(obstacles):
            s0 = points[n, 0] - centers[m, 0]
            s1 = points[n, 1] - centers[m, 1]
            s2 = points[n, 2] - centers[m, 2]
            out[n, m] = kind_distance(s0 * s0, s1 * s1, s2 * s2, m, spheres, first_box, half)
    return out


@jit
def normals(point, obstacles, centers, mixing, half):
    """``PointField.normals`` for one (3,) point and (K,) int64 obstacle indices (spheres,
    cylinders and boxes): (K, 3). The einsums' orders: over j of "kj,kjm->km" (a strided
    axis) (x0 + x1) + x2; over m of "kjm,km->kj" and "kj,kj->k" (contiguous) (x0 + x2) + x1."""
    out = np.empty((obstacles.shape[0], 3))
    offset = np.empty(3)
    root = np.empty(3)
    q = np.empty(3)
    per_root = np.empty(3)
    gradient = np.empty(3)
    for i in range(obstacles.shape[0]):
        m = obstacles[i]
        for j in range(3):
            offset[j] = point[j] - centers[m, j]
        o0 = offset[0] * offset[0]
        o1 = offset[1] * offset[1]
        o2 = offset[2] * offset[2]
        for c in range(3):
            root[c] = math.sqrt(o0 * mixing[m, 0, c] + o1 * mixing[m, 1, c] + o2 * mixing[m, 2, c])
            q[c] = root[c] - half[m, c]
        largest = _maximum(_maximum(q[0], q[1]), q[2])
        for c in range(3):
            if largest > 0:
                weight = _maximum(q[c], 0.0)
            else:
                weight = 1.0 if q[c] == largest else 0.0
            per_root[c] = weight / root[c] if root[c] > 0 else 0.0
        for j in range(3):
            total = (mixing[m, j, 0] * per_root[0] + mixing[m, j, 2] * per_root[2]) + mixing[
                m, j, 1
            ] * per_root[1]
            gradient[j] = offset[j] * total
        norm = math.sqrt(
            (gradient[0] * gradient[0] + gradient[2] * gradient[2]) + gradient[1] * gradient[1]
        )
        if norm > 0:
            for j in range(3):
                out[i, j] = gradient[j] / norm
        else:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            out[i, 2] = 1.0
    return out

"""Independent checks of the swept corridor: point-to-triangle distances and dense samples."""

from __future__ import annotations

import numpy as np


def point_segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(P, K) distance from each of the (P, 3) points to each segment a[k]→b[k] ((K, 3))."""
    d = b - a
    dd = np.maximum(np.einsum("kj,kj->k", d, d), 1e-300)
    t = np.clip(np.einsum("pkj,kj->pk", points[:, None] - a[None], d) / dd, 0.0, 1.0)
    nearest = a[None] + t[..., None] * d[None]
    return np.linalg.norm(points[:, None] - nearest, axis=2)


def point_triangle_distance(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(P, K) distance from each of the (P, 3) points to each (K, 3, 3) triangle (solid)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    edges = np.minimum(
        np.minimum(point_segment_distance(points, a, b), point_segment_distance(points, b, c)),
        point_segment_distance(points, c, a),
    )
    normal = np.cross(b - a, c - a)
    area2 = np.linalg.norm(normal, axis=1)
    unit = normal / np.where(area2 > 0, area2, 1.0)[:, None]
    offset = points[:, None] - a[None]
    height = np.einsum("pkj,kj->pk", offset, unit)
    foot = points[:, None] - height[..., None] * unit[None]
    inside = np.ones(height.shape, dtype=bool)
    for p, q in ((a, b), (b, c), (c, a)):
        side = np.einsum("pkj,kj->pk", np.cross(q - p, foot - p[None]), unit)
        inside &= side >= 0
    inside &= area2[None] > 0
    return np.where(inside, np.abs(height), edges)


def dense_triangle_points(triangle: np.ndarray, count: int) -> np.ndarray:
    """(M, 3) points of a barycentric grid with ``count`` steps per side of a (3, 3) triangle."""
    i, j = np.meshgrid(np.arange(count + 1), np.arange(count + 1), indexing="ij")
    keep = i + j <= count
    u, v = i[keep] / count, j[keep] / count
    return (
        triangle[0]
        + u[:, None] * (triangle[1] - triangle[0])
        + v[:, None] * (triangle[2] - triangle[0])
    )

"""The pruning stage (paper section 4.5) and polyline measures used by the later stages.

Pruning itself is ``uavplan.polyline.prune_path`` (shared with the planners that prune their
own incumbents); the stage's entry point is ``prune_within_limits``, which puts path points back
where a shortcut would break the yaw or pitch limits.
"""

from __future__ import annotations

import numpy as np

from uavplan.geometry import clearance
from uavplan.kinematics import KinematicLimits, path_within
from uavplan.polyline import drop_repeated_points, path_length, prune_path, sample_polyline
from uavplan.postprocess.constraints import check_path
from uavplan.world import World

__all__ = [
    "drop_repeated_points",
    "format_point",
    "min_clearance_along",
    "path_length",
    "prune_path",
    "prune_within_limits",
    "sample_polyline",
    "subsequence_indices",
]


# Accuracy of the least-clearance measure, as a multiple of world.scale (1 mm in a 10 m world).
CLEARANCE_TOLERANCE_PER_SCALE = 1e-4


def min_clearance_along(world: World, path: np.ndarray, tolerance: float | None = None) -> float:
    """Least clearance (signed distance − margin) along an (N, 3) polyline, in metres.

    The true least clearance lies in [value − tolerance, value] (tolerance defaults to
    1e-4 · world.scale). Branch and bound on the legs: clearance is 1-Lipschitz, so along a
    piece of length h whose ends have clearance a and b it is at least (a + b − h) / 2; pieces
    whose bound could still beat the best value found by more than the tolerance are halved.
    +inf in a world with no obstacles.
    """
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    tolerance = CLEARANCE_TOLERANCE_PER_SCALE * world.scale if tolerance is None else tolerance
    values = clearance(world, path)
    best = float(values.min(initial=np.inf))
    if not np.isfinite(best) or len(path) < 2:
        return best
    starts, ends = path[:-1], path[1:]
    start_values, end_values = values[:-1], values[1:]
    while len(starts):
        bound = 0.5 * (start_values + end_values - np.linalg.norm(ends - starts, axis=1))
        open_ = bound < best - tolerance
        starts, ends = starts[open_], ends[open_]
        start_values, end_values = start_values[open_], end_values[open_]
        if not len(starts):
            break
        middles = 0.5 * (starts + ends)
        middle_values = clearance(world, middles)
        best = min(best, float(middle_values.min()))
        starts, ends = np.vstack([starts, middles]), np.vstack([middles, ends])
        start_values = np.concatenate([start_values, middle_values])
        end_values = np.concatenate([middle_values, end_values])
    return best


def prune_within_limits(
    world: World, path: np.ndarray, limits: KinematicLimits
) -> tuple[np.ndarray, tuple[str, ...]]:
    """The pruned (K, 3) ``path``, with path points put back where a shortcut breaks the limits.

    A jump can turn or pitch more sharply than the legs it replaces. Where a turn or a leg of
    the pruned path breaks a yaw, climb or descent limit, every point of ``path`` between the
    kept points on either side of it is put back (those legs are the input's own, so free), as
    long as that stretch of ``path`` keeps the limits itself; the kept points next to it are
    then checked again, until nothing changes. So the result keeps the limits wherever
    ``path`` does. Returns the pruned path and a note per stretch put back.
    """
    path = drop_repeated_points(path)
    pruned = prune_path(world, path)
    if limits.unlimited or len(pruned) < 3 or path_within(pruned, limits):
        return pruned, ()
    kept = np.zeros(len(path), dtype=bool)
    kept[subsequence_indices(pruned, path)] = True
    restored: list[tuple[int, int]] = []
    while True:
        index = np.flatnonzero(kept)
        grown = False
        for violation in check_path(path[index], limits).violations:
            k = violation.index
            low, high = (
                (index[k - 1], index[k + 1]) if violation.kind == "yaw" else index[k : k + 2]
            )
            stretch = path[low : high + 1]
            if kept[low : high + 1].all() or not path_within(stretch, limits):
                continue  # the input's own legs already, or the input breaks the limits here
            kept[low : high + 1] = True
            restored.append((int(low), int(high)))
            grown = True
        if not grown:
            break
    notes = tuple(
        f"prune: points {low}-{high} of the path put back between "
        f"{format_point(path[low])} and {format_point(path[high])}: the shortcut broke the "
        "yaw/climb/descent limits"
        for low, high in _merged(restored)
    )
    return path[kept].copy(), notes


def subsequence_indices(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """(K,) indices into the (N, 3) ``path`` of the (K, 3) ``points``, taken from it in order
    (bit-for-bit copies, as pruning keeps them)."""
    found: list[int] = []
    at = 0
    for point in points:
        while not np.array_equal(path[at], point):
            at += 1
        found.append(at)
        at += 1
    return np.array(found, dtype=int)


def _merged(spans: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Overlapping (low, high) index spans joined, in order."""
    joined: list[list[int]] = []
    for low, high in sorted(spans):
        if joined and low <= joined[-1][1]:
            joined[-1][1] = max(joined[-1][1], high)
        else:
            joined.append([low, high])
    return [(low, high) for low, high in joined]


def format_point(point: np.ndarray) -> str:
    """``(x, y, z)`` in millimetres, for notes."""
    return "(" + ", ".join(f"{v:.3f}" for v in point) + ")"

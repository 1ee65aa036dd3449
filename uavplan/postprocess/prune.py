"""The pruning stage (paper section 4.5) and polyline measures used by the later stages.

Pruning itself is ``uavplan.polyline.prune_path`` (shared with the planners that prune their
own incumbents); it is re-exported here as the stage's entry point.
"""

from __future__ import annotations

import numpy as np

from uavplan.geometry import clearance
from uavplan.polyline import drop_repeated_points, path_length, prune_path, sample_polyline
from uavplan.world import World

__all__ = [
    "drop_repeated_points",
    "min_clearance_along",
    "path_length",
    "prune_path",
    "sample_polyline",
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

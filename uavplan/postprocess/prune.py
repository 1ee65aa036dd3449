"""Triangle-inequality pruning of a collision-free path (paper section 4.5).

From the last kept point, jump straight to the farthest later point it can see — the segment
between them keeps the world's margin from every obstacle, by the exact closed-form test — and
drop the points between. By the triangle inequality the straight jump is never longer than the
stretch of path it replaces, so the pruned path is never longer than the input; every kept leg
was tested, so it is never invalid. The exact start and goal are kept.
"""

from __future__ import annotations

import numpy as np

from uavplan.geometry import clearance, segments_free
from uavplan.world import World


def drop_repeated_points(path: np.ndarray) -> np.ndarray:
    """The (N, 3) path without consecutive repeats (zero-length legs); the ends are kept."""
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    if len(path) < 2:
        return path.copy()
    moves = np.any(path[1:] != path[:-1], axis=1)
    keep = np.concatenate([[True], moves])
    kept = path[keep]
    if len(kept) == 1:  # every point the same: keep both ends of the "path"
        return path[[0, -1]].copy()
    kept[-1] = path[-1]
    return kept


def prune_path(world: World, path: np.ndarray) -> np.ndarray:
    """The (K, 3) pruned path, K ≤ N, of a collision-free (N, 3) path; first and last kept exact.

    Each step is one batched exact segment test from the last kept point to every later point,
    so a path of N points with K kept costs K vectorised calls, not N² single tests.
    """
    path = drop_repeated_points(path)
    if len(path) <= 2:
        return path.copy()
    kept = [0]
    here = 0
    last = len(path) - 1
    while here < last:
        later = path[here + 1 :]
        visible = segments_free(world, np.broadcast_to(path[here], later.shape), later)
        # The next point of the path is always visible from here (its leg is part of the input);
        # should rounding ever say otherwise, stepping to it keeps the input's own leg.
        seen = np.flatnonzero(visible)
        here = here + 1 + (int(seen[-1]) if len(seen) else 0)
        kept.append(here)
    return path[kept].copy()


def path_length(path: np.ndarray) -> float:
    """Total length in metres of an (N, 3) polyline."""
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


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


def sample_polyline(path: np.ndarray, spacing: float) -> np.ndarray:
    """(M, 3) points along an (N, 3) polyline, no farther apart than ``spacing``; every vertex
    kept, so the sampled polyline is the same curve."""
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    if len(path) < 2:
        return path.copy()
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    pieces = np.maximum(np.ceil(lengths / spacing).astype(int), 1)
    leg = np.repeat(np.arange(len(lengths)), pieces)
    first = np.repeat(np.cumsum(pieces) - pieces, pieces)
    fraction = (np.arange(pieces.sum()) - first) / np.repeat(pieces, pieces)
    points = path[leg] + fraction[:, None] * (path[leg + 1] - path[leg])
    return np.vstack([points, path[-1:]])

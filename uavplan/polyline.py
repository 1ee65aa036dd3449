"""Polylines in a world: length, repeated points, even sampling and triangle-inequality pruning
(section 4.5).

Pruning: from the last kept point, jump straight to the farthest later point it can see — the
segment between them keeps the world's margin from every obstacle, by the exact closed-form
test — and drop the points between. By the triangle inequality the straight jump is never
longer than the stretch of path it replaces, so the pruned path is never longer than the input;
every kept leg was tested, so it is never invalid. The exact start and goal are kept.

Shared by the planners that prune their own incumbents (baifr) and the post-processing stage.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from uavplan.geometry import segments_free
from uavplan.world import World

# A batched segment test: (K,) True where a[k]→b[k] ((K, 3) each) keeps the margin. The
# planners pass their motion validator's (``MotionValidator.free``), so its counts see every test.
SegmentTest = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _world_test(world: World) -> SegmentTest:
    return lambda a, b: segments_free(world, a, b)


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


# Up to this many point pairs, one batched test of every pair costs less than one call per
# kept point: a call's fixed cost is that of a few dozen segments.
_ALL_PAIRS_LIMIT = 66  # a path of 12 points


def prune_path(world: World, path: np.ndarray, free: SegmentTest | None = None) -> np.ndarray:
    """The (K, 3) pruned path, K ≤ N, of a collision-free (N, 3) path; first and last kept exact.
    ``free``: the segment test (default: ``world``'s).

    A short path tests all its point pairs in one batched call; a longer one makes batched calls
    per kept point, from it to the later points in chunks from the far end until one chunk
    sees any (most jumps are long, so one or two calls), not N² single tests. Either way each
    jump goes to the farthest point visible.
    """
    free = free or _world_test(world)
    path = drop_repeated_points(path)
    count = len(path)
    if count <= 2:
        return path.copy()
    if count * (count - 1) // 2 <= _ALL_PAIRS_LIMIT:
        order = np.arange(count)
        rows, columns = np.nonzero(order[:, None] < order)  # every pair i < j
        visible = np.zeros((count, count), dtype=bool)
        visible[rows, columns] = free(path[rows], path[columns])

        def sight(here: int) -> np.ndarray:
            return visible[here, here + 1 :]
    else:

        def sight(here: int) -> np.ndarray:
            # Only the farthest visible point matters: the later points are tested in chunks
            # from the far end, and the first chunk that sees any holds it.
            stop = count
            while stop > here + 1:
                begin = max(here + 1, stop - _SIGHT_CHUNK)
                later = path[begin:stop]
                seen = free(np.broadcast_to(path[here], later.shape), later)
                if seen.any():
                    visible = np.zeros(count - here - 1, dtype=bool)
                    visible[begin - here - 1 : stop - here - 1] = seen
                    return visible
                stop = begin
            return np.zeros(count - here - 1, dtype=bool)

    kept = [0]
    here = 0
    while here < count - 1:
        # The next point of the path is always visible from here (its leg is part of the input);
        # should rounding ever say otherwise, stepping to it keeps the input's own leg.
        seen = np.flatnonzero(sight(here))
        here = here + 1 + (int(seen[-1]) if len(seen) else 0)
        kept.append(here)
    return path[kept].copy()


# A long path's points are tested for sight this many at a time, from its far end. A call's
# fixed cost is that of dozens of segments: with 64, a densified first path of 30-45 points
# (baifr's dense prune) takes one call per kept point (with 16: 1.6), 20-35% less time.
_SIGHT_CHUNK = 64


def path_length(path: np.ndarray) -> float:
    """Total length in metres of an (N, 3) polyline."""
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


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


def shorten_path(
    world: World,
    path: np.ndarray,
    sweeps: int,
    pull: float = 0.5,
    free: SegmentTest | None = None,
) -> np.ndarray:
    """(N, 3) ``path`` shortened by moving its interior vertices, first and last kept exact.
    ``free``: the segment test (default: ``world``'s).

    Each sweep pulls every interior vertex ``pull`` of the way toward the midpoint of its two
    neighbours (which shortens its two legs, by the triangle inequality) where both new legs
    are free, then at a quarter of that where they are not. Vertices of one parity move
    together: their legs are disjoint, so one batched segment test decides them all. Stops
    after ``sweeps`` sweeps or when no vertex moves.
    """
    free = free or _world_test(world)
    path = np.array(path, dtype=float)
    count = len(path)
    for _ in range(sweeps):
        moved = False
        for parity in (1, 2):
            index = np.arange(parity, count - 1, 2)
            for share in (pull, 0.25 * pull):
                if len(index) == 0:
                    break
                before, after = path[index - 1], path[index + 1]
                candidate = path[index] + share * (0.5 * (before + after) - path[index])
                legs = free(np.vstack([before, candidate]), np.vstack([candidate, after]))
                ok = legs[: len(index)] & legs[len(index) :]
                path[index[ok]] = candidate[ok]
                moved |= bool(ok.any())
                index = index[~ok]
        if not moved:
            break
    return path

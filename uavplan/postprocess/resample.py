"""Resample a dense collision-free curve into waypoints whose straight legs are collision-free.

The vehicle flies straight legs between waypoints, not the curve (user needs 14-15), so every
leg is checked with the exact segment test, margin included. Waypoints are placed at equal arc
length along the curve (a dense (M, 3) polyline), no farther apart than ``spacing``, or as many
as ``max_waypoints`` allows. A leg that cuts into an obstacle gets the curve point nearest its
middle put back, and so on until it is free. That always ends: a leg between two neighbouring
curve points is a piece of the curve, which is free.

With ``adaptive``, a waypoint is dropped where the leg arriving at it (from the last kept
waypoint) and the leg leaving it are collinear within ``collinear_tolerance_deg`` and the merged
leg stays free, so straight stretches need few waypoints. Merged legs may exceed ``spacing``.

``anchors`` are curve points that must be waypoints (the corners a smoothed curve keeps sharp:
a leg that cut such a corner would turn and pitch differently from it). The curve is then cut
at them and each piece into the fewest equal legs no longer than the spacing; merging keeps them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavplan.geometry import segments_free
from uavplan.postprocess.prune import drop_repeated_points, prune_path, subsequence_indices
from uavplan.world import World

# Default waypoint spacing, as a multiple of world.scale (1 m in the paper's 10 m world).
SPACING_PER_SCALE = 0.1
DEFAULT_COLLINEAR_TOLERANCE_DEG = 1.0


@dataclass(frozen=True, eq=False)
class ResampleResult:
    """``waypoints`` (W, 3) from the curve's exact first point to its exact last one.

    ``spacing``: the length of the equal arc-length legs the curve was cut into (metres; at most
    the spacing asked, wider only when needed for ``max_waypoints``).
    ``restored_points``: curve points put back into legs that cut into an obstacle.
    ``merged_points``: waypoints dropped on straight stretches (adaptive).
    ``arc`` (W,): each waypoint's arc length along the curve (metres from its start).
    """

    waypoints: np.ndarray
    spacing: float
    restored_points: int
    merged_points: int
    notes: tuple[str, ...]
    arc: np.ndarray


@dataclass(frozen=True, eq=False)
class _Curve:
    """A dense polyline ``points`` (M, 3) with arc length ``arc`` (M,), strictly increasing."""

    points: np.ndarray
    arc: np.ndarray

    @property
    def length(self) -> float:
        return float(self.arc[-1])


def resample_curve(
    world: World,
    curve: np.ndarray,
    *,
    spacing: float | None = None,
    max_waypoints: int | None = None,
    adaptive: bool = False,
    collinear_tolerance_deg: float = DEFAULT_COLLINEAR_TOLERANCE_DEG,
    anchors: tuple[int, ...] = (),
) -> ResampleResult:
    """Waypoints along a collision-free (M, 3) polyline ``curve``; the legs between them free.

    ``spacing`` (metres) defaults to 0.1 · world.scale, or, when only ``max_waypoints`` is
    given, to the curve length / (max_waypoints − 1). The curve is cut into the fewest equal
    arc-length legs no longer than the spacing (``ResampleResult.spacing`` is their length).
    With ``max_waypoints``, when the waypoints (after restoring and merging) would be too many,
    the number of equal legs is bisected down to the most that fit. The fallback, and the
    fewest waypoints tried, is the pruning rule run over the curve's points (from each kept
    point, the farthest one it sees); if even those are too many they are returned, with a note.
    ``anchors``: indices into ``curve`` (without repeated points) that must be waypoints.
    """
    if max_waypoints is not None and max_waypoints < 2:
        raise ValueError(f"max_waypoints must be at least 2 (start and goal), got {max_waypoints}")
    if spacing is not None and not spacing > 0:
        raise ValueError(f"spacing must be > 0, got {spacing}")
    points = drop_repeated_points(curve)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    dense = _Curve(points, arc)
    anchor_arc = np.unique(arc[np.asarray(anchors, dtype=int)]) if len(anchors) else None
    asked = spacing
    if spacing is None:
        spacing = (
            dense.length / (max_waypoints - 1)
            if max_waypoints is not None
            else SPACING_PER_SCALE * world.scale
        )

    def at(legs: int) -> ResampleResult:
        return _resample_at(world, dense, legs, adaptive, collinear_tolerance_deg, anchor_arc)

    legs = _legs_for(dense.length, spacing)
    result = at(legs)
    if max_waypoints is None or len(result.waypoints) <= max_waypoints:
        return result
    # Too many. The fewest this module knows how to make: from each kept curve point, jump to
    # the farthest curve point it sees (the pruning rule, applied to the dense curve).
    skeleton = prune_path(world, dense.points)
    skeleton_arc = dense.arc[subsequence_indices(skeleton, dense.points)]
    fewest = ResampleResult(skeleton, float(_longest_leg(skeleton)), 0, 0, (), skeleton_arc)
    if len(skeleton) > max_waypoints:
        note = (
            f"resample: max_waypoints={max_waypoints} cannot be met: the fewest waypoints found "
            f"whose legs stay clear of obstacles are {len(skeleton)}"
        )
        return _with_note(fewest, note)
    # Bisect the number of equal legs for the most that fit (0 stands for the skeleton).
    fitting, too_many, best = 0, legs, fewest
    while too_many - fitting > 1:
        middle = (fitting + too_many) // 2
        trial = at(middle)
        if len(trial.waypoints) <= max_waypoints:
            fitting, best = middle, trial
        else:
            too_many = middle
    return _with_note(best, _widened_note(asked, best.spacing, max_waypoints))


def _longest_leg(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).max())


def _legs_for(length: float, spacing: float) -> int:
    """The fewest equal legs no longer than ``spacing`` that cover ``length``."""
    return max(1, math.ceil(length / spacing - 1e-9))


def _resample_at(
    world: World,
    curve: _Curve,
    legs: int,
    adaptive: bool,
    tolerance_deg: float,
    anchor_arc: np.ndarray | None = None,
) -> ResampleResult:
    """``legs`` equal-arc legs (between anchors: pieces of legs no longer than those), colliding
    ones split by curve points, then merged if adaptive (anchors kept)."""
    spacing = curve.length / legs
    if anchor_arc is None:
        arc = np.linspace(0.0, curve.length, legs + 1)
    else:
        arc = _arc_between_anchors(curve.length, anchor_arc, spacing)
    points = _points_at(curve, arc)
    if anchor_arc is not None:  # exactly the curve's own points (interpolation may round)
        at = np.searchsorted(curve.arc, anchor_arc)
        points[np.searchsorted(arc, anchor_arc)] = curve.points[at]
    arc, points, restored = _restore_until_free(world, curve, arc, points)
    merged = 0
    if adaptive and len(points) > 2:
        fixed = np.zeros(len(points), dtype=bool)
        if anchor_arc is not None:
            fixed[np.isin(arc, anchor_arc)] = True
        keep = _merge_collinear(world, points, tolerance_deg, fixed)
        merged = len(points) - int(keep.sum())
        points, arc = points[keep], arc[keep]
    notes = ()
    if restored:
        notes = (
            f"resample: {restored} curve points put back where straight legs between waypoints "
            "cut into an obstacle",
        )
    return ResampleResult(points, float(spacing), restored, merged, notes, arc)


def _arc_between_anchors(length: float, anchor_arc: np.ndarray, spacing: float) -> np.ndarray:
    """Arc lengths of the waypoints: the anchors, and between each two (and the ends) the
    fewest equal legs no longer than ``spacing``."""
    bounds = np.unique(np.concatenate([[0.0], anchor_arc, [length]]))
    pieces = [
        np.linspace(a, b, _legs_for(b - a, spacing) + 1)[:-1]
        for a, b in zip(bounds[:-1], bounds[1:])
    ]
    return np.concatenate([*pieces, [length]])


def _points_at(curve: _Curve, arc: np.ndarray) -> np.ndarray:
    """(K, 3) points at arc lengths ``arc`` (K,) along the curve; the ends exact."""
    leg = np.clip(np.searchsorted(curve.arc, arc, side="right") - 1, 0, len(curve.arc) - 2)
    fraction = (arc - curve.arc[leg]) / (curve.arc[leg + 1] - curve.arc[leg])
    points = curve.points[leg] + fraction[:, None] * (curve.points[leg + 1] - curve.points[leg])
    points[0], points[-1] = curve.points[0], curve.points[-1]
    return points


def _restore_until_free(
    world: World, curve: _Curve, arc: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int]:
    """Put curve points back into colliding legs, nearest each leg's middle, until all are free.

    Only the legs made in the previous round are re-tested.
    """
    restored = 0
    suspect = np.ones(len(points) - 1, dtype=bool)
    while True:
        legs = np.flatnonzero(suspect)
        bad = legs[~segments_free(world, points[legs], points[legs + 1])]
        if len(bad) == 0:
            return arc, points, restored
        start, end = arc[bad], arc[bad + 1]
        first = np.searchsorted(curve.arc, start, side="right")  # first curve point after start
        last = np.searchsorted(curve.arc, end, side="left") - 1  # last curve point before end
        if np.any(first > last):
            raise RuntimeError(
                "resample: a leg inside one piece of the curve collides: the curve given is "
                "not collision-free"
            )
        middle = 0.5 * (start + end)
        pick = np.clip(np.searchsorted(curve.arc, middle), first, last)
        left = np.maximum(pick - 1, first)
        nearer_left = np.abs(curve.arc[left] - middle) < np.abs(curve.arc[pick] - middle)
        pick = np.where(nearer_left, left, pick)
        arc = np.insert(arc, bad + 1, curve.arc[pick])
        points = np.insert(points, bad + 1, curve.points[pick], axis=0)
        restored += len(pick)
        # The two legs on either side of each new point are the ones to test next.
        suspect = np.zeros(len(points) - 1, dtype=bool)
        new_index = bad + 1 + np.arange(len(bad))
        suspect[new_index - 1] = True
        suspect[new_index] = True


def _merge_collinear(
    world: World, points: np.ndarray, tolerance_deg: float, fixed: np.ndarray
) -> np.ndarray:
    """(W,) mask of the waypoints kept when those where the merged leg so far and the next leg
    are collinear within the tolerance are dropped; merged legs that would collide get their
    points back. Ends and ``fixed`` (W,) points kept."""
    cos_tolerance = math.cos(math.radians(tolerance_deg))
    rows = points.tolist()
    kept = [0]
    for i in range(1, len(rows) - 1):
        (ax, ay, az), (hx, hy, hz), (fx, fy, fz) = rows[kept[-1]], rows[i], rows[i + 1]
        incoming = (hx - ax, hy - ay, hz - az)
        outgoing = (fx - hx, fy - hy, fz - hz)
        dot = incoming[0] * outgoing[0] + incoming[1] * outgoing[1] + incoming[2] * outgoing[2]
        norms = math.hypot(*incoming) * math.hypot(*outgoing)
        if norms == 0 or dot < cos_tolerance * norms or fixed[i]:
            kept.append(i)
    kept.append(len(rows) - 1)
    kept_index = np.array(kept)
    runs = np.flatnonzero(np.diff(kept_index) > 1)
    keep = np.zeros(len(points), dtype=bool)
    keep[kept_index] = True
    if len(runs):
        free = segments_free(world, points[kept_index[runs]], points[kept_index[runs + 1]])
        for run in runs[~free]:
            keep[kept_index[run] : kept_index[run + 1]] = True
    return keep


def _with_note(result: ResampleResult, note: str) -> ResampleResult:
    return ResampleResult(
        result.waypoints,
        result.spacing,
        result.restored_points,
        result.merged_points,
        result.notes + (note,),
        result.arc,
    )


def _widened_note(asked: float | None, used: float, max_waypoints: int) -> str:
    asked_text = f"from {asked:.3g} m " if asked is not None else ""
    return (
        f"resample: spacing widened {asked_text}to {used:.3g} m to stay within "
        f"max_waypoints={max_waypoints}"
    )

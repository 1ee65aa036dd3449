"""Clamped cubic B-spline smoothing that never cuts into an obstacle (paper section 4.5).

The curve is eq. 26, P(t) = Σ P_i B_{i,k}(t), with the De Boor-Cox basis of eq. 27 (scipy's
``BSpline`` evaluates it) and a clamped knot vector, eq. 28: the first and last knots repeat
degree + 1 times, so the curve starts exactly at the start and ends exactly at the goal. The
control points are the pruned path. (The paper's example knot vector,
[0,0,0,0,0,0.3,0.7,1,1,1,1] for six control points, has one knot too many for a cubic; a clamped
cubic with n + 1 control points has n + 5 knots.) Interior knots are de Boor's averages of the
control points' chord-length parameters, so long and short legs get proportionate spans.

A spline cuts corners, and a corner cut can enter an obstacle (user needs 13). The curve is
sampled densely — every knot is a sample, and each span gets samples no farther apart than
``sample_spacing`` along its control polygon — and the polyline of samples is checked with the
exact segment test, margin included. That polyline is the output, so the check is exact for
what is output.

Repair, by corner. A cubic span lies in the convex hull of its four control points and only
deviates from the control polygon at the polygon's corners inside its window, so each failing
sample segment is blamed on the corners among its span's interior control points. Each round, every
blamed corner gets one more control point on each of its two legs, at 1/2, 1/4, 1/8 … of the
leg from the corner. Those points lie on the polygon, which therefore keeps its shape, while the
curve is pulled onto it everywhere but ever closer to the corner (the 1/2 points also keep a
corner's cut off its neighbours' half-legs). After ``max_repair_rounds`` a corner that still
fails falls back: its control point is repeated ``degree`` times, which makes the curve pass
through the corner and run exactly along the pruned polyline's legs around it — the stretch is
flown as the polyline, joined to the curve on both sides, and a note says so. If anything still
failed (it cannot: every window is then collinear), the whole pruned polyline is output instead.

A caller may ask for corners to start tighter (``start_levels``, e.g. where the waypoints taken
from the curve broke a yaw or pitch limit): the collision repair then starts from there. At a
corner at the fallback level the curve sample at the corner is the corner itself, exactly; its
index is in ``SmoothResult.anchors`` (waypoints are to be kept there, so that the flown turn is
the polyline's own).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline

from uavplan.geometry import path_free, points_free, segments_free
from uavplan.postprocess.prune import (
    drop_repeated_points,
    format_point,
    min_clearance_along,
    sample_polyline,
)
from uavplan.world import World

# Default dense-sample spacing along each span's control polygon, as a multiple of world.scale.
SAMPLE_SPACING_PER_SCALE = 0.01
DEFAULT_MAX_REPAIR_ROUNDS = 8


@dataclass(frozen=True, eq=False)
class SmoothResult:
    """The smoothed curve and how it was obtained.

    ``curve`` (M, 3): the dense polyline of curve samples, collision-free with the margin, from
    the exact start to the exact goal; ``parameters`` (M,) the spline parameter of each sample.
    ``control_points`` (C, 3) and ``knots`` (C + degree + 1,) define the final spline.
    ``repaired_corners`` / ``fallback_corners``: indices into the input polyline of corners that
    the collision repair gave extra control points / made keep the polyline. ``levels`` (N,):
    every polyline point's final repair level (0 untouched … ``fallback_level``, the polyline
    kept there); ``anchors``: indices into ``curve`` of the samples that are fallen-back corners
    (exactly). ``corner_parameters`` (N,): each polyline point's chord-length parameter.
    ``min_clearance_before`` / ``_after``: least clearance (signed distance − margin) along the
    input polyline and along the curve, sampled (see ``min_clearance_along``).
    """

    curve: np.ndarray
    parameters: np.ndarray
    control_points: np.ndarray
    knots: np.ndarray
    degree: int
    repaired_corners: tuple[int, ...]
    fallback_corners: tuple[int, ...]
    rounds: int
    used_polyline: bool
    min_clearance_before: float
    min_clearance_after: float
    notes: tuple[str, ...]
    levels: np.ndarray
    fallback_level: int
    anchors: tuple[int, ...]
    corner_parameters: np.ndarray


@dataclass(frozen=True, eq=False)
class _ControlPolygon:
    """Control points (C, 3), their chord-length parameters (C,) in [0, 1], and for each the
    polygon corner it is (−1 for leg points and the two ends)."""

    points: np.ndarray
    parameters: np.ndarray
    corner_of: np.ndarray


def smooth_path(
    world: World,
    path: np.ndarray,
    *,
    sample_spacing: float | None = None,
    max_repair_rounds: int = DEFAULT_MAX_REPAIR_ROUNDS,
    degree: int = 3,
    start_levels: np.ndarray | None = None,
) -> SmoothResult:
    """Smooth a collision-free (N, 3) polyline into a collision-free dense (M, 3) curve.

    ``sample_spacing`` defaults to 0.01 · world.scale. ``start_levels`` (N,), of the polyline
    without repeated points: the repair level each corner starts at (clipped to 0 …
    max_repair_rounds + 1, the fallback). Raises ValueError if the input polyline itself is not
    collision-free (the repair's guarantee rests on it).
    """
    if degree < 1 or max_repair_rounds < 0:
        raise ValueError("smooth_path: degree must be >= 1 and max_repair_rounds >= 0")
    polygon = drop_repeated_points(path)
    if not path_free(world, polygon):
        raise ValueError("smooth_path: the input polyline is not collision-free")
    spacing = _spacing(world, sample_spacing)
    before = min_clearance_along(world, polygon)
    fallback_level = max_repair_rounds + 1
    vertex_parameters = chord_parameters(polygon)
    levels = np.zeros(len(polygon), dtype=int)  # per corner: 0 untouched … fallback_level
    if start_levels is not None:
        levels = np.clip(np.asarray(start_levels, dtype=int), 0, fallback_level)
        levels[[0, -1]] = 0  # the ends are not corners
    started = levels.copy()
    notes: list[str] = []

    rounds = 0
    curve = None
    # Sample segments already proven free, as raw bytes of their two ends. Repairs leave the
    # curve away from the corners they touch bit-for-bit unchanged (the knots there are the
    # same), so each round only tests what moved.
    proven_free = _segment_keys(np.zeros((0, 3)), np.zeros((0, 3)))
    while True:
        control = _control_polygon(polygon, vertex_parameters, levels, degree, fallback_level)
        k = min(degree, len(control.points) - 1)
        knots = _clamped_averaged_knots(control.parameters, k)
        params = _sample_parameters(control.points, knots, k, spacing)
        samples = _evaluate(world, control.points, knots, k, params)
        _snap_fallen_corners(samples, params, polygon, vertex_parameters, levels, fallback_level)
        samples, params = _drop_repeated_samples(samples, params)
        keys = _segment_keys(samples[:-1], samples[1:])
        failing = np.zeros(len(keys), dtype=bool)
        unproven = np.flatnonzero(~np.isin(keys, proven_free))
        failing[unproven] = ~segments_free(world, samples[unproven], samples[unproven + 1])
        proven_free = np.union1d(proven_free, keys[unproven[~failing[unproven]]])
        if not failing.any():
            curve = samples
            break
        blamed = _blamed_corners(control, knots, k, params[:-1][failing])
        movable = blamed[levels[blamed] < fallback_level]
        if len(movable) == 0:
            break  # nothing left to tighten: cannot happen, but never loop forever
        levels[movable] += 1
        rounds += 1

    raised = levels > started  # by the collision repair (the caller's start levels aside)
    repaired = tuple(int(i) for i in np.flatnonzero(raised & (levels < fallback_level)))
    fallen = tuple(int(i) for i in np.flatnonzero(raised & (levels == fallback_level)))
    for i in repaired:
        notes.append(
            f"smooth: the curve cut into an obstacle near corner {i} of the polyline "
            f"{format_point(polygon[i])}; repaired in {int(levels[i])} round(s) of control "
            "points added on its legs"
        )
    for i in fallen:
        notes.append(
            f"smooth: the curve near corner {i} of the polyline {format_point(polygon[i])} "
            f"could not be kept clear in {max_repair_rounds} rounds; the polyline itself is "
            "flown there (a sharp corner)"
        )
    # Every sample segment was proven free above; bounds too (the curve lies in the control
    # points' hull, and samples are clipped), but check the points once more, cheaply.
    used_polyline = curve is None or not points_free(world, curve).all()
    if used_polyline:
        notes.append("smooth: the curve could not be kept clear; the polyline is used unsmoothed")
        curve = sample_polyline(polygon, spacing)
        control = _ControlPolygon(polygon.copy(), vertex_parameters, np.full(len(polygon), -1))
        k = 1
        knots = _clamped_averaged_knots(control.parameters, k)
        levels = np.full(len(polygon), fallback_level)
        levels[[0, -1]] = 0
        params = _polyline_parameters(curve, polygon, vertex_parameters)
    return SmoothResult(
        curve=curve,
        parameters=params,
        control_points=control.points,
        knots=knots,
        degree=k,
        repaired_corners=repaired,
        fallback_corners=fallen,
        rounds=rounds,
        used_polyline=used_polyline,
        min_clearance_before=before,
        min_clearance_after=min_clearance_along(world, curve),
        notes=tuple(notes),
        levels=levels,
        fallback_level=fallback_level,
        anchors=_anchors(curve, polygon, levels, fallback_level),
        corner_parameters=vertex_parameters,
    )


def _snap_fallen_corners(
    samples: np.ndarray,
    params: np.ndarray,
    polygon: np.ndarray,
    vertex_parameters: np.ndarray,
    levels: np.ndarray,
    fallback_level: int,
) -> None:
    """Set the sample at each fallen-back corner's knot to the corner itself, exactly.

    The curve passes through such a corner (its control point is repeated ``degree`` times);
    the basis sums to one only up to rounding, and a waypoint there must be the polyline's own
    vertex for the flown turn to be the polyline's. (Before the collision test, which so tests
    exactly what is output.)
    """
    for i in np.flatnonzero(levels == fallback_level):
        at = int(np.argmin(np.abs(params - vertex_parameters[i])))
        samples[at] = polygon[i]


def _anchors(
    curve: np.ndarray, polygon: np.ndarray, levels: np.ndarray, fallback_level: int
) -> tuple[int, ...]:
    """Indices into the (M, 3) curve of the samples equal to a fallen-back corner, in order."""
    corners = polygon[np.flatnonzero(levels == fallback_level)]
    if len(corners) == 0:
        return ()
    equal = (curve[:, None, :] == corners[None, :, :]).all(axis=2).any(axis=1)
    equal[[0, -1]] = False
    return tuple(int(i) for i in np.flatnonzero(equal))


def _polyline_parameters(
    samples: np.ndarray, polygon: np.ndarray, vertex_parameters: np.ndarray
) -> np.ndarray:
    """(M,) chord-length parameters of points sampled along the polyline itself."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(samples, axis=0), axis=1))])
    vertex_arc = np.concatenate(
        [[0.0], np.cumsum(np.linalg.norm(np.diff(polygon, axis=0), axis=1))]
    )
    return np.interp(arc / arc[-1] * vertex_arc[-1], vertex_arc, vertex_parameters)


# ----------------------------------------------------------------------------------------------
# The spline


def _spacing(world: World, sample_spacing: float | None) -> float:
    spacing = SAMPLE_SPACING_PER_SCALE * world.scale if sample_spacing is None else sample_spacing
    if not spacing > 0:
        raise ValueError(f"sample_spacing must be > 0, got {spacing}")
    return float(spacing)


def _control_polygon(
    polygon: np.ndarray,
    vertex_parameters: np.ndarray,
    levels: np.ndarray,
    degree: int,
    fallback_level: int,
) -> _ControlPolygon:
    """The pruned polygon with each corner's extra leg points, and fallen-back corners repeated.

    A corner at level r gets points at 1/2, 1/4, … 2^−min(r, fallback_level − 1) of each of its
    legs (measured from the corner); at the fallback level it is also repeated ``degree`` times.
    Leg points lie on the polygon, so their chord-length parameters are interpolated from the
    vertices' (fixed) ones: knots away from a repaired corner do not move, not even by rounding.
    """
    rounds = fallback_level - 1
    points: list[np.ndarray] = []
    parameters: list[float] = []
    corner_of: list[int] = []
    last = len(polygon) - 1
    for i in range(last + 1):
        copies = degree if 0 < i < last and levels[i] == fallback_level else 1
        points.extend([polygon[i]] * copies)
        parameters.extend([float(vertex_parameters[i])] * copies)
        corner_of.extend([i if 0 < i < last else -1] * copies)
        if i == last:
            break
        # Leg i → i+1: fractions from its start (corner i) and from its end (corner i+1).
        from_start = 0.5 ** np.arange(1, min(levels[i], rounds) + 1) if 0 < i else np.zeros(0)
        from_end = (
            0.5 ** np.arange(1, min(levels[i + 1], rounds) + 1) if i + 1 < last else np.zeros(0)
        )
        fractions = np.unique(np.concatenate([from_start, 1.0 - from_end]))
        a, b = polygon[i], polygon[i + 1]
        u_a, u_b = vertex_parameters[i], vertex_parameters[i + 1]
        for f in fractions:
            points.append(a + f * (b - a))
            parameters.append(float(u_a + f * (u_b - u_a)))
            corner_of.append(-1)
    return _ControlPolygon(np.array(points), np.array(parameters), np.array(corner_of))


def chord_parameters(points: np.ndarray) -> np.ndarray:
    """(N,) cumulative chord length of the (N, 3) points, scaled to run from 0 to 1."""
    chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(chords)])
    return u / u[-1]


def _clamped_averaged_knots(u: np.ndarray, degree: int) -> np.ndarray:
    """Eq. 28's clamped knot vector for control points with parameters ``u`` (C,): the ends
    repeated degree + 1 times, interior knots the averages of ``degree`` consecutive u."""
    if len(u) > degree + 1:
        interior = np.lib.stride_tricks.sliding_window_view(u[1:-1], degree).mean(axis=1)
    else:
        interior = np.zeros(0)
    return np.concatenate([np.zeros(degree + 1), interior, np.ones(degree + 1)])


def _sample_parameters(
    control: np.ndarray, knots: np.ndarray, degree: int, spacing: float
) -> np.ndarray:
    """Every distinct knot, and within each span samples at most ``spacing`` apart along the
    span's control polygon (which bounds the span's arc length)."""
    leg_lengths = np.linalg.norm(np.diff(control, axis=0), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(leg_lengths)])
    spans = np.arange(degree, len(control))  # span j: knots[j] .. knots[j+1], control j−k … j
    starts, ends = knots[spans], knots[spans + 1]
    live = ends > starts
    spans, starts, ends = spans[live], starts[live], ends[live]
    window_length = cumulative[spans] - cumulative[spans - degree]
    pieces = np.maximum(np.ceil(window_length / spacing).astype(int), 1)
    first = np.repeat(np.cumsum(pieces) - pieces, pieces)
    fraction = (np.arange(pieces.sum()) - first) / np.repeat(pieces, pieces)
    params = np.repeat(starts, pieces) + fraction * np.repeat(ends - starts, pieces)
    return np.concatenate([params, [knots[-1]]])


def _evaluate(
    world: World, control: np.ndarray, knots: np.ndarray, degree: int, params: np.ndarray
) -> np.ndarray:
    """(P, 3) curve points (eq. 26), ends set to the exact first and last control points and
    clipped to the bounds (the curve lies in the control points' hull; this removes rounding)."""
    points = BSpline(knots, control, degree, extrapolate=False)(params)
    points[0], points[-1] = control[0], control[-1]
    return np.clip(points, world.bounds_min, world.bounds_max)


def _drop_repeated_samples(
    samples: np.ndarray, params: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    moves = np.any(samples[1:] != samples[:-1], axis=1)
    keep = np.concatenate([[True], moves])
    keep[-1] = True
    if not moves[-1] and len(samples) > 2:
        keep[-2] = False  # keep the exact last sample rather than its twin
    return samples[keep], params[keep]


def _blamed_corners(
    control: _ControlPolygon, knots: np.ndarray, degree: int, failing_params: np.ndarray
) -> np.ndarray:
    """Corners (polygon indices) among the interior control points of each failing span.

    Every knot is a sample, so each sample segment lies in one span: the span of its first
    parameter. Span j is shaped by control points j−k … j and leaves the polygon only at the
    corners strictly inside that window.
    """
    span = np.searchsorted(knots, failing_params, side="right") - 1
    span = np.clip(span, degree, len(control.points) - 1)
    offsets = np.arange(1, degree) if degree > 1 else np.zeros(1, dtype=int)
    window = span[:, None] - degree + offsets[None, :]
    corners = control.corner_of[window.ravel()]
    if not (corners >= 0).any():  # blame the whole window rather than nothing
        whole = span[:, None] - degree + np.arange(degree + 1)[None, :]
        corners = control.corner_of[whole.ravel()]
    return np.unique(corners[corners >= 0])


def _segment_keys(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K,) opaque keys, equal exactly when both ends of two segments are bit-for-bit equal."""
    pairs = np.ascontiguousarray(np.hstack([a, b]), dtype=float)
    return pairs.view(np.dtype((np.void, pairs.itemsize * 6))).ravel()

"""Raw planner path → flyable waypoints: prune, smooth, resample, certify, report.

    raw path ─prune (4.5), limits kept─▶ pruned ─B-spline (eq. 26-28), kept clear─▶ dense curve
             ─resample, legs kept clear─▶ waypoints ─certify (path_free)─▶ constraint report

Each stage can be switched off: without pruning the raw path is smoothed, without smoothing
the pruned polyline itself is resampled. The waypoints and the straight legs between them are
certified with the exact segment test before anything is returned (user needs 14-15); a
failure there is a bug and raises RuntimeError rather than handing out a colliding path.

Limits (issue 25). The waypoints keep the yaw, climb and descent limits wherever the raw path
does: pruning puts path points back where a shortcut breaks them, and where the waypoints taken
from the curve break them, the corners of the pruned path that shape that stretch of the curve
are repaired as collisions are, locally: first a tighter fit (``LIMIT_TIGHTEN_LEVELS`` more
rounds of control points on their legs), then, if that is not enough, the corner left sharp (the
polyline flown there, with a waypoint on the corner itself, so the turn and the pitches flown are
the pruned path's own). Without smoothing the corners are kept as waypoints where needed. Each
repair is noted. Violations the pruned path has itself are left as they are, and reported.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from uavplan.errors import InputError
from uavplan.geometry import path_free
from uavplan.kinematics import KinematicLimits
from uavplan.postprocess.constraints import ConstraintReport, ConstraintViolation, check_path
from uavplan.postprocess.prune import (
    drop_repeated_points,
    format_point,
    min_clearance_along,
    prune_within_limits,
)
from uavplan.postprocess.resample import ResampleResult, resample_curve
from uavplan.postprocess.smooth import SmoothResult, chord_parameters, smooth_path
from uavplan.world import World

# Start and goal of a raw path must match the world's within this multiple of world.scale.
ENDPOINT_TOLERANCE_PER_SCALE = 1e-9
# A corner whose waypoints break a limit first gets this many more rounds of control points
# (a tighter fit); if it is blamed again, it is left sharp.
LIMIT_TIGHTEN_LEVELS = 2


@dataclass(frozen=True)
class PostprocessOptions:
    """Which stages run and how waypoints are spaced.

    ``spacing`` (metres) defaults to 0.1 · world.scale; ``max_waypoints`` caps the count
    (the spacing is widened to fit); ``adaptive`` drops waypoints on straight stretches.
    ``limits`` are what the constraint report judges the waypoints against.
    """

    prune: bool = True
    smooth: bool = True
    spacing: float | None = None
    max_waypoints: int | None = None
    adaptive: bool = False
    limits: KinematicLimits = field(default_factory=KinematicLimits)


@dataclass(frozen=True, eq=False)
class PostprocessResult:
    """Every stage's path (metres, local ENU) and what was found on the way.

    ``raw_path`` (N, 3), ``pruned_path`` (K, 3), ``smoothed_path`` (M, 3) the dense curve (the
    pruned polyline when smoothing is off), ``waypoints`` (W, 3). ``min_clearance``: least
    clearance (signed distance − margin, metres) along each stage's polyline, keys ``raw``,
    ``pruned``, ``smoothed``, ``waypoints``. ``notes``: what the stages had to do and why.
    ``report`` judges the waypoints against the limits, ``raw_report`` the raw path: the
    waypoints keep the limits wherever the raw path does.
    """

    raw_path: np.ndarray
    pruned_path: np.ndarray
    smoothed_path: np.ndarray
    waypoints: np.ndarray
    report: ConstraintReport
    raw_report: ConstraintReport
    min_clearance: Mapping[str, float]
    notes: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: lists of [x, y, z], floats (an empty world's clearance is null)."""
        return {
            "raw_path": self.raw_path.tolist(),
            "pruned_path": self.pruned_path.tolist(),
            "smoothed_path": self.smoothed_path.tolist(),
            "waypoints": self.waypoints.tolist(),
            "report": self.report.to_dict(),
            "raw_report": self.raw_report.to_dict(),
            "min_clearance": {
                stage: (value if np.isfinite(value) else None)
                for stage, value in self.min_clearance.items()
            },
            "notes": list(self.notes),
        }


def postprocess(
    world: World, raw_path: np.ndarray, options: PostprocessOptions | None = None
) -> PostprocessResult:
    """Turn a collision-free raw path (N, 3), exactly start → goal, into certified waypoints.

    Raises InputError when the raw path is malformed, does not run from the world's start to
    its goal, or collides; RuntimeError if the output would collide (a bug, never an output).
    """
    options = PostprocessOptions() if options is None else options
    raw = _checked_raw_path(world, raw_path)
    notes: list[str] = []

    if options.prune:
        pruned, prune_notes = prune_within_limits(world, raw, options.limits)
        notes.extend(prune_notes)
    else:
        pruned = raw.copy()
    if options.smooth:
        smoothed, resampled = _smooth_within_limits(world, pruned, options, notes)
        curve = smoothed.curve
        pruned_clearance, curve_clearance = (
            smoothed.min_clearance_before,
            smoothed.min_clearance_after,
        )
    else:
        curve = drop_repeated_points(pruned)
        resampled = _resample_within_limits(world, curve, options, notes)
        pruned_clearance = curve_clearance = min_clearance_along(world, pruned)
    cap = options.max_waypoints
    if cap is not None and len(resampled.waypoints) > cap and options.smooth:
        # The curve's waypoints cannot fit; the pruned polyline's may (its own vertices do,
        # when there are few enough of them).
        along_polyline = _resample(world, drop_repeated_points(pruned), options)
        if len(along_polyline.waypoints) < len(resampled.waypoints):
            notes.append(
                f"resample: waypoints taken along the pruned polyline instead of the curve to "
                f"stay within max_waypoints={cap}"
            )
            resampled = along_polyline
    notes.extend(resampled.notes)
    waypoints = resampled.waypoints
    _certify(world, waypoints)

    raw_clearance = pruned_clearance if not options.prune else min_clearance_along(world, raw)
    clearances = {
        "raw": raw_clearance,
        "pruned": pruned_clearance,
        "smoothed": curve_clearance,
        "waypoints": min_clearance_along(world, waypoints),
    }
    return PostprocessResult(
        raw_path=raw,
        pruned_path=pruned,
        smoothed_path=curve,
        waypoints=waypoints,
        report=check_path(waypoints, options.limits),
        raw_report=check_path(raw, options.limits),
        min_clearance=MappingProxyType(clearances),
        notes=tuple(notes),
    )


def _resample(
    world: World, curve: np.ndarray, options: PostprocessOptions, anchors: tuple[int, ...] = ()
) -> ResampleResult:
    return resample_curve(
        world,
        curve,
        spacing=options.spacing,
        max_waypoints=options.max_waypoints,
        adaptive=options.adaptive,
        anchors=anchors,
    )


# ----------------------------------------------------------------------------------------------
# Keeping the limits


def _smooth_within_limits(
    world: World, pruned: np.ndarray, options: PostprocessOptions, notes: list[str]
) -> tuple[SmoothResult, ResampleResult]:
    """The smoothed curve and its waypoints, corners repaired until the waypoints keep the
    limits wherever the pruned path does (or every corner to blame is already sharp)."""
    polygon = drop_repeated_points(pruned)
    own = _own_violation_corners(polygon, options.limits)
    levels = None
    repairs: dict[int, ConstraintViolation] = {}  # corner → the violation that first blamed it
    while True:
        smoothed = smooth_path(world, polygon, start_levels=levels)
        resampled = _resample(world, smoothed.curve, options, smoothed.anchors)
        report = check_path(resampled.waypoints, options.limits)
        if report.ok or options.limits.unlimited:
            break
        sharp = smoothed.levels >= smoothed.fallback_level
        blamed = _blamed_corners(
            report, resampled, smoothed.curve, smoothed.parameters, smoothed.corner_parameters,
            own, sharp,
        )  # fmt: skip
        if not blamed:
            break
        # Only the blamed corners start higher: the others' collision repair is redone alike
        # (and so still noted).
        levels = np.zeros(len(polygon), dtype=int) if levels is None else levels
        for corner, violation in blamed.items():
            levels[corner] = max(levels[corner], smoothed.levels[corner])
            if (
                corner in repairs
                or levels[corner] + LIMIT_TIGHTEN_LEVELS >= smoothed.fallback_level
            ):
                levels[corner] = smoothed.fallback_level
            else:
                levels[corner] += LIMIT_TIGHTEN_LEVELS
            repairs.setdefault(corner, violation)
    notes.extend(smoothed.notes)
    for corner, violation in sorted(repairs.items()):
        how = (
            "the corner was left unsmoothed (the pruned path's own corner is flown there)"
            if smoothed.levels[corner] >= smoothed.fallback_level
            else "the fit there was tightened (control points added on its legs)"
        )
        notes.append(
            f"smooth: the waypoints broke the {_violation_text(violation)} near corner {corner} "
            f"of the pruned path {format_point(polygon[corner])}; {how}"
        )
    return smoothed, resampled


def _resample_within_limits(
    world: World, polygon: np.ndarray, options: PostprocessOptions, notes: list[str]
) -> ResampleResult:
    """Waypoints along the (unsmoothed) polyline, its corners kept as waypoints where legs
    cutting them would break the limits the polyline keeps."""
    own = _own_violation_corners(polygon, options.limits)
    parameters = chord_parameters(polygon)
    anchored = np.zeros(len(polygon), dtype=bool)
    first: dict[int, ConstraintViolation] = {}
    while True:
        resampled = _resample(world, polygon, options, tuple(np.flatnonzero(anchored)))
        report = check_path(resampled.waypoints, options.limits)
        if report.ok or options.limits.unlimited:
            break
        blamed = _blamed_corners(report, resampled, polygon, parameters, parameters, own, anchored)
        if not blamed:
            break
        anchored[list(blamed)] = True
        for corner, violation in blamed.items():
            first.setdefault(corner, violation)
    for corner, violation in sorted(first.items()):
        notes.append(
            f"resample: the waypoints broke the {_violation_text(violation)} near corner "
            f"{corner} {format_point(polygon[corner])}; a waypoint is kept on the corner"
        )
    return resampled


def _own_violation_corners(polygon: np.ndarray, limits: KinematicLimits) -> np.ndarray:
    """(N,) True at the polyline's points where it breaks the limits itself (a turn there,
    or a leg from or to it)."""
    own = np.zeros(len(polygon), dtype=bool)
    for violation in check_path(polygon, limits).violations:
        if violation.kind == "yaw":
            own[violation.index] = True
        else:
            own[violation.index : violation.index + 2] = True
    return own


def _blamed_corners(
    report: ConstraintReport,
    resampled: ResampleResult,
    curve: np.ndarray,
    curve_parameters: np.ndarray,
    corner_parameters: np.ndarray,
    own: np.ndarray,
    sharp: np.ndarray,
) -> dict[int, ConstraintViolation]:
    """The corners to repair for each waypoint violation, with the violation that blamed each.

    A violation's stretch of the curve runs between the waypoints around it, mapped to the
    spline parameter. Blamed are the polyline's interior points in that stretch and the one
    just before and after it, widened one point at a time on either side while none of them
    can still be repaired (all ``sharp``). A stretch that holds one of the polyline's ``own``
    violations is the polyline's doing and left alone.
    """
    curve_arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
    waypoint_parameters = np.interp(resampled.arc, curve_arc, curve_parameters)
    last = len(corner_parameters) - 1
    blamed: dict[int, ConstraintViolation] = {}
    for violation in report.violations:
        i = violation.index
        low, high = (i - 1, i + 1) if violation.kind == "yaw" else (i, i + 1)
        # The polyline points just before and after the stretch, and those inside it.
        first = int(np.searchsorted(corner_parameters, waypoint_parameters[low], "right")) - 1
        after = int(np.searchsorted(corner_parameters, waypoint_parameters[high], "left"))
        if own[max(first, 0) : min(after, last) + 1].any():
            continue
        for reach in range(0, last + 1):
            corners = np.arange(max(first - reach, 1), min(after + reach, last - 1) + 1)
            movable = corners[~sharp[corners]]
            if len(movable) or (first - reach <= 1 and after + reach >= last - 1):
                break
        for corner in movable:
            blamed.setdefault(int(corner), violation)
    return blamed


def _violation_text(violation: ConstraintViolation) -> str:
    return f"{violation.kind} limit ({violation.angle_deg:.1f} deg > {violation.limit_deg:.1f} deg)"


def _checked_raw_path(world: World, raw_path: np.ndarray) -> np.ndarray:
    """The raw path as float (N, 3), its ends snapped to the world's exact start and goal."""
    raw = np.array(raw_path, dtype=float)
    if raw.ndim != 2 or raw.shape[1] != 3 or len(raw) < 2:
        raise InputError(f"raw path: must be N×3 with N >= 2, got shape {raw.shape}")
    if not np.isfinite(raw).all():
        raise InputError("raw path: holds a NaN or infinite coordinate")
    tolerance = ENDPOINT_TOLERANCE_PER_SCALE * world.scale
    for name, index, point in (("start", 0, world.start), ("goal", -1, world.goal)):
        gap = float(np.linalg.norm(raw[index] - point))
        if gap > tolerance:
            raise InputError(
                f"raw path: its {'first' if index == 0 else 'last'} point is {gap:.3g} m from "
                f"the world's {name}"
            )
        raw[index] = point
    if not path_free(world, raw):
        raise InputError("raw path: collides with an obstacle, its margin, or leaves the bounds")
    return raw


def _certify(world: World, waypoints: np.ndarray) -> None:
    """The final strict pass: exact ends, every waypoint and every straight leg free."""
    if not (
        np.array_equal(waypoints[0], world.start) and np.array_equal(waypoints[-1], world.goal)
    ):
        raise RuntimeError("postprocess: the waypoints do not run exactly from start to goal")
    if not path_free(world, waypoints):
        raise RuntimeError(
            "postprocess: the waypoints or the legs between them collide (a bug in "
            "post-processing); no waypoints are output"
        )

"""Raw planner path → flyable waypoints: prune, smooth, resample, certify, report.

    raw path ─prune (4.5)─▶ pruned ─B-spline (eq. 26-28), kept clear─▶ dense curve
             ─resample, legs kept clear─▶ waypoints ─certify (path_free)─▶ constraint report

Each stage can be switched off: without pruning the raw path is smoothed, without smoothing
the pruned polyline itself is resampled. The waypoints and the straight legs between them are
certified with the exact segment test before anything is returned (user needs 14-15); a
failure there is a bug and raises RuntimeError rather than handing out a colliding path.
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
from uavplan.postprocess.constraints import ConstraintReport, check_path
from uavplan.postprocess.prune import drop_repeated_points, min_clearance_along, prune_path
from uavplan.postprocess.resample import ResampleResult, resample_curve
from uavplan.postprocess.smooth import smooth_path
from uavplan.world import World

# Start and goal of a raw path must match the world's within this multiple of world.scale.
ENDPOINT_TOLERANCE_PER_SCALE = 1e-9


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

    pruned = prune_path(world, raw) if options.prune else raw.copy()
    if options.smooth:
        smoothed = smooth_path(world, pruned)
        curve = smoothed.curve
        notes.extend(smoothed.notes)
        pruned_clearance, curve_clearance = (
            smoothed.min_clearance_before,
            smoothed.min_clearance_after,
        )
    else:
        curve = drop_repeated_points(pruned)
        pruned_clearance = curve_clearance = min_clearance_along(world, pruned)
    resampled = _resample(world, curve, options)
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


def _resample(world: World, curve: np.ndarray, options: PostprocessOptions) -> ResampleResult:
    return resample_curve(
        world,
        curve,
        spacing=options.spacing,
        max_waypoints=options.max_waypoints,
        adaptive=options.adaptive,
    )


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

"""Yaw and pitch constraints checked on a path, violation by violation (paper section 2.2).

Yaw ψ at an interior waypoint is the change of heading between the horizontal projections of
the leg arriving and the leg leaving it (eq. 3-5); pitch θ of a leg is
arctan(|dz| / horizontal length) (eq. 6), judged against the climb limit when the leg rises
and the descent limit when it sinks (a multicopter climbs and sinks at different rates).

Indices: a yaw violation names the waypoint where the turn happens (1 … N−2); a climb or
descent violation names the waypoint the leg starts from (leg i runs from waypoint i to i+1).

Repeated points (a zero-length leg, as where a planner's trees join) are judged through: the
turn there is the one between the legs on either side of them, named at the first copy, and a
leg starts from the last copy. (A zero-length leg has no heading, and would hide the turn.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from uavplan.kinematics import KinematicLimits, pitch_angles, turn_angles

ViolationKind = Literal["yaw", "climb", "descent"]

# Angles within this many degrees of their limit pass: the kinematics module's own tolerance.
ANGLE_TOLERANCE_DEG = 1e-9


@dataclass(frozen=True)
class ConstraintViolation:
    """One angle over its limit: ``index`` is the waypoint (yaw) or the leg's first waypoint."""

    index: int
    kind: ViolationKind
    angle_deg: float
    limit_deg: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "kind": self.kind,
            "angle_deg": self.angle_deg,
            "limit_deg": self.limit_deg,
        }


@dataclass(frozen=True)
class ConstraintReport:
    """Every violation of a path, in index order, and the largest angles seen.

    ``max_descent_deg`` is positive (the steepest sink). A path with no turn (two points) has
    ``max_yaw_deg`` 0; one with no leg that climbs has ``max_climb_deg`` 0.
    """

    limits: KinematicLimits
    violations: tuple[ConstraintViolation, ...]
    max_yaw_deg: float
    max_climb_deg: float
    max_descent_deg: float
    waypoint_count: int

    @property
    def ok(self) -> bool:
        return not self.violations

    def of_kind(self, kind: ViolationKind) -> tuple[ConstraintViolation, ...]:
        return tuple(v for v in self.violations if v.kind == kind)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: plain floats, ints, strings and lists."""
        return {
            "ok": self.ok,
            "waypoint_count": self.waypoint_count,
            "limits": {
                "max_yaw_deg": float(self.limits.max_yaw_deg),
                "max_climb_deg": float(self.limits.max_climb_deg),
                "max_descent_deg": float(self.limits.max_descent_deg),
            },
            "max_yaw_deg": self.max_yaw_deg,
            "max_climb_deg": self.max_climb_deg,
            "max_descent_deg": self.max_descent_deg,
            "violations": [v.to_dict() for v in self.violations],
        }


def check_path(path: np.ndarray, limits: KinematicLimits) -> ConstraintReport:
    """Check the turn at every interior waypoint and the pitch of every leg of an (N, 3) path."""
    path = np.asarray(path, dtype=float).reshape(-1, 3)
    count = len(path)
    moves = np.flatnonzero(np.any(path[1:] != path[:-1], axis=1))
    first_copy = np.concatenate([[0], moves + 1])  # of each distinct point, in order
    last_copy = np.concatenate([moves, [count - 1]]) if count else np.zeros(0, dtype=int)
    path = path[first_copy] if count else path
    # Eq. 3-5: the turn at waypoint i, between legs i−1→i and i→i+1.
    yaw = turn_angles(path[:-2], path[1:-1], path[2:]) if len(path) >= 3 else np.zeros(0)
    # Eq. 6, signed: positive climbs, negative descends.
    pitch = pitch_angles(path[:-1], path[1:]) if len(path) >= 2 else np.zeros(0)
    climb = np.maximum(pitch, 0.0)
    descent = np.maximum(-pitch, 0.0)

    found: list[ConstraintViolation] = []
    for i in np.flatnonzero(yaw > limits.max_yaw_deg + ANGLE_TOLERANCE_DEG):
        at = int(first_copy[i + 1])
        found.append(ConstraintViolation(at, "yaw", float(yaw[i]), limits.max_yaw_deg))
    for i in np.flatnonzero(climb > limits.max_climb_deg + ANGLE_TOLERANCE_DEG):
        at = int(last_copy[i])
        found.append(ConstraintViolation(at, "climb", float(climb[i]), limits.max_climb_deg))
    for i in np.flatnonzero(descent > limits.max_descent_deg + ANGLE_TOLERANCE_DEG):
        at = int(last_copy[i])
        found.append(ConstraintViolation(at, "descent", float(descent[i]), limits.max_descent_deg))
    order = {"yaw": 0, "climb": 1, "descent": 2}
    found.sort(key=lambda v: (v.index, order[v.kind]))
    return ConstraintReport(
        limits=limits,
        violations=tuple(found),
        max_yaw_deg=float(yaw.max(initial=0.0)),
        max_climb_deg=float(climb.max(initial=0.0)),
        max_descent_deg=float(descent.max(initial=0.0)),
        waypoint_count=count,
    )

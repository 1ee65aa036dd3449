"""Yaw and pitch of a path (the paper's section 2.2, eq. 3-6), vectorised.

Yaw ψ at a vertex is the angle between the horizontal projections of the segment arriving
and the segment leaving it (eq. 3-5 by the law of cosines; computed here from the dot
product, which is the same angle and better conditioned). Pitch θ of a segment is
arctan(|dz| / horizontal length) (eq. 6); climbs and descents get separate limits because a
multicopter climbs and sinks at different rates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class KinematicLimits:
    """Largest turn (yaw change at a vertex) and climb / descent angles, in degrees.

    The paper's experiments allow up to 90° for both yaw and pitch (section 5).
    """

    max_yaw_deg: float = 90.0
    max_climb_deg: float = 90.0
    max_descent_deg: float = 90.0

    @property
    def unlimited(self) -> bool:
        return (
            self.max_yaw_deg >= 180.0
            and self.max_climb_deg >= 90.0
            and self.max_descent_deg >= 90.0
        )


def turn_angles(previous: np.ndarray, here: np.ndarray, following: np.ndarray) -> np.ndarray:
    """(N,) yaw change in degrees at ``here`` between previous→here and here→following.

    Inputs (N, 3). A segment with no horizontal extent (a vertical climb) has no heading:
    the turn there is 0, and the climb is judged by the pitch limit instead.
    """
    incoming = np.asarray(here, float)[..., :2] - np.asarray(previous, float)[..., :2]
    outgoing = np.asarray(following, float)[..., :2] - np.asarray(here, float)[..., :2]
    cross = incoming[..., 0] * outgoing[..., 1] - incoming[..., 1] * outgoing[..., 0]
    dot = np.einsum("...j,...j->...", incoming, outgoing)
    return np.degrees(np.abs(np.arctan2(cross, dot)))


def pitch_angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) signed pitch in degrees of segments a→b (positive climbing), inputs (N, 3)."""
    delta = np.asarray(b, float) - np.asarray(a, float)
    return np.degrees(np.arctan2(delta[..., 2], np.hypot(delta[..., 0], delta[..., 1])))


def pitch_within(a: np.ndarray, b: np.ndarray, limits: KinematicLimits) -> np.ndarray:
    """(N,) True where segment a→b climbs and descends within the limits."""
    pitch = pitch_angles(a, b)
    return (pitch <= limits.max_climb_deg + 1e-9) & (-pitch <= limits.max_descent_deg + 1e-9)


def turn_within(previous, here, following, limits: KinematicLimits) -> np.ndarray:
    """(N,) True where the turn at ``here`` is within the yaw limit."""
    limit = limits.max_yaw_deg + 1e-9
    if isinstance(here, np.ndarray) and here.ndim == 2 and len(here) <= SCALAR_TURNS:
        decided = _turns_within_scalar(previous, here, following, limit)
        if decided is not None:
            return decided
    return turn_angles(previous, here, following) <= limit


# Up to this many vertices, turn_within decides in plain Python floats: numpy's fixed cost per
# call is that of dozens of scalar operations.
SCALAR_TURNS = 10
# Turns within this many degrees of the limit are left to turn_angles. math.atan2 and numpy's
# (SIMD) arctan2 differ by a few ulps (≤ 1e-14°), and the 2-term dot product's rounding moves
# the angle by at most ~1 ulp of π (|∂θ/∂dot| · |δdot| ≤ ε): far inside this band, so outside it
# both decide alike.
_BAND_DEG = 1e-10


def _turns_within_scalar(previous, here, following, limit: float) -> np.ndarray | None:
    """``turn_angles(...) <= limit`` for (N, 3) arrays in Python floats, or None when a turn
    lies too near the limit, or a cross or dot product is zero (signed zeros steer arctan2), to
    be sure of numpy's answer."""
    if not (
        isinstance(previous, np.ndarray)
        and isinstance(following, np.ndarray)
        and previous.shape == here.shape == following.shape
        and here.shape[1] == 3
    ):
        return None
    decided = []
    for (px, py, _), (hx, hy, _), (fx, fy, _) in zip(
        previous.tolist(), here.tolist(), following.tolist()
    ):
        ix, iy = hx - px, hy - py
        ox, oy = fx - hx, fy - hy
        cross = ix * oy - iy * ox
        dot = ix * ox + iy * oy
        if cross == 0.0 or dot == 0.0:
            return None
        angle = math.degrees(abs(math.atan2(cross, dot)))
        if abs(angle - limit) <= _BAND_DEG:
            return None
        decided.append(angle <= limit)
    return np.array(decided, dtype=bool)


def path_within(path: np.ndarray, limits: KinematicLimits) -> bool:
    """True when every leg of the (N, 3) polyline pitches, and every vertex turns, within
    the limits."""
    path = np.asarray(path, float).reshape(-1, 3)
    if len(path) < 2 or limits.unlimited:
        return True
    if not pitch_within(path[:-1], path[1:], limits).all():
        return False
    return bool(len(path) < 3 or turn_within(path[:-2], path[1:-1], path[2:], limits).all())

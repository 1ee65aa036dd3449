"""A simple flight model: flies a mission's waypoints as the chosen firmware flies its corners,
and records the track (issue 25). Not a flight simulator: the vehicle follows its position
target exactly (no wind, no tracking error); what it models is where the target goes.

* ArduPilot copter: each leg a rest-to-rest profile along the straight leg (raised-cosine
  speed ramps at WPNAV_ACCEL up to the cruise speed, like SCurve's jerk-limited phases); at a
  fast waypoint (no hold) the next leg starts, as ``SCurve::advance_target_along_track``
  decides, at the first step when this leg decelerates, will end before the next one's
  acceleration does, and the blend's middle lies within WPNAV_RADIUS of the waypoint with
  its speed below both legs' and its horizontal acceleration below WPNAV_ACCEL_C; the two
  legs' motions add. A hold: the next leg starts after the hold, from rest.
* PX4 copter: along each leg at the cruise speed (MPC_XY_CRUISE at most) until the
  horizontal distance to the waypoint is at most its acceptance radius (param2, else
  NAV_ACC_RAD), then a circular turn tangent to both legs at that distance; after a hold,
  from that point straight back to the outgoing line, reached at the middle of the leg.
* Planes: the same turn with the radius v²/(g·tan(bank)), started where it is tangent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavplan.mission.cornering import PLANE, AutopilotSettings, turn_radius
from uavplan.mission.geo import geodetic_to_enu
from uavplan.mission.items import ARDUPILOT, Command, Mission, e7_to_degrees

DEFAULT_STEP_S = 0.05


@dataclass(frozen=True)
class FlightTrack:
    """A flown track: ``times`` (T,) seconds and ``positions`` (T, 3) local ENU metres."""

    times: np.ndarray
    positions: np.ndarray


@dataclass(frozen=True)
class LegProfile:
    """A rest-to-rest motion over ``length`` metres: speed ramps (raised cosine) of
    ``ramp_s`` seconds up to ``peak`` m/s and down again, ``cruise_s`` seconds between."""

    length: float
    peak: float
    ramp_s: float
    cruise_s: float

    @classmethod
    def of(cls, length: float, speed: float, accel: float) -> LegProfile:
        # A raised-cosine ramp to v peaks at an acceleration of π v / (2 T) and covers v T / 2.
        peak = min(speed, math.sqrt(2.0 * accel * length / math.pi))
        if peak <= 0:
            return cls(length, 0.0, 0.0, 0.0)
        ramp = math.pi * peak / (2.0 * accel)
        return cls(length, peak, ramp, max(length - peak * ramp, 0.0) / peak)

    @property
    def duration(self) -> float:
        return 2.0 * self.ramp_s + self.cruise_s

    @property
    def decel_start(self) -> float:
        return self.ramp_s + self.cruise_s

    def _ramp(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Distance, speed and acceleration ``t`` seconds into the speed-up ramp."""
        if self.ramp_s <= 0:
            zero = np.zeros_like(t)
            return zero, zero, zero
        w = math.pi / self.ramp_s
        t = np.clip(t, 0.0, self.ramp_s)
        half = 0.5 * self.peak
        return half * (t - np.sin(w * t) / w), half * (1 - np.cos(w * t)), half * w * np.sin(w * t)

    def distance(self, t: np.ndarray) -> np.ndarray:
        """(T,) metres run after ``t`` (T,) seconds (clamped to the leg)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        up, _, _ = self._ramp(t)
        down, _, _ = self._ramp(self.duration - t)
        cruise = 0.5 * self.peak * self.ramp_s + self.peak * (t - self.ramp_s)
        return np.where(
            t <= self.ramp_s, up, np.where(t <= self.decel_start, cruise, self.length - down)
        )

    def speed_and_accel(self, t: float) -> tuple[float, float]:
        """Speed and signed acceleration along the leg at ``t`` seconds."""
        if t <= self.ramp_s:
            _, v, a = self._ramp(np.array(t))
            return float(v), float(a)
        if t <= self.decel_start:
            return self.peak, 0.0
        _, v, a = self._ramp(np.array(self.duration - t))
        return float(v), -float(a)


def fly_ardupilot(
    waypoints: np.ndarray,
    hold_s: np.ndarray,
    speed: float,
    autopilot: AutopilotSettings,
    step_s: float = DEFAULT_STEP_S,
) -> FlightTrack:
    """ArduPilot Copter's S-curve blending over ``waypoints`` (N, 3) with holds (N,)."""
    w = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    deltas = np.diff(w, axis=0)
    lengths = np.linalg.norm(deltas, axis=1)
    units = deltas / np.where(lengths > 0, lengths, 1.0)[:, None]
    cruise = min(speed, autopilot.WPNAV_SPEED)
    legs = [LegProfile.of(float(length), cruise, autopilot.WPNAV_ACCEL) for length in lengths]
    starts = np.zeros(len(legs))
    for i in range(len(legs) - 1):
        this, following = legs[i], legs[i + 1]
        end = starts[i] + this.duration
        starts[i + 1] = end + float(hold_s[i + 1])
        if hold_s[i + 1] > 0:
            continue
        t = starts[i] + this.decel_start
        while t < end:
            remaining = end - t
            if remaining <= following.ramp_s and _blend_allowed(
                this, following, units[i], units[i + 1], remaining, autopilot
            ):
                starts[i + 1] = t
                break
            t += step_s
    total = starts[-1] + legs[-1].duration if legs else 0.0
    times = np.arange(0.0, total + step_s, step_s)
    positions = np.repeat(w[:1], len(times), axis=0)
    for start, leg, unit in zip(starts, legs, units, strict=True):
        positions = positions + leg.distance(times - start)[:, None] * unit
    return FlightTrack(times, positions)


def _blend_allowed(
    this: LegProfile,
    following: LegProfile,
    u_this: np.ndarray,
    u_next: np.ndarray,
    remaining: float,
    autopilot: AutopilotSettings,
) -> bool:
    """SCurve's test at the blend's middle (``remaining`` / 2 from now): position within
    WPNAV_RADIUS of the waypoint, speed below both legs', horizontal acceleration below the
    corner acceleration."""
    half = 0.5 * remaining
    left = this.length - float(this.distance(np.array(this.duration - half)))
    run = float(following.distance(np.array(half)))
    offset = -left * u_this + run * u_next
    v1, a1 = this.speed_and_accel(this.duration - half)
    v2, a2 = following.speed_and_accel(half)
    velocity = v1 * u_this + v2 * u_next
    accel = a1 * u_this + a2 * u_next
    return bool(
        np.linalg.norm(offset) < autopilot.WPNAV_RADIUS
        and np.linalg.norm(velocity) < min(this.peak, following.peak)
        and math.hypot(accel[0], accel[1]) < autopilot.corner_accel
    )


def fly_turning(
    waypoints: np.ndarray,
    reach_m: np.ndarray,
    speed: float,
    step_s: float = DEFAULT_STEP_S,
    rejoin: np.ndarray | None = None,
) -> FlightTrack:
    """Straight legs at ``speed``, switching at each interior waypoint i when the horizontal
    distance to it is at most ``reach_m[i]`` (PX4's acceptance radius) and turning on the
    circle tangent to both legs there; ``reach_m`` (N,) horizontal metres, negative: a plane
    that switches where its turn (radius -reach_m) is tangent. Where ``rejoin[i]`` (a PX4
    hold), straight from the switch to the middle of the outgoing leg instead of a turn."""
    w = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    pieces = [w[:1]]
    here = w[0]
    for i in range(1, len(w)):
        corner = w[i]
        incoming = corner - here
        length_in = float(np.linalg.norm(incoming))
        u_in = incoming / length_in if length_in > 0 else incoming
        last = i == len(w) - 1
        outgoing = w[i + 1] - corner if not last else np.zeros(3)
        length_out = float(np.linalg.norm(outgoing))
        u_out = outgoing / length_out if length_out > 0 else outgoing
        along = 0.0 if last else _switch_distance(u_in, u_out, float(reach_m[i]))
        along = min(along, length_in, length_out)
        # Along the leg, step by step, until the switch (a horizontal distance test).
        count = max(int(math.ceil((length_in - along) / (speed * step_s))), 1)
        fractions = np.linspace(0.0, 1.0, count + 1)[1:, None]
        switch = corner - along * u_in
        pieces.append(here + fractions * (switch - here))
        if along > 0 and rejoin is not None and rejoin[i]:
            here = corner + 0.5 * length_out * u_out
            count = max(int(math.ceil(np.linalg.norm(here - switch) / (speed * step_s))), 1)
            pieces.append(switch + np.linspace(0.0, 1.0, count + 1)[1:, None] * (here - switch))
        elif along > 0:
            pieces.append(_tangent_arc(switch, corner, corner + along * u_out, speed * step_s))
            here = corner + along * u_out
        else:
            here = corner
    positions = np.concatenate(pieces)
    return FlightTrack(np.arange(len(positions)) * step_s, positions)


def _switch_distance(u_in: np.ndarray, u_out: np.ndarray, reach: float) -> float:
    """Metres along the incoming leg (unit ``u_in``) before the corner where the turn starts."""
    if reach >= 0:
        horizontal = math.hypot(u_in[0], u_in[1])
        return reach / horizontal if horizontal > 0 else math.inf
    heading_change = math.acos(float(np.clip(np.dot(u_in, u_out), -1.0, 1.0)))
    return -reach * math.tan(min(heading_change, math.pi - 1e-9) / 2.0)


def _tangent_arc(entry: np.ndarray, corner: np.ndarray, exit_: np.ndarray, step: float):
    """(K, 3) points of the circular arc tangent to corner→entry at ``entry`` and to
    corner→exit at ``exit_`` (equally far from the corner), ``entry`` excluded."""
    p, q = entry - corner, exit_ - corner
    d = float(np.linalg.norm(p))
    cosine = float(np.clip(np.dot(p, q) / (d * d), -1.0, 1.0))
    if d == 0 or cosine < -1 + 1e-12 or cosine > 1 - 1e-12:
        return exit_[None]
    half = 0.5 * math.acos(cosine)  # half the angle between the legs at the corner
    bisector = (p + q) / np.linalg.norm(p + q)
    centre = corner + bisector * (d / math.cos(half))
    a, b = entry - centre, exit_ - centre
    radius = float(np.linalg.norm(a))
    sweep = math.pi - 2.0 * half
    count = max(int(math.ceil(radius * sweep / step)), 1)
    angles = np.linspace(0.0, 1.0, count + 1)[1:, None] * sweep
    # Slerp from a to b about the centre (both of length radius).
    return centre + (np.sin(sweep - angles) * a + np.sin(angles) * b) / math.sin(sweep)


def fly(
    waypoints: np.ndarray,
    firmware: str,
    autopilot: AutopilotSettings,
    hold_s: np.ndarray,
    acceptance_m: np.ndarray,
    speed: float,
    step_s: float = DEFAULT_STEP_S,
) -> FlightTrack:
    """Fly ``waypoints`` (N, 3) with each one's hold and param2 (N,) as ``firmware`` would."""
    if autopilot.vehicle == PLANE:
        radius = turn_radius(speed, autopilot.bank(firmware))
        return fly_turning(waypoints, np.full(len(waypoints), -radius), speed, step_s)
    if firmware == ARDUPILOT:
        return fly_ardupilot(waypoints, hold_s, speed, autopilot, step_s)
    reach = autopilot.acceptance(acceptance_m)
    cruise = min(speed, autopilot.MPC_XY_CRUISE)
    return fly_turning(waypoints, reach, cruise, step_s, rejoin=np.asarray(hold_s) > 0)


def fly_mission(
    mission: Mission, autopilot: AutopilotSettings, step_s: float = DEFAULT_STEP_S
) -> FlightTrack:
    """Fly a mission's NAV_WAYPOINT items (their positions, param1 hold and param2) at its
    cruise speed; positions come back from the items' 1e-7 degrees (about 1 cm)."""
    waypoints = [item for item in mission.items if item.command == int(Command.NAV_WAYPOINT)]
    geodetic = np.array(
        [[e7_to_degrees(i.lat_e7), e7_to_degrees(i.lon_e7), i.alt_m] for i in waypoints]
    )
    enu = geodetic_to_enu(geodetic, mission.home)
    hold = np.array([i.params[0] for i in waypoints])
    accept = np.array([i.params[1] for i in waypoints])
    return fly(enu, mission.firmware, autopilot, hold, accept, mission.cruise_speed, step_s)

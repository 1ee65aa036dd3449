"""How autopilots fly a corner: at each interior waypoint, a bound on the region the vehicle
may sweep between its two legs when it cuts the corner (issue 25).

The bound at waypoint C, arriving along unit u_in and leaving along u_out, is the triangle
(E, C, X) with E = C - e·u_in on the incoming leg and X = C + x·u_out on the outgoing one.
What e and x are, per autopilot (sources read at the commits named in docs/corners.md):

* ArduPilot Copter (S-curves, ``libraries/AP_Math/SCurve.cpp``, ``AC_WPNav.cpp``): every leg
  is a jerk-limited profile from rest to rest (``SCurve::add_segments``: its acceleration
  phase covers at most half the leg, ``calculate_path(..., L * 0.5)``, the deceleration is
  its mirror). At a fast waypoint (hold 0) ``SCurve::advance_target_along_track`` starts the
  next leg only while this one decelerates and before the next one's acceleration ends,
  and adds both: the target is C - a(t)·u_in + b(t)·u_out, a the distance still to run on
  this leg, b the distance run on the next (``move_to_pos_vel_accel`` is relative to the
  destination). a is convex in the time left, b convex in the time run (speed rises through
  an acceleration phase), so a/a0 + b/b1 is convex over the blend and 1 at both ends: the
  target stays in the triangle with e = a0 <= L_in/2 and x = b1 <= L_out/2. WPNAV_RADIUS and
  WPNAV_ACCEL_C decide whether the blend starts (the turn's middle within the radius, its
  acceleration below the corner acceleration), so they only ever shrink the cut. A hold
  (param1 > 0) is not a fast waypoint: no blend, e = x = 0.
* PX4 multicopter (``src/modules/navigator/mission_block.cpp``, ``is_mission_item_reached``):
  the waypoint is reached when the horizontal distance is at most param2 (rotary wing, when
  set) else ``NAV_ACC_RAD``; the trajectory then turns on a circle tangent to both legs at
  that distance (``TrajMath::computeMaxSpeedInWaypoint`` limits the speed so that it can).
  e = x = the distance along the incoming leg whose horizontal part is the radius. A radius
  beyond half a leg lets the vehicle skip waypoints: not modelled (the region is unknown).
  With a hold (param1 > 0) PX4 sets no next setpoint (``mission.cpp``, "vehicle will be
  paused on current waypoint, don't set next item"): the vehicle brakes toward the
  waypoint, is somewhere within the radius of it when the hold ends, and flies the line to
  the next waypoint from there: e as above, x = half the outgoing leg (where it is back on
  the line, a modelling assumption of PX4's line following).
* Planes (both firmwares; PX4 ignores param2 for fixed wing): a turn of radius
  r = v²/(g·tan(bank)) tangent to both legs, e = x = r·tan(θ/2) for a heading change θ;
  beyond half a leg: not modelled.

Not modelled: wind, position error beyond ``tolerance_m`` (the corridor is grown by it),
PX4's trajectory overshoot, altitude acceptance and terrain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavplan.mission.items import ARDUPILOT, FIRMWARES, PX4

COPTER = "copter"
PLANE = "plane"
VEHICLES = (COPTER, PLANE)

STANDARD_GRAVITY = 9.80665  # m/s²

# Default bank limits of planes, degrees: ArduPlane ROLL_LIMIT_DEG, PX4 FW_R_LIM.
DEFAULT_BANK_DEG = {ARDUPILOT: 45.0, PX4: 50.0}

# The ``autopilot:`` parameter names of a mission file (SI units: m, m/s, m/s²).
PARAMETER_NAMES = (
    "WPNAV_SPEED",
    "WPNAV_ACCEL",
    "WPNAV_ACCEL_C",
    "WPNAV_RADIUS",
    "MPC_XY_CRUISE",
    "MPC_ACC_HOR",
    "NAV_ACC_RAD",
)


@dataclass(frozen=True)
class AutopilotSettings:
    """The autopilot parameters the corner model reads, in SI units, with their firmware
    defaults (ArduCopter 4.5: WPNAV_SPEED 1000 cm/s, WPNAV_ACCEL 250 cm/s², WPNAV_ACCEL_C 0
    meaning 2 × WPNAV_ACCEL since PR #25928, WPNAV_RADIUS 200 cm; PX4: MPC_XY_CRUISE 5 m/s,
    MPC_ACC_HOR 3 m/s², NAV_ACC_RAD 10 m). ``vehicle`` copter or plane; ``bank_deg`` a
    plane's bank limit (None: the firmware's default); ``tolerance_m`` the position error the
    corridor is grown by (what the model does not bound)."""

    WPNAV_SPEED: float = 10.0
    WPNAV_ACCEL: float = 2.5
    WPNAV_ACCEL_C: float = 0.0
    WPNAV_RADIUS: float = 2.0
    MPC_XY_CRUISE: float = 5.0
    MPC_ACC_HOR: float = 3.0
    NAV_ACC_RAD: float = 10.0
    vehicle: str = COPTER
    bank_deg: float | None = None
    tolerance_m: float = 0.0

    def __post_init__(self) -> None:
        # Programming errors: a mission file's values are checked with file and field.
        if self.vehicle not in VEHICLES:
            raise ValueError(f"vehicle must be one of {VEHICLES}, got {self.vehicle!r}")
        for name in PARAMETER_NAMES:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.bank_deg is not None and not 0 < self.bank_deg < 90:
            raise ValueError(f"bank_deg must lie in (0, 90), got {self.bank_deg!r}")
        if not (math.isfinite(self.tolerance_m) and self.tolerance_m >= 0):
            raise ValueError(f"tolerance_m must be >= 0, got {self.tolerance_m!r}")

    @property
    def corner_accel(self) -> float:
        """ArduPilot's cornering acceleration: WPNAV_ACCEL_C, or 2 × WPNAV_ACCEL when 0."""
        return self.WPNAV_ACCEL_C if self.WPNAV_ACCEL_C > 0 else 2.0 * self.WPNAV_ACCEL

    def bank(self, firmware: str) -> float:
        """A plane's bank limit in degrees."""
        return self.bank_deg if self.bank_deg is not None else DEFAULT_BANK_DEG[firmware]

    def acceptance(self, param2: np.ndarray) -> np.ndarray:
        """(N,) PX4's acceptance radius per waypoint: param2 where set (> 0), else NAV_ACC_RAD."""
        param2 = np.asarray(param2, dtype=float)
        return np.where(param2 > 0, param2, self.NAV_ACC_RAD)


def turn_radius(speed: float, bank_deg: float) -> float:
    """A coordinated turn's radius in metres, v²/(g·tan(bank))."""
    return speed * speed / (STANDARD_GRAVITY * math.tan(math.radians(bank_deg)))


@dataclass(frozen=True)
class CornerRegions:
    """The corner bound at each interior waypoint ``index`` (K,) of a polyline: the triangle
    (``entry``, ``corner``, ``exit``), each (K, 3). ``modelled`` (K,) False where the model
    cannot bound the corner (the triangle then spans both half legs, and is not a bound)."""

    index: np.ndarray
    entry: np.ndarray
    corner: np.ndarray
    exit: np.ndarray
    modelled: np.ndarray

    @property
    def triangles(self) -> np.ndarray:
        """(K, 3, 3) the triangles' vertices entry, corner, exit."""
        return np.stack([self.entry, self.corner, self.exit], axis=1)


def corner_regions(
    waypoints: np.ndarray,
    firmware: str,
    settings: AutopilotSettings,
    param2: np.ndarray,
    hold_s: np.ndarray,
    speed: float,
) -> CornerRegions:
    """The corner bound at every interior waypoint of ``waypoints`` (N, 3), flown by
    ``firmware`` with ``settings``, each waypoint's acceptance radius ``param2`` (N,) and hold
    ``hold_s`` (N,) seconds, at ``speed`` m/s (a plane's turn radius)."""
    if firmware not in FIRMWARES:
        raise ValueError(f"firmware must be one of {FIRMWARES}, got {firmware!r}")
    w = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    index = np.arange(1, max(len(w) - 1, 1))
    if len(w) < 3:
        empty = np.zeros((0, 3))
        return CornerRegions(np.zeros(0, int), empty, empty, empty, np.zeros(0, bool))
    corner = w[index]
    incoming, outgoing = corner - w[index - 1], w[index + 1] - corner
    length_in = np.linalg.norm(incoming, axis=1)
    length_out = np.linalg.norm(outgoing, axis=1)
    u_in = incoming / np.where(length_in > 0, length_in, 1.0)[:, None]
    u_out = outgoing / np.where(length_out > 0, length_out, 1.0)[:, None]
    half_in, half_out = 0.5 * length_in, 0.5 * length_out
    hold = np.asarray(hold_s, dtype=float)[index] > 0
    modelled = np.ones(len(index), dtype=bool)
    if settings.vehicle == PLANE:
        radius = turn_radius(speed, settings.bank(firmware))
        cosine = np.clip(np.einsum("kj,kj->k", u_in, u_out), -1.0, 1.0)
        heading_change = np.arccos(cosine)
        # tan(θ/2) of a full reversal is infinite: never within half a leg.
        reach = radius * np.tan(np.minimum(heading_change, math.pi - 1e-9) / 2.0)
        along_in = along_out = reach
    elif firmware == ARDUPILOT:
        along_in, along_out = half_in, half_out
    else:
        # The switch where the horizontal distance is the radius; the turn's circle is
        # tangent to both legs as far from the corner (computeMaxSpeedInWaypoint's d).
        accept = settings.acceptance(np.asarray(param2, dtype=float)[index])
        along_in = along_out = _scaled(accept, _along_per_horizontal(u_in))
    if settings.vehicle == PLANE or firmware == PX4:
        modelled = (along_in <= half_in + 1e-12) & (along_out <= half_out + 1e-12)
        along_in = np.where(modelled, along_in, half_in)
        along_out = np.where(modelled, along_out, half_out)
    # A hold: ArduPilot stops at the waypoint and sweeps the legs only; PX4 leaves from within
    # its radius and rejoins the outgoing line (planes do not hover).
    if settings.vehicle == COPTER and firmware == ARDUPILOT:
        along_in = np.where(hold, 0.0, along_in)
        along_out = np.where(hold, 0.0, along_out)
    elif settings.vehicle == COPTER:
        along_out = np.where(hold & modelled, half_out, along_out)
    along_in = np.minimum(along_in, length_in)
    along_out = np.minimum(along_out, length_out)
    return CornerRegions(
        index=index,
        entry=corner - along_in[:, None] * u_in,
        corner=corner,
        exit=corner + along_out[:, None] * u_out,
        modelled=modelled,
    )


def largest_modelled_acceptance(waypoints: np.ndarray) -> np.ndarray:
    """(N,) the largest PX4 acceptance radius at each waypoint whose turn the model bounds
    (its switch within half of either leg); 0 at the start and the goal."""
    w = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    largest = np.zeros(len(w))
    if len(w) < 3:
        return largest
    incoming, outgoing = w[1:-1] - w[:-2], w[2:] - w[1:-1]
    half = 0.5 * np.minimum(np.linalg.norm(incoming, axis=1), np.linalg.norm(outgoing, axis=1))
    largest[1:-1] = (
        half
        * np.hypot(incoming[:, 0], incoming[:, 1])
        / np.maximum(np.linalg.norm(incoming, axis=1), 1e-300)
    )
    return largest


def _scaled(radius: np.ndarray, factor: np.ndarray) -> np.ndarray:
    """(K,) radius × factor, 0 where the radius is 0 (even when the factor is inf)."""
    with np.errstate(invalid="ignore"):
        return np.where(radius > 0, radius * factor, 0.0)


def _along_per_horizontal(unit: np.ndarray) -> np.ndarray:
    """(K,) metres along each unit direction per metre of horizontal distance (inf when
    vertical): PX4 accepts a waypoint by its horizontal distance."""
    horizontal = np.hypot(unit[:, 0], unit[:, 1])
    with np.errstate(divide="ignore"):
        return np.where(horizontal > 0, 1.0 / horizontal, np.inf)

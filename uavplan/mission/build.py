"""Waypoints in local ENU metres -> a Mission of MAVLink items.

The items, in order (user-needs 6):

1. ``NAV_TAKEOFF`` (optional) at the start's latitude/longitude, to the takeoff altitude
   (default: the start's z). ArduCopter climbs vertically where it stands; PX4 uses the position.
2. ``DO_CHANGE_SPEED`` (optional) to the cruise speed, right after the takeoff: a DO command
   runs while the NAV command before it executes, so the vehicle flies the whole path at it.
3. One ``NAV_WAYPOINT`` per waypoint, the start included (so the path begins where the planner
   said, wherever the takeoff put the vehicle), with the acceptance radius set explicitly
   (user-needs 15) and yaw NaN (the autopilot's own yaw behaviour).
4. ``NAV_LAND`` at the goal's latitude/longitude (altitude 0: touch down below the goal),
   ``NAV_RETURN_TO_LAUNCH``, or nothing.

Positioned items use MAV_FRAME_GLOBAL_RELATIVE_ALT with altitude = the world's z. Items
without a position (speed change, RTL) use MAV_FRAME_MISSION, as QGroundControl writes them.
No home item is added here: the uploader and the .waypoints writer apply that policy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavplan.errors import InputError
from uavplan.mission.geo import world_to_geodetic
from uavplan.mission.items import (
    ARDUPILOT,
    DEFAULT_HOME,
    FIRMWARES,
    NAN,
    Command,
    Frame,
    Home,
    Mission,
    MissionItem,
    degrees_to_e7,
)

FINISH_LAND = "land"
FINISH_RTL = "rtl"
FINISH_NONE = "none"
FINISHES = (FINISH_LAND, FINISH_RTL, FINISH_NONE)

# DO_CHANGE_SPEED param1: speed type 1 = ground speed; param3: -1 = leave the throttle alone.
SPEED_TYPE_GROUND = 1.0
THROTTLE_UNCHANGED = -1.0


@dataclass(frozen=True)
class MissionSettings:
    """How to turn a path into a mission.

    ``takeoff_alt_m`` None takes off to the start's z. Speeds are in m/s: ``cruise_speed`` is
    the speed the path is flown at (the DO_CHANGE_SPEED item and QGC's cruiseSpeed);
    ``hover_speed`` only fills QGC's hoverSpeed. ``acceptance_radius_m`` is each waypoint's
    param2 (0 lets the autopilot use its own default). ``origin`` is the anchor of a
    geo-referenced world's frame (None: the waypoints are about home).
    """

    home: Home = DEFAULT_HOME
    origin: Home | None = None
    takeoff_alt_m: float | None = None
    include_takeoff: bool = True
    cruise_speed: float = 5.0
    hover_speed: float = 3.0
    finish: str = FINISH_LAND
    firmware: str = ARDUPILOT
    acceptance_radius_m: float = 0.5
    include_speed_change: bool = True

    def __post_init__(self) -> None:
        # Programming errors: user input is validated (with file and field) by the config loader.
        if self.finish not in FINISHES:
            raise ValueError(f"finish must be one of {FINISHES}, got {self.finish!r}")
        if self.firmware not in FIRMWARES:
            raise ValueError(f"firmware must be one of {FIRMWARES}, got {self.firmware!r}")
        for name in ("cruise_speed", "hover_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not (math.isfinite(self.acceptance_radius_m) and self.acceptance_radius_m >= 0):
            raise ValueError(f"acceptance_radius_m must be >= 0, got {self.acceptance_radius_m!r}")
        if self.takeoff_alt_m is not None and not math.isfinite(self.takeoff_alt_m):
            raise ValueError(f"takeoff_alt_m must be finite, got {self.takeoff_alt_m!r}")


def _positioned(
    command: Command, params: tuple[float, float, float, float], lat: float, lon: float, alt: float
) -> MissionItem:
    return MissionItem(
        command=int(command),
        frame=int(Frame.GLOBAL_RELATIVE_ALT),
        params=params,
        lat_e7=degrees_to_e7(lat),
        lon_e7=degrees_to_e7(lon),
        alt_m=float(alt),
    )


def build_mission(
    waypoints_enu: np.ndarray,
    settings: MissionSettings,
    hold_s: np.ndarray | None = None,
    acceptance_m: np.ndarray | None = None,
) -> Mission:
    """Build the mission flying ``waypoints_enu``.

    waypoints_enu: (N, 3) [x east, y north, z up] world metres (about the settings' origin,
    else about home), N >= 1; the first is the start, the last the goal. ``hold_s`` and
    ``acceptance_m`` (N,), if given, are each waypoint's param1 and param2 (the corridor's
    repairs); else 0 and the settings' radius. Raises InputError when the takeoff altitude is
    not above home.
    """
    waypoints = np.asarray(waypoints_enu, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[1] != 3 or len(waypoints) == 0:
        raise ValueError(f"waypoints_enu must have shape (N, 3) with N >= 1, got {waypoints.shape}")
    if not np.all(np.isfinite(waypoints)):
        raise ValueError("waypoints_enu must be finite")

    # (N, 3) lat, lon, alt above home
    geodetic = world_to_geodetic(waypoints, settings.home, settings.origin)
    start, goal = geodetic[0], geodetic[-1]
    items: list[MissionItem] = []

    if settings.include_takeoff:
        takeoff_alt = float(start[2]) if settings.takeoff_alt_m is None else settings.takeoff_alt_m
        if takeoff_alt <= 0:
            source = "the start's z" if settings.takeoff_alt_m is None else "takeoff_alt"
            raise InputError(
                f"takeoff altitude {takeoff_alt:g} m ({source}) is not above home: "
                "set takeoff_alt to a positive height"
            )
        # param1 pitch (planes only), param4 yaw NaN = keep the current heading.
        items.append(
            _positioned(Command.NAV_TAKEOFF, (0.0, 0.0, 0.0, NAN), start[0], start[1], takeoff_alt)
        )

    if settings.include_speed_change:
        items.append(
            MissionItem(
                command=int(Command.DO_CHANGE_SPEED),
                frame=int(Frame.MISSION),
                params=(SPEED_TYPE_GROUND, float(settings.cruise_speed), THROTTLE_UNCHANGED, 0.0),
            )
        )

    # param1 hold (s), param2 acceptance radius, param3 pass radius 0 (through the point),
    # param4 yaw NaN.
    holds = np.zeros(len(waypoints)) if hold_s is None else np.asarray(hold_s, dtype=float)
    radii = (
        np.full(len(waypoints), float(settings.acceptance_radius_m))
        if acceptance_m is None
        else np.asarray(acceptance_m, dtype=float)
    )
    for (lat, lon, alt), hold, radius in zip(geodetic, holds, radii, strict=True):
        params = (float(hold), float(radius), 0.0, NAN)
        items.append(_positioned(Command.NAV_WAYPOINT, params, lat, lon, alt))

    if settings.finish == FINISH_LAND:
        # param1 abort altitude 0 (default), param2 precision landing off, param4 yaw NaN.
        items.append(_positioned(Command.NAV_LAND, (0.0, 0.0, 0.0, NAN), goal[0], goal[1], 0.0))
    elif settings.finish == FINISH_RTL:
        items.append(
            MissionItem(command=int(Command.NAV_RETURN_TO_LAUNCH), frame=int(Frame.MISSION))
        )

    return Mission(
        items=tuple(items),
        home=settings.home,
        firmware=settings.firmware,
        cruise_speed=float(settings.cruise_speed),
        hover_speed=float(settings.hover_speed),
    )

"""Mission items as values, independent of pymavlink and of any file format.

Positions are held as integer degrees × 1e7 (as MISSION_ITEM_INT carries them), never as
float32, so a mission survives upload, download and file round trips bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum


class Command(IntEnum):
    """The MAV_CMD values uavplan writes (numbers from MAVLink's common.xml)."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    DO_CHANGE_SPEED = 178


class Frame(IntEnum):
    """The MAV_FRAME values used in missions."""

    GLOBAL = 0  # altitude AMSL; ArduPilot's home item at seq 0 uses it
    MISSION = 2  # no position: DO_ commands
    GLOBAL_RELATIVE_ALT = 3  # altitude relative to home


# Autopilot names as used in configs and on the command line.
ARDUPILOT = "ardupilot"
PX4 = "px4"
FIRMWARES = (ARDUPILOT, PX4)

# MAV_AUTOPILOT values, for heartbeats and QGroundControl's firmwareType field.
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
# MAV_TYPE_QUADROTOR, QGroundControl's vehicleType for a multicopter.
MAV_TYPE_QUADROTOR = 2

NAN = math.nan


def degrees_to_e7(degrees: float) -> int:
    """Degrees to the integer degrees × 1e7 of MISSION_ITEM_INT (rounded, not truncated)."""
    return int(round(degrees * 1e7))


def e7_to_degrees(value: int) -> float:
    return value / 1e7


@dataclass(frozen=True)
class MissionItem:
    """One mission item, as MISSION_ITEM_INT carries it (seq aside).

    ``params`` are param1..param4 (NaN where unset); ``lat_e7``/``lon_e7`` are x/y in integer
    degrees × 1e7 (0 for items without a position); ``alt_m`` is z in metres in ``frame``.
    """

    command: int
    frame: int
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    lat_e7: int = 0
    lon_e7: int = 0
    alt_m: float = 0.0
    autocontinue: bool = True

    @property
    def has_position(self) -> bool:
        return self.frame != Frame.MISSION


@dataclass(frozen=True)
class Home:
    """The home position: latitude and longitude in degrees × 1e7, altitude AMSL in metres."""

    lat_e7: int
    lon_e7: int
    alt_amsl_m: float

    @classmethod
    def from_degrees(cls, lat: float, lon: float, alt_amsl_m: float) -> Home:
        return cls(degrees_to_e7(lat), degrees_to_e7(lon), float(alt_amsl_m))

    @property
    def lat(self) -> float:
        return e7_to_degrees(self.lat_e7)

    @property
    def lon(self) -> float:
        return e7_to_degrees(self.lon_e7)


# ArduPilot SITL's default home (design.md), used when a mission names none.
DEFAULT_HOME = Home.from_degrees(-35.363261, 149.165230, 584.0)


@dataclass(frozen=True)
class Mission:
    """A mission as a ground station holds it: the items, *without* any home item at seq 0.

    Firmware policy (ArduPilot's home at seq 0) is applied by the uploader and the
    .waypoints writer, not stored here.
    """

    items: tuple[MissionItem, ...]
    home: Home = DEFAULT_HOME
    firmware: str = ARDUPILOT
    vehicle_type: int = MAV_TYPE_QUADROTOR
    cruise_speed: float = 5.0
    hover_speed: float = 3.0

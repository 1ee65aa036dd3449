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
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    # Geofence and rally items (mission_type FENCE and RALLY; common.xml).
    NAV_FENCE_RETURN_POINT = 5000
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001  # param1: vertex count of its polygon
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
    NAV_FENCE_CIRCLE_INCLUSION = 5003  # param1: radius in metres
    NAV_FENCE_CIRCLE_EXCLUSION = 5004
    NAV_RALLY_POINT = 5100


class Frame(IntEnum):
    """The MAV_FRAME values used in missions."""

    GLOBAL = 0  # altitude AMSL; ArduPilot's home item at seq 0 uses it
    MISSION = 2  # no position: DO_ commands
    GLOBAL_RELATIVE_ALT = 3  # altitude relative to home
    GLOBAL_TERRAIN_ALT = 10  # altitude above terrain (read from files; uavplan never writes it)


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
    For MAV_FRAME_MISSION items x/y are what MISSION_ITEM_INT carries there: param5/param6 as
    plain integers, not scaled (normally 0), as PX4 and the file formats read them.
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
class FencePolygon:
    """A fence polygon: vertices as (lat_e7, lon_e7), in order, not closed (first != last)."""

    vertices: tuple[tuple[int, int], ...]
    inclusion: bool = True


@dataclass(frozen=True)
class FenceCircle:
    """A fence circle: centre (lat_e7, lon_e7) and radius in metres."""

    center: tuple[int, int]
    radius_m: float
    inclusion: bool = True


@dataclass(frozen=True)
class GeoFence:
    """Where the vehicle may fly: inclusion and exclusion polygons and circles.

    ``ceiling_m`` (metres above home) is not a fence item: the fence protocol cannot carry
    it, the .plan does not hold it; it is the parameter to set (ArduPilot FENCE_ALT_MAX, PX4
    GF_MAX_VER_DIST), kept here so the commands can say so.
    """

    polygons: tuple[FencePolygon, ...] = ()
    circles: tuple[FenceCircle, ...] = ()
    ceiling_m: float | None = None

    @property
    def empty(self) -> bool:
        return not self.polygons and not self.circles


@dataclass(frozen=True)
class RallyPoint:
    """A rally point: latitude and longitude in degrees x 1e7, altitude above home in metres."""

    lat_e7: int
    lon_e7: int
    alt_m: float


@dataclass(frozen=True)
class Safety:
    """Whether a mission may be flown: one line per reason it must not be (empty: it may).

    Each reason starts with the name of the check that gave it (``"limits: ..."``); the checks
    that ran are in ``checks``. Built by the run API (``uavplan.run.plan_mission``); a mission
    read from a file or made by hand carries no verdict, which lets it be flown.
    """

    reasons: tuple[str, ...] = ()
    checks: tuple[str, ...] = ()

    @property
    def flyable(self) -> bool:
        return not self.reasons


@dataclass(frozen=True)
class Mission:
    """A mission as a ground station holds it: the items, *without* any home item at seq 0,
    and the geofence and rally points that go with it (empty when there are none).

    Firmware policy (ArduPilot's home at seq 0) is applied by the uploader and the
    .waypoints writer, not stored here. ``safety`` is the run API's verdict on it; files do
    not hold it.
    """

    items: tuple[MissionItem, ...]
    home: Home = DEFAULT_HOME
    firmware: str = ARDUPILOT
    vehicle_type: int = MAV_TYPE_QUADROTOR
    cruise_speed: float = 5.0
    hover_speed: float = 3.0
    fence: GeoFence = GeoFence()
    rally: tuple[RallyPoint, ...] = ()
    safety: Safety = Safety()


def x_y_as_params(item: MissionItem) -> tuple[float, float]:
    """param5/param6 as mission files write them: degrees for positioned items, the plain
    integers for MAV_FRAME_MISSION items."""
    if item.has_position:
        return e7_to_degrees(item.lat_e7), e7_to_degrees(item.lon_e7)
    return float(item.lat_e7), float(item.lon_e7)


def x_y_from_params(frame: int, param5: float, param6: float) -> tuple[int, int]:
    """The inverse of :func:`x_y_as_params`: MISSION_ITEM_INT's x/y for a file's param5/param6.

    Raises ValueError where MISSION_ITEM_INT cannot carry the value (a fraction on a
    MAV_FRAME_MISSION item, or a non-finite number).
    """
    if not (math.isfinite(param5) and math.isfinite(param6)):
        raise ValueError("param5/param6 must be finite numbers")
    if frame != Frame.MISSION:
        return degrees_to_e7(param5), degrees_to_e7(param6)
    if not (float(param5).is_integer() and float(param6).is_integer()):
        raise ValueError(
            "param5/param6 of a MAV_FRAME_MISSION item must be whole numbers "
            "(MISSION_ITEM_INT carries them as integers)"
        )
    if max(abs(param5), abs(param6)) >= 2**31:
        raise ValueError("param5/param6 of a MAV_FRAME_MISSION item must fit in 32 bits")
    return int(param5), int(param6)

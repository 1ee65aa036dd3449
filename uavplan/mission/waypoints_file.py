"""``QGC WPL 110`` (.waypoints) files, as Mission Planner, MAVProxy and QGroundControl read them.

    QGC WPL 110
    0 1 0 16 0.000000 0.000000 0.000000 0.000000 -35.3632610 149.1652300 584.000000 1
    1 0 3 22 0.000000 0.000000 0.000000 0.000000 -35.3632610 149.1652300 2.000000 1
    ...

A header line, then one line per item with 12 fields, TAB-separated (spaces above): seq,
current, frame, command, param1-4, x (latitude deg), y (longitude deg), z (altitude),
autocontinue. The first line is always home (seq 0, current 1 as Mission Planner writes it,
frame 0 GLOBAL, command 16, home's latitude/longitude/altitude AMSL); the mission's items
follow from seq 1. QGC and pymavlink read the first line as home too.

Latitude and longitude are written with 7 decimals straight from the integer degrees × 1e7,
so they read back to the same integers exactly. Params and altitudes have 6 decimals.

NaN: the format has no "unset". Mission Planner writes 0, and the readers' number parsers
differ on "nan" (Mission Planner's fails), so the writer writes NaN params as 0 and the reader
reads numbers as they are. uavplan's only NaN params are yaw (param4): ArduCopter ignores
yaw on takeoff and waypoints, so nothing changes for ArduPilot. PX4 would read 0 as "face
north": for PX4 prefer the .plan file, which keeps NaN (as null).

The format holds the mission only: no geofence, no rally points. :func:`files.write_mission`
says so (a warning) when a mission with either is written to a .waypoints file.

The file does not say which autopilot it is for; it is ArduPilot's format, so the reader's
Mission says ArduPilot unless told otherwise, with the default cruise and hover speeds.
"""

from __future__ import annotations

import math
import os

from uavplan.errors import InputError
from uavplan.fileio import atomic_write_text, read_text_file
from uavplan.mission.items import (
    ARDUPILOT,
    FIRMWARES,
    Command,
    Frame,
    Home,
    Mission,
    MissionItem,
    x_y_from_params,
)

HEADER = "QGC WPL 110"
FIELD_COUNT = 12
_FIELD_NAMES = (
    "seq",
    "current",
    "frame",
    "command",
    "param1",
    "param2",
    "param3",
    "param4",
    "latitude",
    "longitude",
    "altitude",
    "autocontinue",
)
_INTEGER_FIELDS = frozenset({0, 1, 2, 3, 11})
# Global frames (x/y are latitude/longitude) and MAV_FRAME_MISSION, as the .plan reader.
SUPPORTED_FRAMES = frozenset({0, 2, 3, 5, 6, 10, 11})


def _e7_text(value_e7: int) -> str:
    """Integer degrees × 1e7 as exact decimal degrees, 7 decimals."""
    sign = "-" if value_e7 < 0 else ""
    whole, fraction = divmod(abs(int(value_e7)), 10_000_000)
    return f"{sign}{whole}.{fraction:07d}"


def _number_text(value: float) -> str:
    return f"{0.0 if math.isnan(value) else value:.6f}"


def _line(seq: int, current: int, item: MissionItem) -> str:
    if item.has_position:
        x_text, y_text = _e7_text(item.lat_e7), _e7_text(item.lon_e7)
    else:  # MAV_FRAME_MISSION: x/y are plain integers
        x_text, y_text = str(int(item.lat_e7)), str(int(item.lon_e7))
    fields = [
        str(seq),
        str(current),
        str(int(item.frame)),
        str(int(item.command)),
        *(_number_text(p) for p in item.params),
        x_text,
        y_text,
        _number_text(item.alt_m),
        "1" if item.autocontinue else "0",
    ]
    return "\t".join(fields)


def format_waypoints(mission: Mission) -> str:
    """The .waypoints text of ``mission``: header, home line, one line per item."""
    home = mission.home
    home_item = MissionItem(
        command=int(Command.NAV_WAYPOINT),
        frame=int(Frame.GLOBAL),
        lat_e7=home.lat_e7,
        lon_e7=home.lon_e7,
        alt_m=float(home.alt_amsl_m),
    )
    lines = [HEADER, _line(0, 1, home_item)]
    lines += [_line(seq, 0, item) for seq, item in enumerate(mission.items, start=1)]
    return "\n".join(lines) + "\n"


def write_waypoints(path: str | os.PathLike[str], mission: Mission) -> None:
    """Write ``mission`` as a QGC WPL 110 file, atomically."""
    atomic_write_text(path, format_waypoints(mission))


def _parse_fields(fields: list[str], where: str) -> list[float]:
    values: list[float] = []
    for index, text in enumerate(fields):
        name = _FIELD_NAMES[index]
        try:
            if index in _INTEGER_FIELDS:
                values.append(float(int(text)))
                continue
            value = float(text)
        except ValueError:
            kind = "a whole number" if index in _INTEGER_FIELDS else "a number"
            raise InputError(f"{where}: {name}: must be {kind}, got {text!r}") from None
        if math.isinf(value):
            raise InputError(f"{where}: {name}: must be a finite number, got {text!r}")
        values.append(value)
    return values


def _check_position(frame: int, values: list[float], where: str) -> tuple[int, int]:
    latitude, longitude = values[8], values[9]
    if frame != Frame.MISSION:
        if not -90.0 <= latitude <= 90.0:
            raise InputError(f"{where}: latitude: {latitude!r} is outside [-90, 90]")
        if not -180.0 <= longitude <= 180.0:
            raise InputError(f"{where}: longitude: {longitude!r} is outside [-180, 180]")
    try:
        return x_y_from_params(frame, latitude, longitude)
    except ValueError as error:
        raise InputError(f"{where}: {error}") from None


def parse_waypoints(text: str, source: str = "waypoints", *, firmware: str = ARDUPILOT) -> Mission:
    """The Mission in QGC WPL 110 ``text`` (home from its first line).

    Raises InputError naming ``source``, the line and the field on a broken file.
    """
    if firmware not in FIRMWARES:
        raise ValueError(f"firmware must be one of {FIRMWARES}, got {firmware!r}")
    lines = text.splitlines()
    header = lines[0].strip() if lines else ""
    if header != HEADER:
        found = repr(header[:40]) if header else "nothing"
        raise InputError(f"{source}: line 1: must be the header {HEADER!r}, got {found}")

    home: Home | None = None
    items: list[MissionItem] = []
    for number, line in enumerate(lines[1:], start=2):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):  # MAVProxy writes "# comment" lines
            continue
        where = f"{source}: line {number}"
        fields = stripped.split()
        if len(fields) != FIELD_COUNT:
            raise InputError(
                f"{where}: must have {FIELD_COUNT} TAB-separated fields, got {len(fields)}"
            )
        values = _parse_fields(fields, where)
        seq, frame, command = int(values[0]), int(values[2]), int(values[3])
        expected_seq = 0 if home is None else len(items) + 1
        if seq != expected_seq:
            raise InputError(f"{where}: seq: must be {expected_seq}, got {seq}")
        if frame not in SUPPORTED_FRAMES:
            raise InputError(
                f"{where}: frame: MAV_FRAME {frame} is not supported (uavplan reads global "
                "frames 0, 3, 10 and their _INT twins, and 2 MISSION)"
            )
        if home is None:
            if math.isnan(values[10]):
                raise InputError(f"{where}: altitude: home's altitude must be a number")
            lat_e7, lon_e7 = _check_position(int(Frame.GLOBAL), values, where)
            home = Home(lat_e7, lon_e7, values[10])
            continue
        lat_e7, lon_e7 = _check_position(frame, values, where)
        items.append(
            MissionItem(
                command=command,
                frame=frame,
                params=(values[4], values[5], values[6], values[7]),
                lat_e7=lat_e7,
                lon_e7=lon_e7,
                alt_m=values[10],
                autocontinue=values[11] != 0,
            )
        )
    if home is None:
        raise InputError(f"{source}: no home line (seq 0) after the header")
    return Mission(items=tuple(items), home=home, firmware=firmware)


def read_waypoints(path: str | os.PathLike[str], *, firmware: str = ARDUPILOT) -> Mission:
    """Read a QGC WPL 110 file (see :func:`parse_waypoints`); errors name the file."""
    return parse_waypoints(read_text_file(path), os.fspath(path), firmware=firmware)

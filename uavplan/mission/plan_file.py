"""QGroundControl ``.plan`` files: writer and reader.

Written to open in QGroundControl without complaint (fields checked against its loaders:
PlanMasterController::loadFromFile, MissionController::_loadJsonMissionFileV2,
SimpleMissionItem::load, MissionItem::load, GeoFenceController/RallyPointController::load):

- ``fileType`` "Plan", ``version`` 1, ``groundStation`` "QGroundControl"; ``mission``,
  ``geoFence`` and ``rallyPoints`` are all present (QGC requires the three).
- ``mission``: ``version`` 2, ``firmwareType`` (3 ArduPilot, 12 PX4), ``vehicleType``,
  ``cruiseSpeed``, ``hoverSpeed``, ``plannedHomePosition`` [lat, lon, alt AMSL],
  ``globalPlanAltitudeMode`` (the items' mode when they share one frame: 1 relative, 2 AMSL,
  4 terrain; else 0 mixed), ``items``.
- Each item is a "SimpleItem": ``autoContinue``, ``command``, ``doJumpId`` (1..n),
  ``frame``, ``params`` (7: param1-4, latitude and longitude in degrees, altitude), NaN
  written as null (user-needs 11; QGC reads null back as NaN). Items with a position and a
  known altitude also carry ``Altitude``, ``AltitudeMode`` (1 relative, 2 AMSL, 4 terrain)
  and ``AMSLAltAboveTerrain`` null, as QGC writes them; QGC requires all three or none.
- ``geoFence`` at version 2 (QGC ignores version 1): ``polygons`` as
  ``{"inclusion", "polygon": [[lat, lon], ...], "version": 1}`` and ``circles`` as
  ``{"circle": {"center": [lat, lon], "radius"}, "inclusion", "version": 1}``
  (QGCFencePolygon/QGCFenceCircle::saveToJson); ``rallyPoints`` at version 2 with
  ``points`` as [lat, lon, alt above home]. The fence's ceiling is not part of a .plan.
- ``json.dumps(..., allow_nan=False, indent=4, sort_keys=True)``: strict JSON in QGC's key order.

The reader takes what QGroundControl writes, old formats included (params as param1..param4
keys; latitude/longitude/altitude in a ``coordinate`` array). It reads the fence and rally
points at version 2 into the Mission; a section at version 1, which QGroundControl itself
ignores, is read past with a warning.

ComplexItem entries (survey, corridor scan, structure scan, landing patterns) hold *patterns*
that QGroundControl expands into items only when it uploads; uavplan cannot expand them. A
mission read without them would fly something else than the plan shows, so by default the
reader refuses such a file with an InputError naming the item. ``skip_complex_items=True``
drops them instead, with one warning each.

DO_JUMP: in a .plan its param1 is the target's doJumpId; in a Mission it is the target's
1-based item number (the seq an ArduPilot upload gives it, home being seq 0).
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Callable
from typing import Any

from uavplan.fields import (
    Where,
    check_latitude,
    check_longitude,
    describe,
    expect_bool,
    expect_integer,
    expect_list,
    expect_mapping,
    expect_number,
    expect_string,
)
from uavplan.fileio import atomic_write_text, read_text_file
from uavplan.mission.items import (
    ARDUPILOT,
    MAV_AUTOPILOT_ARDUPILOTMEGA,
    MAV_AUTOPILOT_PX4,
    MAV_TYPE_QUADROTOR,
    PX4,
    Command,
    Frame,
    GeoFence,
    Home,
    Mission,
    MissionItem,
    RallyPoint,
    degrees_to_e7,
    e7_to_degrees,
    x_y_as_params,
    x_y_from_params,
)
from uavplan.mission.zones import ZoneLayout, read_circles, read_polygons

PLAN_FILE_TYPE = "Plan"
PLAN_FILE_VERSION = 1
MISSION_VERSION = 2
FENCE_RALLY_VERSION = 2
GROUND_STATION = "QGroundControl"

FIRMWARE_TYPES = {ARDUPILOT: MAV_AUTOPILOT_ARDUPILOTMEGA, PX4: MAV_AUTOPILOT_PX4}
_FIRMWARE_BY_TYPE = {number: name for name, number in FIRMWARE_TYPES.items()}

# QGroundControlQmlGlobal::AltMode: 0 mixed, 1 relative, 2 absolute, 3 calculated above
# terrain (saved with frame 0), 4 terrain frame.
ALTITUDE_MODE_MIXED = 0
ALTITUDE_MODE_RELATIVE = 1
_ALTITUDE_MODE_BY_FRAME = {
    int(Frame.GLOBAL): 2,
    int(Frame.GLOBAL_RELATIVE_ALT): ALTITUDE_MODE_RELATIVE,
    int(Frame.GLOBAL_TERRAIN_ALT): 4,
}
# Frames a Mission can hold: global ones (x/y are latitude/longitude) and MAV_FRAME_MISSION.
# 5, 6, 11 are the deprecated _INT twins of 0, 3, 10.
SUPPORTED_FRAMES = frozenset({0, 2, 3, 5, 6, 10, 11})

WarningSink = Callable[[str], None]


class MissionFileWarning(UserWarning):
    """Something in a mission file was read with a caveat or left out."""


def _default_warning_sink(message: str) -> None:
    warnings.warn(MissionFileWarning(message), stacklevel=2)


def _null_for_nan(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


# ---------------------------------------------------------------------------------- writing


def _item_to_plan(item: MissionItem, do_jump_id: int) -> dict[str, Any]:
    param5, param6 = x_y_as_params(item)
    entry: dict[str, Any] = {
        "autoContinue": bool(item.autocontinue),
        "command": int(item.command),
        "doJumpId": do_jump_id,
        "frame": int(item.frame),
        "params": [_null_for_nan(p) for p in (*item.params, param5, param6, item.alt_m)],
        "type": "SimpleItem",
    }
    altitude_mode = _ALTITUDE_MODE_BY_FRAME.get(int(item.frame))
    # QGC validates Altitude as a number: with an unknown altitude leave the three keys out,
    # and QGC takes the altitude from param7.
    if altitude_mode is not None and math.isfinite(item.alt_m):
        entry["AMSLAltAboveTerrain"] = None
        entry["Altitude"] = float(item.alt_m)
        entry["AltitudeMode"] = altitude_mode
    return entry


def _latlon(point: tuple[int, int]) -> list[float]:
    return [e7_to_degrees(point[0]), e7_to_degrees(point[1])]


def fence_to_plan(fence: GeoFence) -> dict[str, Any]:
    """QGroundControl's ``geoFence`` section (version 2) for ``fence``."""
    return {
        "circles": [
            {
                "circle": {"center": _latlon(c.center), "radius": float(c.radius_m)},
                "inclusion": bool(c.inclusion),
                "version": 1,
            }
            for c in fence.circles
        ],
        "polygons": [
            {
                "inclusion": bool(p.inclusion),
                "polygon": [_latlon(v) for v in p.vertices],
                "version": 1,
            }
            for p in fence.polygons
        ],
        "version": FENCE_RALLY_VERSION,
    }


def rally_to_plan(points: tuple[RallyPoint, ...]) -> dict[str, Any]:
    """QGroundControl's ``rallyPoints`` section (version 2)."""
    return {
        "points": [
            [e7_to_degrees(p.lat_e7), e7_to_degrees(p.lon_e7), float(p.alt_m)] for p in points
        ],
        "version": FENCE_RALLY_VERSION,
    }


def mission_to_plan(mission: Mission) -> dict[str, Any]:
    """The .plan document of ``mission`` as a JSON-ready dict (no NaN left in it)."""
    if mission.firmware not in FIRMWARE_TYPES:
        raise ValueError(f"unknown firmware {mission.firmware!r}")
    positioned_frames = {int(item.frame) for item in mission.items if item.has_position}
    # One frame for every positioned item: its mode (relative when there are none), else mixed.
    plan_mode = ALTITUDE_MODE_MIXED
    if not positioned_frames:
        plan_mode = ALTITUDE_MODE_RELATIVE
    elif len(positioned_frames) == 1:
        plan_mode = _ALTITUDE_MODE_BY_FRAME.get(positioned_frames.pop(), ALTITUDE_MODE_MIXED)
    home = mission.home
    return {
        "fileType": PLAN_FILE_TYPE,
        "geoFence": fence_to_plan(mission.fence),
        "groundStation": GROUND_STATION,
        "mission": {
            "cruiseSpeed": float(mission.cruise_speed),
            "firmwareType": FIRMWARE_TYPES[mission.firmware],
            "globalPlanAltitudeMode": plan_mode,
            "hoverSpeed": float(mission.hover_speed),
            "items": [
                _item_to_plan(item, do_jump_id)
                for do_jump_id, item in enumerate(mission.items, start=1)
            ],
            "plannedHomePosition": [home.lat, home.lon, float(home.alt_amsl_m)],
            "vehicleType": int(mission.vehicle_type),
            "version": MISSION_VERSION,
        },
        "rallyPoints": rally_to_plan(mission.rally),
        "version": PLAN_FILE_VERSION,
    }


def format_plan(mission: Mission) -> str:
    """The .plan text of ``mission``: strict JSON, 4-space indent, QGC's key order."""
    return json.dumps(mission_to_plan(mission), allow_nan=False, indent=4, sort_keys=True) + "\n"


def write_plan(path: str | os.PathLike[str], mission: Mission) -> None:
    """Write ``mission`` as a .plan file, atomically."""
    atomic_write_text(path, format_plan(mission))


# ---------------------------------------------------------------------------------- reading


def _convert_legacy_item(entry: dict[str, Any], where: Where) -> dict[str, Any]:
    """QGC's own upgrades: param1..param4 keys -> params; a coordinate array -> params 5-7."""
    item = dict(entry)
    if "params" not in item and "param1" in item:
        item["params"] = [item.pop(f"param{n}", None) for n in (1, 2, 3, 4)]
    if "coordinate" in item:
        coordinate = expect_list(item.pop("coordinate"), where / "coordinate")
        if len(coordinate) != 3:
            (where / "coordinate").fail(
                f"must be [latitude, longitude, altitude], got {len(coordinate)} values"
            )
        params = expect_list(item.get("params"), where / "params")
        if len(params) != 4:
            (where / "params").fail(
                f"must have 4 values beside a coordinate array, got {len(params)}"
            )
        item["params"] = [*params, *coordinate]
    return item


def _simple_item(entry: dict[str, Any], where: Where, warn: WarningSink) -> MissionItem:
    entry = _convert_legacy_item(entry, where)
    for key in ("command", "frame", "params", "autoContinue"):
        if key not in entry:
            (where / key).fail("missing")
    command = expect_integer(entry["command"], where / "command")
    if not 0 <= command <= 0xFFFF:
        (where / "command").fail(f"{command} is not a MAV_CMD number (0..65535)")
    frame = expect_integer(entry["frame"], where / "frame")
    if frame not in SUPPORTED_FRAMES:
        (where / "frame").fail(
            f"MAV_FRAME {frame} is not supported (uavplan reads global frames 0, 3, 10 "
            "and their _INT twins, and 2 MISSION)"
        )
    raw_params = expect_list(entry["params"], where / "params")
    if len(raw_params) != 7:
        (where / "params").fail(f"must have 7 values, got {len(raw_params)}")
    params = [
        expect_number(value, where / "params" / i, null_is_nan=True)
        for i, value in enumerate(raw_params)
    ]
    latitude, longitude, altitude = params[4], params[5], params[6]
    if frame == Frame.MISSION:
        # Commands without a position: QGC writes 0 here, sometimes null.
        latitude = 0.0 if math.isnan(latitude) else latitude
        longitude = 0.0 if math.isnan(longitude) else longitude
    else:
        if math.isnan(latitude) or math.isnan(longitude):
            (where / "params").fail("latitude and longitude (params 5 and 6) must be numbers")
        check_latitude(latitude, where / "params" / 4)
        check_longitude(longitude, where / "params" / 5)
        if math.isnan(altitude):
            warn(
                f"{where.source}: {(where / 'params' / 6).path}: altitude is null "
                "(QGroundControl saves terrain altitudes it has not fetched this way); "
                "it is read as NaN"
            )
    try:
        lat_e7, lon_e7 = x_y_from_params(frame, latitude, longitude)
    except ValueError as error:
        (where / "params").fail(str(error))
    return MissionItem(
        command=command,
        frame=frame,
        params=(params[0], params[1], params[2], params[3]),
        lat_e7=lat_e7,
        lon_e7=lon_e7,
        alt_m=altitude,
        autocontinue=expect_bool(entry["autoContinue"], where / "autoContinue"),
    )


def _remap_do_jumps(
    items: list[MissionItem], jump_ids: list[int | None], file_indices: list[int], where: Where
) -> list[MissionItem]:
    """DO_JUMP param1: the target's doJumpId (file) -> its 1-based item number (Mission)."""
    number_by_jump_id = {
        jump_id: number for number, jump_id in enumerate(jump_ids, start=1) if jump_id is not None
    }
    remapped = []
    for item, file_index in zip(items, file_indices, strict=True):
        if item.command == Command.DO_JUMP:
            target = item.params[0]
            if not (math.isfinite(target) and target in number_by_jump_id):
                (where / file_index / "params" / 0).fail(
                    f"DO_JUMP target doJumpId {describe(target)} matches no item"
                )
            item = MissionItem(
                command=item.command,
                frame=item.frame,
                params=(float(number_by_jump_id[int(target)]), *item.params[1:]),
                lat_e7=item.lat_e7,
                lon_e7=item.lon_e7,
                alt_m=item.alt_m,
                autocontinue=item.autocontinue,
            )
        remapped.append(item)
    return remapped


def _read_items(
    raw_items: list[Any], where: Where, skip_complex_items: bool, warn: WarningSink
) -> list[MissionItem]:
    items: list[MissionItem] = []
    jump_ids: list[int | None] = []
    file_indices: list[int] = []
    for index, raw in enumerate(raw_items):
        place = where / index
        entry = dict(expect_mapping(raw, place))
        if "type" not in entry:
            (place / "type").fail('missing (must be "SimpleItem" or "ComplexItem")')
        item_type = expect_string(entry["type"], place / "type")
        if item_type in ("SimpleItem", "missionItem"):  # "missionItem": QGC's oldest name
            items.append(_simple_item(entry, place, warn))
            file_indices.append(index)
            jump_ids.append(
                expect_integer(entry["doJumpId"], place / "doJumpId")
                if "doJumpId" in entry
                else None
            )
        elif item_type == "ComplexItem":
            kind = entry.get("complexItemType", "unnamed")
            if not skip_complex_items:
                place.fail(
                    f"ComplexItem {describe(kind)} is not supported: QGroundControl expands it "
                    "into items only when it uploads, and uavplan reads SimpleItem entries only "
                    "(skip complex items to read the rest)"
                )
            warn(f"{place.source}: {place.path}: skipped ComplexItem {describe(kind)}")
        else:
            (place / "type").fail(
                f'unknown item type {item_type!r} (must be "SimpleItem" or "ComplexItem")'
            )
    return _remap_do_jumps(items, jump_ids, file_indices, where)


def _latlon_e7(value: Any, where: Where) -> tuple[int, int]:
    pair = expect_list(value, where)
    if len(pair) != 2:
        where.fail(f"must be [latitude, longitude], got {len(pair)} values")
    lat = check_latitude(expect_number(pair[0], where / 0), where / 0)
    lon = check_longitude(expect_number(pair[1], where / 1), where / 1)
    return degrees_to_e7(lat), degrees_to_e7(lon)


def _section_version(
    document: dict[str, Any], key: str, root: Where, warn: WarningSink
) -> dict[str, Any] | None:
    """The section ``key`` if it is at version 2; None (with a warning if it holds anything)
    when it is absent or at another version, which QGroundControl ignores too."""
    if key not in document:
        return None
    section = dict(expect_mapping(document[key], root / key))
    version = expect_integer(section.get("version", FENCE_RALLY_VERSION), root / key / "version")
    if version != FENCE_RALLY_VERSION:
        lists = ("circles", "polygons", "polygon", "points")
        if any(isinstance(section.get(name), list) and section[name] for name in lists):
            warn(
                f"{root.source}: {key}: version {version} not read (QGroundControl reads "
                f"version {FENCE_RALLY_VERSION} only)"
            )
        return None
    return section


# QGroundControl's geoFence: {"polygon": [[lat, lon], ...]} and {"circle": {"center": [lat,
# lon], "radius": m}}, each with "inclusion"; other keys (QGC's "version") are tolerated.
_ZONES = ZoneLayout(
    vertices="polygon", circle="circle", center="center", radius="radius", point=_latlon_e7
)


def _read_fence(document: dict[str, Any], root: Where, warn: WarningSink) -> GeoFence:
    section = _section_version(document, "geoFence", root, warn)
    if section is None:
        return GeoFence()
    where = root / "geoFence"
    return GeoFence(
        read_polygons(section.get("polygons", []), where / "polygons", _ZONES),
        read_circles(section.get("circles", []), where / "circles", _ZONES),
    )


def _read_rally(document: dict[str, Any], root: Where, warn: WarningSink) -> tuple[RallyPoint, ...]:
    section = _section_version(document, "rallyPoints", root, warn)
    if section is None:
        return ()
    where = root / "rallyPoints" / "points"
    points = []
    for index, raw in enumerate(expect_list(section.get("points", []), where)):
        place = where / index
        point = expect_list(raw, place)
        if len(point) != 3:
            place.fail(f"must be [latitude, longitude, altitude], got {len(point)} values")
        lat_e7, lon_e7 = _latlon_e7(point[:2], place)
        points.append(RallyPoint(lat_e7, lon_e7, expect_number(point[2], place / 2)))
    return tuple(points)


def _home(value: Any, where: Where) -> Home:
    position = expect_list(value, where)
    if len(position) != 3:
        where.fail(f"must be [latitude, longitude, altitude AMSL], got {len(position)} values")
    lat, lon, alt = (expect_number(v, where / i) for i, v in enumerate(position))
    check_latitude(lat, where / 0)
    check_longitude(lon, where / 1)
    return Home.from_degrees(lat, lon, alt)


def _reject_json_constant(name: str) -> float:
    raise ValueError(f"{name} is not JSON (write null)")


def parse_plan(
    text: str,
    source: str = "plan",
    *,
    skip_complex_items: bool = False,
    on_warning: WarningSink | None = None,
) -> Mission:
    """The Mission in .plan ``text``; ``source`` names it in errors and warnings.

    Raises InputError with one line (source, field, problem) on a broken file. Warnings
    (fences not read, skipped complex items, unknown altitudes) go to ``on_warning``, or
    to ``warnings.warn`` as MissionFileWarning when it is None.
    """
    warn = on_warning or _default_warning_sink
    root = Where(source)
    try:
        data = json.loads(text, parse_constant=_reject_json_constant)
    except json.JSONDecodeError as error:
        root.fail(f"not valid JSON: {error.msg} at line {error.lineno} column {error.colno}")
    except ValueError as error:
        root.fail(f"not valid JSON: {error}")
    document = dict(expect_mapping(data, root))

    if "fileType" not in document:
        (root / "fileType").fail(f'missing (a QGroundControl plan has "{PLAN_FILE_TYPE}")')
    file_type = expect_string(document["fileType"], root / "fileType")
    if file_type != PLAN_FILE_TYPE:
        (root / "fileType").fail(f"{file_type!r} is not {PLAN_FILE_TYPE!r}")
    if "version" not in document:
        (root / "version").fail("missing")
    version = expect_integer(document["version"], root / "version")
    if version != PLAN_FILE_VERSION:
        (root / "version").fail(f"plan file version {version} is not supported (only 1)")
    if "mission" not in document:
        (root / "mission").fail("missing")
    fence = _read_fence(document, root, warn)
    rally = _read_rally(document, root, warn)

    where = root / "mission"
    mission = dict(expect_mapping(document["mission"], where))
    if "version" in mission:
        mission_version = expect_integer(mission["version"], where / "version")
        if mission_version != MISSION_VERSION:
            (where / "version").fail(f"mission version {mission_version} is not supported (only 2)")
    for key in ("firmwareType", "plannedHomePosition", "items"):
        if key not in mission:
            (where / key).fail("missing")
    firmware_type = expect_integer(mission["firmwareType"], where / "firmwareType")
    if firmware_type not in _FIRMWARE_BY_TYPE:
        (where / "firmwareType").fail(
            f"{firmware_type} is neither ArduPilot ({MAV_AUTOPILOT_ARDUPILOTMEGA}) "
            f"nor PX4 ({MAV_AUTOPILOT_PX4})"
        )
    defaults = Mission(items=())
    speeds = {}
    speed_defaults = (("cruiseSpeed", defaults.cruise_speed), ("hoverSpeed", defaults.hover_speed))
    for key, default in speed_defaults:
        speeds[key] = expect_number(mission.get(key, default), where / key)
        if speeds[key] < 0:
            (where / key).fail(f"speed {speeds[key]!r} is negative")
    return Mission(
        items=tuple(
            _read_items(
                expect_list(mission["items"], where / "items"),
                where / "items",
                skip_complex_items,
                warn,
            )
        ),
        home=_home(mission["plannedHomePosition"], where / "plannedHomePosition"),
        firmware=_FIRMWARE_BY_TYPE[firmware_type],
        vehicle_type=expect_integer(
            mission.get("vehicleType", MAV_TYPE_QUADROTOR), where / "vehicleType"
        ),
        cruise_speed=speeds["cruiseSpeed"],
        hover_speed=speeds["hoverSpeed"],
        fence=fence,
        rally=rally,
    )


def read_plan(
    path: str | os.PathLike[str],
    *,
    skip_complex_items: bool = False,
    on_warning: WarningSink | None = None,
) -> Mission:
    """Read a .plan file (see :func:`parse_plan`); errors name the file."""
    return parse_plan(
        read_text_file(path),
        os.fspath(path),
        skip_complex_items=skip_complex_items,
        on_warning=on_warning,
    )

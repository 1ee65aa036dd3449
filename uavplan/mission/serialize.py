"""A Mission as a JSON-safe dict (for uavplan's own JSON results) and back.

Positions stay integer degrees × 1e7, so the dict round-trips bit for bit. NaN (an unset
param, an unknown altitude) becomes None, so ``json.dumps(d, allow_nan=False)`` always works.

    {"firmware": "ardupilot", "vehicle_type": 2, "cruise_speed": 5.0, "hover_speed": 3.0,
     "home": {"lat_e7": -353632610, "lon_e7": 1491652300, "alt_amsl_m": 584.0},
     "items": [{"command": 16, "frame": 3, "params": [0.0, 0.5, 0.0, null],
                "lat_e7": ..., "lon_e7": ..., "alt_m": 5.0, "autocontinue": true}, ...]}
"""

from __future__ import annotations

import math
from typing import Any

from uavplan.fields import (
    Where,
    check_keys,
    check_latitude,
    check_longitude,
    expect_bool,
    expect_choice,
    expect_integer,
    expect_list,
    expect_mapping,
    expect_number,
)
from uavplan.mission.items import (
    FIRMWARES,
    GeoFence,
    Home,
    Mission,
    MissionItem,
    RallyPoint,
    e7_to_degrees,
)
from uavplan.mission.zones import ZoneLayout, read_circles, read_polygons

_MISSION_KEYS = (
    "firmware",
    "vehicle_type",
    "cruise_speed",
    "hover_speed",
    "home",
    "items",
    "fence",
    "rally",
)
_FENCE_KEYS = ("polygons", "circles", "ceiling_m")
_POLYGON_KEYS = ("inclusion", "vertices")
_CIRCLE_KEYS = ("inclusion", "center", "radius_m")
_RALLY_KEYS = ("lat_e7", "lon_e7", "alt_m")
_HOME_KEYS = ("lat_e7", "lon_e7", "alt_amsl_m")
_ITEM_KEYS = ("command", "frame", "params", "lat_e7", "lon_e7", "alt_m", "autocontinue")


def _nan_to_none(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def mission_to_dict(mission: Mission) -> dict[str, Any]:
    """The mission as plain JSON types (NaN -> None)."""
    return {
        "firmware": mission.firmware,
        "vehicle_type": int(mission.vehicle_type),
        "cruise_speed": float(mission.cruise_speed),
        "hover_speed": float(mission.hover_speed),
        "home": {
            "lat_e7": int(mission.home.lat_e7),
            "lon_e7": int(mission.home.lon_e7),
            "alt_amsl_m": float(mission.home.alt_amsl_m),
        },
        "items": [
            {
                "command": int(item.command),
                "frame": int(item.frame),
                "params": [_nan_to_none(p) for p in item.params],
                "lat_e7": int(item.lat_e7),
                "lon_e7": int(item.lon_e7),
                "alt_m": _nan_to_none(item.alt_m),
                "autocontinue": bool(item.autocontinue),
            }
            for item in mission.items
        ],
        "fence": {
            "polygons": [
                {"inclusion": p.inclusion, "vertices": [list(v) for v in p.vertices]}
                for p in mission.fence.polygons
            ],
            "circles": [
                {"inclusion": c.inclusion, "center": list(c.center), "radius_m": c.radius_m}
                for c in mission.fence.circles
            ],
            "ceiling_m": mission.fence.ceiling_m,
        },
        "rally": [
            {"lat_e7": p.lat_e7, "lon_e7": p.lon_e7, "alt_m": p.alt_m} for p in mission.rally
        ],
    }


def _int32(value: Any, where: Where) -> int:
    number = expect_integer(value, where)
    if not -(2**31) <= number < 2**31:
        where.fail(f"{number} does not fit in 32 bits")
    return number


def _item_from_dict(value: Any, where: Where) -> MissionItem:
    entry = expect_mapping(value, where)
    check_keys(entry, _ITEM_KEYS, where)
    for key in ("command", "frame"):
        if key not in entry:
            (where / key).fail("missing")
    params = expect_list(entry.get("params", [0.0, 0.0, 0.0, 0.0]), where / "params")
    if len(params) != 4:
        (where / "params").fail(f"must have 4 values (param1..param4), got {len(params)}")
    return MissionItem(
        command=expect_integer(entry["command"], where / "command"),
        frame=expect_integer(entry["frame"], where / "frame"),
        params=tuple(  # type: ignore[arg-type]
            expect_number(p, where / "params" / i, null_is_nan=True) for i, p in enumerate(params)
        ),
        lat_e7=_int32(entry.get("lat_e7", 0), where / "lat_e7"),
        lon_e7=_int32(entry.get("lon_e7", 0), where / "lon_e7"),
        alt_m=expect_number(entry.get("alt_m", 0.0), where / "alt_m", null_is_nan=True),
        autocontinue=expect_bool(entry.get("autocontinue", True), where / "autocontinue"),
    )


def _e7_pair(value: Any, where: Where) -> tuple[int, int]:
    pair = expect_list(value, where)
    if len(pair) != 2:
        where.fail(f"must be [lat_e7, lon_e7], got {len(pair)} values")
    return _int32(pair[0], where / 0), _int32(pair[1], where / 1)


# uavplan's own: {"vertices": [[lat_e7, lon_e7], ...]} and {"center": [lat_e7, lon_e7],
# "radius_m": m}, each with "inclusion"; no other keys.
_ZONES = ZoneLayout(
    vertices="vertices",
    circle=None,
    center="center",
    radius="radius_m",
    point=_e7_pair,
    polygon_keys=_POLYGON_KEYS,
    circle_keys=_CIRCLE_KEYS,
)


def _fence_from_dict(value: Any, where: Where) -> GeoFence:
    data = expect_mapping(value, where)
    check_keys(data, _FENCE_KEYS, where)
    ceiling = data.get("ceiling_m")
    return GeoFence(
        read_polygons(data.get("polygons", []), where / "polygons", _ZONES),
        read_circles(data.get("circles", []), where / "circles", _ZONES),
        None if ceiling is None else expect_number(ceiling, where / "ceiling_m"),
    )


def _rally_from_dict(value: Any, where: Where) -> tuple[RallyPoint, ...]:
    points = []
    for i, raw in enumerate(expect_list(value, where)):
        entry = expect_mapping(raw, where / i)
        check_keys(entry, _RALLY_KEYS, where / i)
        points.append(
            RallyPoint(
                _int32(entry.get("lat_e7"), where / i / "lat_e7"),
                _int32(entry.get("lon_e7"), where / i / "lon_e7"),
                expect_number(entry.get("alt_m"), where / i / "alt_m"),
            )
        )
    return tuple(points)


def mission_from_dict(data: Any, source: str = "mission") -> Mission:
    """The inverse of :func:`mission_to_dict`; ``source`` names the document in errors.

    Raises InputError naming the field on anything malformed (unknown keys included).
    """
    root = Where(source)
    document = expect_mapping(data, root)
    check_keys(document, _MISSION_KEYS, root)
    defaults = Mission(items=())
    home_data = expect_mapping(document.get("home", {}), root / "home")
    check_keys(home_data, _HOME_KEYS, root / "home")
    home = defaults.home
    if home_data:
        for key in _HOME_KEYS:
            if key not in home_data:
                (root / "home" / key).fail("missing")
        home = Home(
            lat_e7=_int32(home_data["lat_e7"], root / "home" / "lat_e7"),
            lon_e7=_int32(home_data["lon_e7"], root / "home" / "lon_e7"),
            alt_amsl_m=expect_number(home_data["alt_amsl_m"], root / "home" / "alt_amsl_m"),
        )
        check_latitude(e7_to_degrees(home.lat_e7), root / "home" / "lat_e7")
        check_longitude(e7_to_degrees(home.lon_e7), root / "home" / "lon_e7")
    items = expect_list(document.get("items", []), root / "items")
    return Mission(
        items=tuple(_item_from_dict(item, root / "items" / i) for i, item in enumerate(items)),
        home=home,
        firmware=expect_choice(
            document.get("firmware", defaults.firmware), FIRMWARES, root / "firmware"
        ),
        vehicle_type=expect_integer(
            document.get("vehicle_type", defaults.vehicle_type), root / "vehicle_type"
        ),
        cruise_speed=expect_number(
            document.get("cruise_speed", defaults.cruise_speed), root / "cruise_speed"
        ),
        hover_speed=expect_number(
            document.get("hover_speed", defaults.hover_speed), root / "hover_speed"
        ),
        fence=_fence_from_dict(document.get("fence", {}), root / "fence"),
        rally=_rally_from_dict(document.get("rally", []), root / "rally"),
    )

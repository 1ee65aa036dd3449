"""Mission files (``missions/*.yaml``): which world to fly, where home is, how to fly it.

    world: ../envs/A.yaml          # relative to this file
    home: {lat: -35.363261, lon: 149.165230, alt: 584}   # alt AMSL, metres; default: the
                                   # world's origin, if it has one, else ArduPilot SITL's home
    takeoff: true                  # false: no NAV_TAKEOFF (the vehicle is already flying)
    takeoff_alt: 2                 # metres above home; default: the start's z
    cruise_speed: 2                # m/s, the speed the path is flown at
    hover_speed: 1                 # m/s, QGroundControl's hoverSpeed
    finish: land                   # land | rtl | none
    firmware: ardupilot            # ardupilot | px4
    acceptance_radius: 0.5         # m, each waypoint's param2 (0: the autopilot's default)
    autopilot:                     # how the autopilot flies corners (mission/cornering.py)
      vehicle: copter              # copter | plane
      WPNAV_RADIUS: 2.0            # ArduPilot (SI units: m, m/s, m/s²)
      NAV_ACC_RAD: 10.0            # PX4; also WPNAV_SPEED, WPNAV_ACCEL, WPNAV_ACCEL_C,
                                   # MPC_XY_CRUISE, MPC_ACC_HOR
      bank: 45                     # degrees, a plane's bank limit (default: the firmware's)
      tolerance: 0.0               # m, position error the swept corridor is grown by
    planner: {name: baifr, seed: 0, iterations: 5000, time: 2.0, first_solution: false,
              params: {step: 1.0}}
    postprocess: {prune: true, smooth: true, spacing: 1.0, max_waypoints: 200,
                  adaptive: false, strict: true}
    fence:                         # the geofence made from the world (see mission/fence.py)
      enabled: true                # false: no fence
      margin: 3                    # m the inclusion polygon reaches beyond the world's bounds
      polygons:                    # extra zones: world metres (points) or degrees (latlon)
        - {inclusion: false, points: [[2, 2], [4, 2], [4, 4]]}
        - {inclusion: false, latlon: [[-35.36326, 149.16523], ...]}
      circles:
        - {inclusion: false, center: [5, 5], radius: 1.5}
        - {inclusion: false, center_latlon: [-35.36326, 149.16523], radius: 2}
    rally:                         # rally points: [x, y, z] world metres, or lat/lon/alt
      - [0, 0, 10]                 # (z and alt: metres above home)
      - {lat: -35.3632, lon: 149.1652, alt: 15}

Every key is optional. Unknown keys, wrong types, NaN/inf, latitudes outside [-90, 90],
longitudes outside [-180, 180], non-positive speeds, negative radii and unknown choices are
InputErrors with one line: "FILE: field.path: what is wrong". Planner parameter *names* are
checked by the CLI against the planner; here they only have to map to finite numbers.

World metres (fence ``points``, rally ``[x, y, z]``) are in the world's frame: about its
``origin`` when it has one (see :meth:`MissionConfig.over`), else about home.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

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
    expect_non_negative,
    expect_number,
    expect_place,
    expect_positive,
    expect_string,
    load_yaml_file,
)
from uavplan.mission.altitude import ALTITUDE_FRAMES
from uavplan.mission.build import FINISHES, MissionSettings
from uavplan.mission.cornering import PARAMETER_NAMES, VEHICLES, AutopilotSettings
from uavplan.mission.fence import DEFAULT_FENCE_MARGIN_M, FenceSettings, Zone, rally_point
from uavplan.mission.geo import geodetic_to_enu
from uavplan.mission.items import (
    FIRMWARES,
    Home,
    RallyPoint,
    degrees_to_e7,
)
from uavplan.settings import RunChoices

# The mission's defaults are build.MissionSettings' own (defined there once).
_MISSION_DEFAULTS = MissionSettings()


@dataclass(frozen=True)
class MissionConfig:
    """A loaded mission file; ``world`` is resolved against the file's folder. ``run`` holds
    what its ``planner:`` and ``postprocess:`` sections choose (unset: not chosen; the run's
    defaults are in uavplan.settings)."""

    source: Path | None = None
    world: Path | None = None
    home: Home = _MISSION_DEFAULTS.home
    include_takeoff: bool = _MISSION_DEFAULTS.include_takeoff
    takeoff_alt_m: float | None = _MISSION_DEFAULTS.takeoff_alt_m
    cruise_speed: float = _MISSION_DEFAULTS.cruise_speed
    hover_speed: float = _MISSION_DEFAULTS.hover_speed
    finish: str = _MISSION_DEFAULTS.finish
    firmware: str = _MISSION_DEFAULTS.firmware
    acceptance_radius_m: float = _MISSION_DEFAULTS.acceptance_radius_m
    run: RunChoices = field(default_factory=RunChoices)  # planner: and postprocess:
    fence: FenceSettings = field(default_factory=FenceSettings)
    rally: tuple[RallyPoint, ...] = ()
    # The anchor of the world's frame (a geo-referenced world's origin), None: home.
    origin: Home | None = None
    home_given: bool = False  # the file names a home (else: the origin's, or the default)
    data: Any = field(default=None, compare=False, repr=False)  # as parsed, for over()

    def over(self, origin: Home | None) -> MissionConfig:
        """This mission over a world anchored at ``origin``: home defaults to the origin, and
        the file's degrees and world metres are read about it. ``origin`` None: unchanged."""
        if origin is None or origin == self.origin:
            return self
        if self.source is None:
            return replace(self, origin=origin, home=self.home if self.home_given else origin)
        return mission_config_from_data(self.data, self.source, origin)
    autopilot: AutopilotSettings = field(default_factory=AutopilotSettings)

    def mission_settings(self) -> MissionSettings:
        """The settings build_mission needs."""
        return MissionSettings(
            home=self.home,
            origin=self.origin,
            takeoff_alt_m=self.takeoff_alt_m,
            include_takeoff=self.include_takeoff,
            cruise_speed=self.cruise_speed,
            hover_speed=self.hover_speed,
            finish=self.finish,
            firmware=self.firmware,
            acceptance_radius_m=self.acceptance_radius_m,
        )


_TOP_KEYS = (
    "world",
    "home",
    "takeoff",
    "takeoff_alt",
    "cruise_speed",
    "hover_speed",
    "finish",
    "firmware",
    "acceptance_radius",
    "planner",
    "postprocess",
    "fence",
    "rally",
    "altitude_frame",
    "autopilot",
)
_AUTOPILOT_KEYS = (*PARAMETER_NAMES, "vehicle", "bank", "tolerance")
_FENCE_KEYS = ("enabled", "margin", "polygons", "circles")
_POLYGON_KEYS = ("inclusion", "points", "latlon")
_CIRCLE_KEYS = ("inclusion", "center", "center_latlon", "radius")
_RALLY_KEYS = ("lat", "lon", "alt")
_HOME_KEYS = ("lat", "lon", "alt")
_PLANNER_KEYS = ("name", "seed", "iterations", "time", "first_solution", "params")
_POSTPROCESS_KEYS = ("prune", "smooth", "spacing", "max_waypoints", "adaptive", "strict")


# PyYAML (YAML 1.1) reads 1e3 as text: it wants a dot and a sign, as in 1.0e+3.
_YAML_NUMBER_HINT = " (text to YAML: write numbers without quotes, exponents as in 1.0e+3)"


def _number(value: Any, where: Where) -> float:
    return expect_number(value, where, text_hint=_YAML_NUMBER_HINT)


def _integer(value: Any, where: Where) -> int:
    return expect_integer(value, where, text_hint=_YAML_NUMBER_HINT)


def _positive(value: Any, where: Where) -> float:
    return expect_positive(value, where, text_hint=_YAML_NUMBER_HINT)


def _non_negative(value: Any, where: Where) -> float:
    return expect_non_negative(value, where, text_hint=_YAML_NUMBER_HINT)


def _positive_integer(value: Any, where: Where) -> int:
    number = _integer(value, where)
    if number <= 0:
        where.fail(f"must be a positive whole number, got {number}")
    return number


def _optional(data: Mapping[str, Any], key: str, where: Where, check: Any, default: Any) -> Any:
    """``check(value, where/key)`` when the key is given and not null, else ``default``."""
    if key not in data or data[key] is None:
        return default
    return check(data[key], where / key)


def _home(value: Any, where: Where) -> Home:
    return Home.from_degrees(*expect_place(value, where, _HOME_KEYS, text_hint=_YAML_NUMBER_HINT))


def _planner(value: Any, where: Where) -> dict[str, Any]:
    """The run choices of the ``planner:`` section (absent keys: not chosen)."""
    data = expect_mapping(value, where)
    check_keys(data, _PLANNER_KEYS, where)
    name = _optional(data, "name", where, expect_string, None)
    if name is not None and not name.strip():
        (where / "name").fail("must not be empty")
    seed = _optional(data, "seed", where, _integer, None)
    if seed is not None and seed < 0:
        (where / "seed").fail(f"must not be negative, got {seed}")
    params_data = expect_mapping(data.get("params") or {}, where / "params")
    params = {
        name_: _number(number, where / "params" / name_) for name_, number in params_data.items()
    }
    return {
        "planner": name,
        "seed": seed,
        "iterations": _optional(data, "iterations", where, _positive_integer, None),
        "time_s": _optional(data, "time", where, _positive, None),
        "first_solution": _optional(data, "first_solution", where, expect_bool, None),
        "params": MappingProxyType(params),
    }


def _postprocess(value: Any, where: Where) -> dict[str, Any]:
    """The run choices of the ``postprocess:`` section (absent keys: not chosen)."""
    data = expect_mapping(value, where)
    check_keys(data, _POSTPROCESS_KEYS, where)
    return {
        "prune": _optional(data, "prune", where, expect_bool, None),
        "smooth": _optional(data, "smooth", where, expect_bool, None),
        "spacing": _optional(data, "spacing", where, _positive, None),
        "max_waypoints": _optional(data, "max_waypoints", where, _positive_integer, None),
        "adaptive": _optional(data, "adaptive", where, expect_bool, None),
        "strict": _optional(data, "strict", where, expect_bool, None),
    }


def _pair(value: Any, where: Where, latlon: bool) -> tuple[float, float]:
    pair = expect_list(value, where)
    if len(pair) != 2:
        where.fail(f"must be [{'lat, lon' if latlon else 'x, y'}], got {len(pair)} values")
    a, b = _number(pair[0], where / 0), _number(pair[1], where / 1)
    if latlon:
        check_latitude(a, where / 0)
        check_longitude(b, where / 1)
    return a, b


def _to_world_xy(pairs: list[tuple[float, float]], frame: Home) -> np.ndarray:
    """(N, 2) world metres of (lat, lon) pairs, about the frame's anchor."""
    geodetic = np.array([[lat, lon, 0.0] for lat, lon in pairs])
    return geodetic_to_enu(geodetic, frame)[:, :2]


def _one_of(entry: Mapping[str, Any], keys: tuple[str, str], where: Where) -> str:
    given = [key for key in keys if key in entry]
    if len(given) != 1:
        where.fail(f"give one of {keys[0]} (world metres) or {keys[1]} (degrees)")
    return given[0]


def _zone_polygon(value: Any, where: Where, home: Home) -> Zone:
    entry = expect_mapping(value, where)
    check_keys(entry, _POLYGON_KEYS, where)
    key = _one_of(entry, ("points", "latlon"), where)
    raw = expect_list(entry[key], where / key)
    if len(raw) < 3:
        (where / key).fail(f"a polygon needs 3 or more vertices, got {len(raw)}")
    pairs = [_pair(p, where / key / i, key == "latlon") for i, p in enumerate(raw)]
    vertices = _to_world_xy(pairs, home) if key == "latlon" else np.array(pairs, dtype=float)
    inclusion = _optional(entry, "inclusion", where, expect_bool, False)
    return Zone(inclusion=inclusion, label=where.path, vertices=vertices)


def _zone_circle(value: Any, where: Where, home: Home) -> Zone:
    entry = expect_mapping(value, where)
    check_keys(entry, _CIRCLE_KEYS, where)
    key = _one_of(entry, ("center", "center_latlon"), where)
    center = _pair(entry[key], where / key, key == "center_latlon")
    if key == "center_latlon":
        center = tuple(float(v) for v in _to_world_xy([center], home)[0])
    if "radius" not in entry:
        (where / "radius").fail("missing (metres)")
    radius = _positive(entry["radius"], where / "radius")
    inclusion = _optional(entry, "inclusion", where, expect_bool, False)
    return Zone(
        inclusion=inclusion, label=where.path, center=(center[0], center[1]), radius_m=radius
    )


def _fence(value: Any, where: Where, home: Home) -> FenceSettings:
    if isinstance(value, bool):  # fence: false / fence: true
        return FenceSettings(enabled=value)
    data = expect_mapping(value, where)
    check_keys(data, _FENCE_KEYS, where)
    zones = [
        _zone_polygon(p, where / "polygons" / i, home)
        for i, p in enumerate(expect_list(data.get("polygons") or [], where / "polygons"))
    ] + [
        _zone_circle(c, where / "circles" / i, home)
        for i, c in enumerate(expect_list(data.get("circles") or [], where / "circles"))
    ]
    return FenceSettings(
        enabled=_optional(data, "enabled", where, expect_bool, True),
        margin_m=_optional(data, "margin", where, _non_negative, DEFAULT_FENCE_MARGIN_M),
        zones=tuple(zones),
    )


def _autopilot(value: Any, where: Where) -> AutopilotSettings:
    data = expect_mapping(value, where)
    check_keys(data, _AUTOPILOT_KEYS, where)
    defaults = AutopilotSettings()
    values: dict[str, Any] = {
        name: _optional(data, name, where, _non_negative, getattr(defaults, name))
        for name in PARAMETER_NAMES
    }
    values["vehicle"] = _optional(
        data, "vehicle", where, lambda v, w: expect_choice(v, VEHICLES, w), "copter"
    )
    bank = _optional(data, "bank", where, _positive, None)
    if bank is not None and bank >= 90:
        (where / "bank").fail(f"must be below 90 degrees, got {bank!r}")
    values["bank_deg"] = bank
    values["tolerance_m"] = _optional(data, "tolerance", where, _non_negative, 0.0)
    return AutopilotSettings(**values)


def _rally(value: Any, where: Where, home: Home, origin: Home | None) -> tuple[RallyPoint, ...]:
    points = []
    for index, raw in enumerate(expect_list(value, where)):
        place = where / index
        if isinstance(raw, list):
            if len(raw) != 3:
                place.fail(f"must be [x, y, z] world metres, got {len(raw)} values")
            point = [_number(v, place / i) for i, v in enumerate(raw)]
            points.append(rally_point(point, home, origin))
            continue
        entry = expect_mapping(raw, place)
        check_keys(entry, _RALLY_KEYS, place)
        for key in _RALLY_KEYS:
            if key not in entry:
                (place / key).fail("missing (a rally point needs lat, lon and alt above home)")
        lat = check_latitude(_number(entry["lat"], place / "lat"), place / "lat")
        lon = check_longitude(_number(entry["lon"], place / "lon"), place / "lon")
        points.append(
            RallyPoint(degrees_to_e7(lat), degrees_to_e7(lon), _number(entry["alt"], place / "alt"))
        )
    return tuple(points)


def mission_config_from_data(data: Any, source: Path, origin: Home | None = None) -> MissionConfig:
    """Validate parsed YAML ``data`` of the mission file ``source``, over a world anchored at
    ``origin`` (None: a world about home)."""
    root = Where(os.fspath(source))
    if data is None:  # an empty file: every default
        data = {}
    if not isinstance(data, Mapping):
        root.fail(f"must be a mapping of mission settings, got {type(data).__name__}")
    data = expect_mapping(data, root)
    check_keys(data, _TOP_KEYS, root)
    defaults = MissionConfig()

    world = None
    if data.get("world") is not None:
        world_text = expect_string(data["world"], root / "world")
        if not world_text.strip():
            (root / "world").fail("must not be empty")
        world = source.parent / world_text

    home_given = data.get("home") is not None
    home = _optional(data, "home", root, _home, origin or defaults.home)
    frame = origin or home  # degrees become world metres about the frame's anchor
    return MissionConfig(
        source=source,
        world=world,
        home=home,
        origin=origin,
        home_given=home_given,
        data=data,
        include_takeoff=_optional(data, "takeoff", root, expect_bool, defaults.include_takeoff),
        takeoff_alt_m=_optional(data, "takeoff_alt", root, _positive, None),
        cruise_speed=_optional(data, "cruise_speed", root, _positive, defaults.cruise_speed),
        hover_speed=_optional(data, "hover_speed", root, _positive, defaults.hover_speed),
        finish=_optional(
            data, "finish", root, lambda v, w: expect_choice(v, FINISHES, w), defaults.finish
        ),
        firmware=_optional(
            data, "firmware", root, lambda v, w: expect_choice(v, FIRMWARES, w), defaults.firmware
        ),
        acceptance_radius_m=_optional(
            data, "acceptance_radius", root, _non_negative, defaults.acceptance_radius_m
        ),
        run=RunChoices(
            **_optional(data, "planner", root, _planner, {}),
            **_optional(data, "postprocess", root, _postprocess, {}),
            altitude_frame=_optional(
                data,
                "altitude_frame",
                root,
                lambda v, w: expect_choice(v, tuple(ALTITUDE_FRAMES), w),
                None,
            ),
        ),
        fence=_optional(data, "fence", root, lambda v, w: _fence(v, w, frame), FenceSettings()),
        rally=_optional(data, "rally", root, lambda v, w: _rally(v, w, home, origin), ()),
        autopilot=_optional(data, "autopilot", root, _autopilot, AutopilotSettings()),
    )


def load_mission_config(path: str | os.PathLike[str]) -> MissionConfig:
    """Load and validate a mission YAML file; InputError (one line) on anything wrong."""
    source = Path(path)
    return mission_config_from_data(load_yaml_file(source), source)

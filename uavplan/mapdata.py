"""Buildings from a map: a GeoJSON FeatureCollection of building footprints in WGS84
longitude/latitude -> prisms in a world's local ENU frame.

    buildings: {file: blocks.geojson, level_height: 3.0, default_height: 10.0}

One prism per polygon (a MultiPolygon gives one per part; holes kept). Heights, in order:
``height`` (a number, or text such as ``"12.5 m"``), else ``building:levels`` x the level
height, else the default height; the floor is ``min_height``, else ``building:min_level`` x
the level height, else the ground (z = 0, the origin's height).

A world loads this module only when it names a ``buildings`` file: shapely is not paid for by
worlds without one. A file that is not GeoJSON, or whose coordinates are not longitude and
latitude, is one InputError line; a feature that cannot be read is one warning naming its index
and id, and the rest is used.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from uavplan.errors import InputError
from uavplan.fields import Where, check_keys, expect_mapping, expect_number, expect_string
from uavplan.mission.geo import geodetic_to_enu
from uavplan.mission.items import Home

DEFAULT_LEVEL_HEIGHT_M = 3.0
DEFAULT_BUILDING_HEIGHT_M = 10.0
BUILDINGS_KEYS = ("file", "level_height", "default_height")

# Beyond this distance from the origin a file whose every building lies outside the bounds is
# taken for a wrong origin or swapped coordinates, not a map of somewhere else nearby.
_FAR_FROM_ORIGIN_M = 100_000.0

# "12.5", "12.5 m", "12,5 m", "12.5m": metres; anything else is not a height.
_HEIGHT_TEXT = re.compile(r"^\s*([+-]?\d+(?:[.,]\d+)?)\s*(?:m|metres|meters)?\s*$", re.IGNORECASE)

# The coordinate reference systems that mean WGS84 longitude/latitude (RFC 7946 has no "crs";
# older GeoJSON may name one).
_LONLAT_CRS = ("urn:ogc:def:crs:OGC:1.3:CRS84", "urn:ogc:def:crs:OGC::CRS84", "EPSG:4326",
               "urn:ogc:def:crs:EPSG::4326")  # fmt: skip


_NUMBER_TYPES = (int, float)
# GEOS names the place of a problem as "[x y]" (local metres): written "at (x, y)".
_WHERE = re.compile(r"\[(\S+) (\S+)\]")

# A footprint whose area is below this fraction of its perimeter squared is a line drawn as a
# polygon (collinear vertices, area from rounding only), not a building.
_FLAT_RATIO = 1e-9


@dataclass(frozen=True, eq=False)
class Footprint:
    """One building's prism in the local frame: ``shell`` (K, 2) metres counter-clockwise,
    ``holes`` a tuple of (H, 2) clockwise rings (neither closed), ``z_min`` < ``z_max`` metres
    above the origin, and the ``feature`` index in the file it came from."""

    shell: np.ndarray
    holes: tuple[np.ndarray, ...]
    z_min: float
    z_max: float
    feature: int

    def to_obstacle(self) -> dict[str, Any]:
        """The world-file obstacle ``{"prism": {...}}`` of this footprint."""
        body: dict[str, Any] = {"footprint": self.shell.tolist()}
        if self.holes:
            body["holes"] = [hole.tolist() for hole in self.holes]
        body["z_min"] = self.z_min
        body["z_max"] = self.z_max
        return {"prism": body}


@dataclass(frozen=True, eq=False)
class Buildings:
    """The buildings of one file: ``footprints``, how many features were ``dropped`` as wholly
    outside the bounds, the ``warnings`` (one per unreadable feature) and the file's
    ``sha256`` (for the world's digest)."""

    footprints: tuple[Footprint, ...]
    dropped: int
    warnings: tuple[str, ...]
    sha256: str

    def obstacles(self) -> list[dict[str, Any]]:
        return [footprint.to_obstacle() for footprint in self.footprints]


@dataclass(frozen=True)
class BuildingsSpec:
    """The world's ``buildings:`` entry: the ``file`` (resolved against the world file's
    folder), ``level_height`` and ``default_height`` in metres."""

    file: Path
    level_height: float = DEFAULT_LEVEL_HEIGHT_M
    default_height: float = DEFAULT_BUILDING_HEIGHT_M


def buildings_spec(value: Any, where: Where, folder: Path) -> BuildingsSpec:
    """The checked ``buildings:`` entry of a world file in ``folder``."""
    entry = expect_mapping(value, where)
    check_keys(entry, BUILDINGS_KEYS, where)
    if "file" not in entry:
        (where / "file").fail("missing (a GeoJSON file, relative to the world file)")
    name = expect_string(entry["file"], where / "file")
    if not name.strip():
        (where / "file").fail("must not be empty")
    heights = {}
    for key, default in (
        ("level_height", DEFAULT_LEVEL_HEIGHT_M),
        ("default_height", DEFAULT_BUILDING_HEIGHT_M),
    ):
        number = expect_number(entry.get(key, default), where / key)
        if number <= 0:
            (where / key).fail(f"must be > 0 metres, got {number:g}")
        heights[key] = number
    return BuildingsSpec(folder / name, **heights)


def load_buildings(
    spec: BuildingsSpec,
    origin: Home,
    bounds_min: np.ndarray,
    bounds_max: np.ndarray,
) -> Buildings:
    """Read ``spec.file`` into prisms about ``origin``, keeping those that reach into the
    bounds ((3,) metres each). InputError (one line) when the file is not usable at all."""
    source = str(spec.file)
    try:
        raw = spec.file.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{source}: cannot read: no such file") from None
    except OSError as error:
        raise InputError(f"{source}: cannot read: {error.strerror or error}") from None
    return buildings_from_bytes(raw, source, spec, origin, bounds_min, bounds_max)


def buildings_from_bytes(
    raw: bytes,
    source: str,
    spec: BuildingsSpec,
    origin: Home,
    bounds_min: np.ndarray,
    bounds_max: np.ndarray,
) -> Buildings:
    """:func:`load_buildings` of a file's bytes; ``source`` names it in messages."""
    root = Where(source)
    try:
        data = json.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError:
        root.fail("not GeoJSON: not UTF-8 text")
    except json.JSONDecodeError as error:
        root.fail(f"not GeoJSON: not valid JSON ({error.msg} at line {error.lineno})")
    features = _features(data, root)
    warnings: list[str] = []
    polygons: list[_Polygon] = []
    skipped_kinds: dict[str, list[int]] = {}
    for index, feature in enumerate(features):
        label = _label(index, feature)
        try:
            kind, parts = _geometry(feature, root, index)
        except _Unreadable as problem:
            warnings.append(f"{source}: {label}: {problem}; skipped")
            continue
        if kind is None:
            continue
        if kind not in ("Polygon", "MultiPolygon"):
            skipped_kinds.setdefault(kind, []).append(index)
            continue
        try:
            z_min, z_max, notes = _heights(feature.get("properties"), spec)
        except _Unreadable as problem:
            warnings.append(f"{source}: {label}: {problem}; skipped")
            continue
        warnings.extend(f"{source}: {label}: {note}" for note in notes)
        for part, rings in enumerate(parts):
            polygons.append(_Polygon(index, label, part if kind == "MultiPolygon" else None,
                                     rings, z_min, z_max))  # fmt: skip
    for kind, indices in skipped_kinds.items():
        count = len(indices)
        warnings.append(
            f"{source}: {count} feature{'s' if count != 1 else ''} of geometry {kind} "
            f"(first: feature {indices[0]}) are not footprints; skipped"
        )
    if not polygons:
        root.fail(
            "no building footprint can be read"
            + (f" ({warnings[0].removeprefix(source + ': ')})" if warnings else "")
        )
    footprints, dropped, outside_far = _to_footprints(
        polygons, origin, bounds_min, bounds_max, source, warnings
    )
    if not footprints and outside_far:
        root.fail(
            f"every building lies outside the bounds, the nearest over "
            f"{_FAR_FROM_ORIGIN_M / 1000:g} km from the world's origin "
            f"({origin.lat:.6f}, {origin.lon:.6f}): is the origin right, and are the "
            "coordinates [longitude, latitude]?"
        )
    return Buildings(tuple(footprints), dropped, tuple(warnings), hashlib.sha256(raw).hexdigest())


# ----------------------------------------------------------------------------------------------
# Reading the GeoJSON


class _Unreadable(Exception):
    """One feature that cannot be read (a warning, not an error)."""


@dataclass(frozen=True)
class _Polygon:
    feature: int
    label: str
    part: int | None
    rings: list[np.ndarray]  # (K, 2) lon, lat each, closed; the first is the shell
    z_min: float
    z_max: float


def _features(data: Any, root: Where) -> list[Any]:
    if not isinstance(data, dict) or not isinstance(data.get("type"), str):
        root.fail('not GeoJSON: a GeoJSON object has a "type"')
    if data["type"] != "FeatureCollection":
        root.fail(f"must be a GeoJSON FeatureCollection, got a {data['type']}")
    crs = data.get("crs")
    if crs is not None:
        name = crs.get("properties", {}).get("name") if isinstance(crs, dict) else None
        if name not in _LONLAT_CRS:
            (root / "crs").fail(
                f"{name or crs!r}: coordinates must be WGS84 longitude/latitude (RFC 7946); "
                "reproject the file (for example with ogr2ogr -t_srs EPSG:4326)"
            )
    features = data.get("features")
    if not isinstance(features, list):
        (root / "features").fail("missing or not a list")
    if not features:
        (root / "features").fail("empty: the collection has no buildings")
    return features


def _label(index: int, feature: Any) -> str:
    ident = None
    if isinstance(feature, dict):
        ident = feature.get("id")
        properties = feature.get("properties")
        if ident is None and isinstance(properties, dict):
            ident = properties.get("id") or properties.get("@id") or properties.get("osm_id")
    return f"feature {index}" + (f" (id {ident})" if ident is not None else "")


def _geometry(feature: Any, root: Where, index: int) -> tuple[str | None, list[list[np.ndarray]]]:
    """The geometry type and its polygons (each a list of closed rings, lon/lat)."""
    if not isinstance(feature, dict) or feature.get("type") != "Feature":
        raise _Unreadable("not a GeoJSON Feature")
    geometry = feature.get("geometry")
    if geometry is None:
        return None, []  # RFC 7946: an unlocated feature; nothing to build
    if not isinstance(geometry, dict) or not isinstance(geometry.get("type"), str):
        raise _Unreadable("geometry has no type")
    kind = geometry["type"]
    if kind not in ("Polygon", "MultiPolygon"):
        return kind, []
    coordinates = geometry.get("coordinates")
    if not isinstance(coordinates, list):
        raise _Unreadable(f"{kind} coordinates missing or not a list")
    polygons = [coordinates] if kind == "Polygon" else coordinates
    if not polygons:
        raise _Unreadable("MultiPolygon has no parts")
    parts = []
    for part, polygon in enumerate(polygons):
        prefix = f"part {part}: " if kind == "MultiPolygon" else ""
        if not isinstance(polygon, list) or not polygon:
            raise _Unreadable(f"{prefix}polygon has no rings")
        rings = [_ring(ring, f"{prefix}ring {r}", root, index) for r, ring in enumerate(polygon)]
        parts.append(rings)
    return kind, parts


def _ring(value: Any, name: str, root: Where, index: int) -> np.ndarray:
    if not isinstance(value, list) or len(value) < 4:
        count = len(value) if isinstance(value, list) else 0
        raise _Unreadable(f"{name}: a ring needs 4 or more positions (closed), got {count}")
    # Exact types: numpy would read the text "24.9" as a number, and True as 1.
    if not all(
        isinstance(position, list)
        and len(position) >= 2
        and type(position[0]) in _NUMBER_TYPES
        and type(position[1]) in _NUMBER_TYPES
        for position in value
    ):
        raise _Unreadable(f"{name}: positions must be [longitude, latitude] numbers")
    ring = np.array([position[:2] for position in value], dtype=float)
    if not np.all(np.isfinite(ring)):
        raise _Unreadable(f"{name}: a coordinate is not finite")
    if np.any(np.abs(ring[:, 0]) > 180.0) or np.any(np.abs(ring[:, 1]) > 90.0):
        # The whole file is in another reference system: one line, not a warning per feature.
        lon, lat = ring[0]
        root.fail(
            f"feature {index}: coordinates ({lon:g}, {lat:g}) are not longitude/latitude "
            "(projected metres?): GeoJSON is WGS84 [longitude, latitude] (RFC 7946)"
        )
    if not np.array_equal(ring[0], ring[-1]):
        raise _Unreadable(f"{name}: not closed (its last position must repeat its first)")
    return ring


def _heights(properties: Any, spec: BuildingsSpec) -> tuple[float, float, list[str]]:
    """(z_min, z_max, notes) of a feature's tags."""
    tags: Mapping[str, Any] = properties if isinstance(properties, dict) else {}
    notes: list[str] = []
    top = _metres(tags, "height", notes)
    if top is None:
        levels = _metres(tags, "building:levels", notes)
        top = spec.default_height if levels is None else levels * spec.level_height
        if levels is not None and levels <= 0:
            notes.append(f"building:levels {levels:g} is not positive: default height used")
            top = spec.default_height
    bottom = _metres(tags, "min_height", notes)
    if bottom is None:
        min_level = _metres(tags, "building:min_level", notes)
        bottom = 0.0 if min_level is None else min_level * spec.level_height
    if not top > bottom:
        raise _Unreadable(f"height {top:g} m is not above its floor {bottom:g} m")
    return bottom, top, notes


def _metres(tags: Mapping[str, Any], key: str, notes: list[str]) -> float | None:
    """A tag's number (metres or a count), None when absent; an unreadable one is noted."""
    value = tags.get(key)
    if value is None:
        return None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        number = float(value)
    else:
        match = _HEIGHT_TEXT.match(value) if isinstance(value, str) else None
        if match is None:
            notes.append(f"{key} {value!r} is not a number of metres: ignored")
            return None
        number = float(match.group(1).replace(",", "."))
    if not math.isfinite(number) or number < 0:
        notes.append(f"{key} {value!r} is not a non-negative number: ignored")
        return None
    return number


# ----------------------------------------------------------------------------------------------
# To the local frame: validate, orient, keep what reaches into the bounds


def _to_footprints(
    polygons: list[_Polygon],
    origin: Home,
    bounds_min: np.ndarray,
    bounds_max: np.ndarray,
    source: str,
    warnings: list[str],
) -> tuple[list[Footprint], int, bool]:
    """The footprints, the count dropped as outside, and whether every polygon was far."""
    rings = [ring for polygon in polygons for ring in polygon.rings]
    lonlat = np.concatenate(rings)
    geodetic = np.column_stack([lonlat[:, 1], lonlat[:, 0], np.zeros(len(lonlat))])
    local = geodetic_to_enu(geodetic, origin)[:, :2]  # one vectorised conversion of all vertices
    offsets = np.cumsum([0] + [len(ring) for ring in rings])
    local_rings = [local[offsets[i] : offsets[i + 1]] for i in range(len(rings))]

    shapes = []
    cursor = 0
    for polygon in polygons:
        count = len(polygon.rings)
        shell, *holes = local_rings[cursor : cursor + count]
        cursor += count
        shapes.append(shapely.Polygon(shell, holes))
    shapes_array = np.array(shapes, dtype=object)
    areas = shapely.area(shapes_array)
    flat = areas <= _FLAT_RATIO * shapely.length(shapes_array) ** 2
    valid = shapely.is_valid(shapes_array) & ~flat
    area = shapely.box(bounds_min[0], bounds_min[1], bounds_max[0], bounds_max[1])
    inside = shapely.intersects(shapes_array, area)
    z_inside = np.array([p.z_max > bounds_min[2] and p.z_min < bounds_max[2] for p in polygons])
    far = bool(np.all(shapely.distance(shapes_array, area) > _FAR_FROM_ORIGIN_M))

    footprints: list[Footprint] = []
    dropped = 0
    oriented = shapely.orient_polygons(shapes_array[valid], exterior_cw=False)
    # An invalid polygon's own tests are undefined: its box says whether it reaches the bounds
    # (outside ones are dropped and counted, not warned about).
    box = shapely.bounds(shapes_array)  # (N, 4) x0, y0, x1, y1
    box_inside = (
        (box[:, 0] <= bounds_max[0])
        & (box[:, 2] >= bounds_min[0])
        & (box[:, 1] <= bounds_max[1])
        & (box[:, 3] >= bounds_min[1])
        & z_inside
    )
    for position, (polygon, is_valid) in enumerate(zip(polygons, valid)):
        if not is_valid and not box_inside[position]:
            dropped += 1
        elif not is_valid:
            reason = shapely.is_valid_reason(shapes_array[position])
            if reason == "Valid Geometry":  # valid, but flat
                reason = "zero area"
            reason = _WHERE.sub(lambda m: f" at ({float(m[1]):.1f}, {float(m[2]):.1f})", reason)
            part = f" part {polygon.part}" if polygon.part is not None else ""
            warnings.append(
                f"{source}: {polygon.label}{part}: not a simple polygon ({reason}); skipped"
            )
    kept = iter(oriented)
    for polygon, is_valid, is_inside, z_ok in zip(polygons, valid, inside, z_inside):
        if not is_valid:
            continue
        shape = next(kept)
        if not (is_inside and z_ok):
            dropped += 1
            continue
        footprints.append(
            Footprint(
                shell=_open_ring(shapely.get_coordinates(shape.exterior)),
                holes=tuple(_open_ring(shapely.get_coordinates(ring)) for ring in shape.interiors),
                z_min=float(polygon.z_min),
                z_max=float(polygon.z_max),
                feature=polygon.feature,
            )
        )
    return footprints, dropped, far


def _open_ring(ring: np.ndarray) -> np.ndarray:
    """A closed ring's vertices without the closing one and without repeated points."""
    ring = ring[:-1]
    keep = np.any(ring != np.roll(ring, 1, axis=0), axis=1)
    return ring[keep]


# ----------------------------------------------------------------------------------------------
# A world file for an area of a map (`uavplan world from-map`)


@dataclass(frozen=True)
class MapArea:
    """A square area of a map: ``center`` (lat, lon) degrees, ``radius_m`` half its side; the
    world's ceiling, ground height AMSL, margin and building heights, in metres."""

    map_file: Path
    center: tuple[float, ...]
    radius_m: float
    ceiling_m: float = 60.0
    ground_amsl_m: float = 0.0
    margin_m: float = 2.0
    level_height_m: float = DEFAULT_LEVEL_HEIGHT_M
    default_height_m: float = DEFAULT_BUILDING_HEIGHT_M
    name: str | None = None


def area_world_text(
    area: MapArea,
    start: tuple[str, tuple[float, ...]],
    goal: tuple[str, tuple[float, ...]],
    folder: Path,
    source: str = "-",
):
    """The world-file text for ``area`` and the World it loads to (checked as any world file:
    start and goal free, in the bounds). ``start``/``goal``: ("geo", (lat, lon, height above
    the ground)) or ("local", (x, y, z)); ``folder``: where the world file goes (the map's
    path is written relative to it). InputError (one line) on a bad choice."""
    import os

    import yaml

    from uavplan.world import world_from_data

    checks = (
        ("--radius", area.radius_m > 0, "must be > 0 metres"),
        ("--ceiling", area.ceiling_m > 0, "must be > 0 metres"),
        ("--margin", area.margin_m >= 0, "must be >= 0 metres"),
        ("--center", -90 <= area.center[0] <= 90, "latitude must be in [-90, 90]"),
        ("--center", -180 <= area.center[1] <= 180, "longitude must be in [-180, 180]"),
    )
    for option, ok, problem in checks:
        if not ok:
            raise InputError(f"{option}: {problem}")
    lat, lon = area.center
    origin = Home.from_degrees(lat, lon, area.ground_amsl_m)

    def local(option: str, point: tuple[str, tuple[float, ...]]) -> list[float]:
        kind, values = point
        if kind == "local":
            return [round(v, 3) for v in values]
        if not (-90 <= values[0] <= 90 and -180 <= values[1] <= 180):
            raise InputError(f"{option}: latitude, longitude out of range: {values[0]}, {values[1]}")
        x, y, _ = geodetic_to_enu(np.array([values[0], values[1], 0.0]), origin)
        return [round(float(x), 3), round(float(y), 3), round(values[2], 3)]

    relative = os.path.relpath(Path(area.map_file).resolve(), Path(folder).resolve())
    r = float(area.radius_m)
    data = {
        "name": area.name or f"{Path(area.map_file).stem} {lat:.5f},{lon:.5f} r{r:g}",
        "origin": {"lat": lat, "lon": lon, "alt_amsl": float(area.ground_amsl_m)},
        "bounds": {"min": [-r, -r, 0.0], "max": [r, r, float(area.ceiling_m)]},
        "start": local("--start", start),
        "goal": local("--goal", goal),
        "safety_margin": float(area.margin_m),
        "buildings": {
            "file": Path(relative).as_posix(),
            "level_height": float(area.level_height_m),
            "default_height": float(area.default_height_m),
        },
    }
    text = (
        f"# uavplan world from-map {Path(area.map_file).name} --center {lat},{lon} "
        f"--radius {r:g}\n" + yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    )
    world = world_from_data(yaml.safe_load(text), str(Path(folder) / Path(source).name))
    return text, world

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


@dataclass(frozen=True, eq=False)
class Buildings:
    """The buildings of one file: ``footprints``, how many features were ``dropped`` as wholly
    outside the bounds, the ``warnings`` (one per unreadable feature) and the file's
    ``sha256`` (for the world's digest)."""

    footprints: tuple[Footprint, ...]
    dropped: int
    warnings: tuple[str, ...]
    sha256: str
    source: str = ""

    def notes(self) -> tuple[str, ...]:
        """What loading it has to say: the warnings, then how many were left out."""
        if not self.dropped:
            return self.warnings
        plural = "s" if self.dropped != 1 else ""
        return (
            *self.warnings,
            f"{self.source}: {self.dropped} polygon{plural} wholly outside the bounds left out",
        )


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
            kind, parts = _geometry(feature)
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
    polygons = _lonlat_checked(polygons, root, warnings)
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
    digest = hashlib.sha256(raw).hexdigest()
    return Buildings(tuple(footprints), dropped, tuple(warnings), digest, source)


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


def _geometry(feature: Any) -> tuple[str | None, list[list[np.ndarray]]]:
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
        rings = [_ring(ring, f"{prefix}ring {r}") for r, ring in enumerate(polygon)]
        parts.append(rings)
    return kind, parts


def _ring(value: Any, name: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) < 4:
        count = len(value) if isinstance(value, list) else 0
        raise _Unreadable(f"{name}: a ring needs 4 or more positions (closed), got {count}")
    # No dtype: text ("24.9") stays text, null an object, ragged positions an error.
    try:
        array = np.array(value)
    except ValueError:
        array = None
    if array is None or array.ndim != 2 or array.shape[1] < 2 or array.dtype.kind not in "fiu":
        raise _Unreadable(f"{name}: positions must be [longitude, latitude] numbers")
    if value[0][:2] != value[-1][:2]:
        raise _Unreadable(f"{name}: not closed (its last position must repeat its first)")
    # Finite values and longitude/latitude ranges: checked over the whole file at once.
    return array[:, :2].astype(float)


def _lonlat_checked(polygons: list[_Polygon], root: Where, warnings: list[str]) -> list[_Polygon]:
    """The polygons whose coordinates are finite (a warning for each other one); one line
    (InputError) when a coordinate is out of longitude/latitude range: the whole file is then
    in another reference system."""
    if not polygons:
        return polygons
    sizes = [sum(len(ring) for ring in polygon.rings) for polygon in polygons]
    vertices = np.concatenate([ring for polygon in polygons for ring in polygon.rings])
    owner = np.repeat(np.arange(len(polygons)), sizes)
    finite = np.isfinite(vertices).all(axis=1)
    out_of_range = finite & ((np.abs(vertices[:, 0]) > 180.0) | (np.abs(vertices[:, 1]) > 90.0))
    if out_of_range.any():
        first = int(np.argmax(out_of_range))
        lon, lat = vertices[first]
        root.fail(
            f"feature {polygons[owner[first]].feature}: coordinates ({lon:g}, {lat:g}) are not "
            "longitude/latitude (projected metres?): GeoJSON is WGS84 [longitude, latitude] "
            "(RFC 7946)"
        )
    if finite.all():
        return polygons
    bad = set(owner[~finite].tolist())
    for position in sorted(bad):
        polygon = polygons[position]
        part = f"part {polygon.part}: " if polygon.part is not None else ""
        warnings.append(
            f"{root.source}: {polygon.label}: {part}a coordinate is not finite; skipped"
        )
    return [polygon for position, polygon in enumerate(polygons) if position not in bad]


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
    """The footprints, the count dropped as outside, and whether every polygon was far.

    Vectorised over every vertex of the file: one conversion to the local frame, one shapely
    call per step (rings, polygons, validity, bounds, orientation, coordinates)."""
    rings = [ring for polygon in polygons for ring in polygon.rings]
    sizes = np.array([len(ring) for ring in rings])
    ring_of_vertex = np.repeat(np.arange(len(rings)), sizes)
    polygon_of_ring = np.repeat(np.arange(len(polygons)), [len(p.rings) for p in polygons])
    lonlat = np.concatenate(rings)
    geodetic = np.column_stack([lonlat[:, 1], lonlat[:, 0], np.zeros(len(lonlat))])
    local = geodetic_to_enu(geodetic, origin)[:, :2]
    shapes = shapely.polygons(
        shapely.linearrings(local, indices=ring_of_vertex), indices=polygon_of_ring
    )
    areas = shapely.area(shapes)
    flat = areas <= _FLAT_RATIO * shapely.length(shapes) ** 2
    valid = shapely.is_valid(shapes) & ~flat
    z_min = np.array([p.z_min for p in polygons])
    z_max = np.array([p.z_max for p in polygons])
    z_inside = (z_max > bounds_min[2]) & (z_min < bounds_max[2])
    # An invalid polygon's own tests are undefined: its box says whether it reaches the bounds.
    box = shapely.bounds(shapes)  # (N, 4) x0, y0, x1, y1
    box_inside = (
        (box[:, 0] <= bounds_max[0])
        & (box[:, 2] >= bounds_min[0])
        & (box[:, 1] <= bounds_max[1])
        & (box[:, 3] >= bounds_min[1])
        & z_inside
    )
    area = shapely.box(bounds_min[0], bounds_min[1], bounds_max[0], bounds_max[1])
    inside = np.zeros(len(polygons), dtype=bool)
    inside[valid] = shapely.intersects(shapes[valid], area) & z_inside[valid]
    far = bool(np.all(shapely.distance(shapes[valid], area) > _FAR_FROM_ORIGIN_M))

    for position in np.flatnonzero(~valid & box_inside):  # outside ones are only counted
        polygon = polygons[position]
        reason = shapely.is_valid_reason(shapes[position])
        if reason == "Valid Geometry":  # valid, but flat
            reason = "zero area"
        reason = _WHERE.sub(lambda m: f" at ({float(m[1]):.1f}, {float(m[2]):.1f})", reason)
        part = f" part {polygon.part}" if polygon.part is not None else ""
        warnings.append(
            f"{source}: {polygon.label}{part}: not a simple polygon ({reason}); skipped"
        )
    dropped = int(np.count_nonzero(~valid & ~box_inside) + np.count_nonzero(valid & ~inside))

    kept = np.flatnonzero(inside)
    oriented = shapely.orient_polygons(shapes[kept], exterior_cw=False)
    shells = _open_rings(shapely.get_exterior_ring(oriented))
    hole_counts = shapely.get_num_interior_rings(oriented)
    with_holes = np.flatnonzero(hole_counts)
    holes: dict[int, tuple[np.ndarray, ...]] = {}
    if len(with_holes):
        owner = np.repeat(with_holes, hole_counts[with_holes])
        number = np.concatenate([np.arange(count) for count in hole_counts[with_holes]])
        opened = _open_rings(shapely.get_interior_ring(oriented[owner], number))
        for index, ring in zip(owner, opened):
            holes[int(index)] = (*holes.get(int(index), ()), ring)
    footprints = [
        Footprint(
            shell=shells[k],
            holes=holes.get(k, ()),
            z_min=float(z_min[position]),
            z_max=float(z_max[position]),
            feature=polygons[position].feature,
        )
        for k, position in enumerate(kept)
    ]
    return footprints, dropped, far


def _open_rings(rings: np.ndarray) -> list[np.ndarray]:
    """Each closed ring's (n, 2) vertices without the closing one and without a point that
    repeats the one before it (cyclically)."""
    if len(rings) == 0:
        return []
    coordinates, index = shapely.get_coordinates(rings, return_index=True)
    starts = np.flatnonzero(np.r_[True, index[1:] != index[:-1]])
    ends = np.r_[starts[1:], len(index)]
    last = np.zeros(len(index), dtype=bool)
    last[ends - 1] = True
    coordinates, index = coordinates[~last], index[~last]
    starts = starts - np.arange(len(starts))  # each earlier ring lost its closing vertex
    previous = np.arange(len(index)) - 1
    ends = np.r_[starts[1:], len(index)]
    previous[starts] = ends - 1
    keep = np.any(coordinates != coordinates[previous], axis=1)
    kept_index = index[keep]
    cuts = np.flatnonzero(kept_index[1:] != kept_index[:-1]) + 1
    return np.split(coordinates[keep], cuts)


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
            raise InputError(
                f"{option}: latitude, longitude out of range: {values[0]}, {values[1]}"
            )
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

"""The world: bounds, start, goal, obstacles and safety margin, loaded from a YAML world file.

The world-file format is a contract (design.md): tests, benchmarks and outside tools read it.

```yaml
name: A                                      # optional
bounds: {min: [0, 0, 0], max: [10, 10, 10]}  # metres, local ENU: x east, y north, z up
start: [0, 0, 2]
goal: [10, 10, 5]
safety_margin: 0.0                           # optional; least clearance from every obstacle surface
obstacles:
  - sphere:   {center: [3, 3, 3], radius: 1.0}
  - cylinder: {center: [5, 5], radius: 0.8, z_min: 0, z_max: 8}   # vertical, capped
  - box:      {min: [6, 1, 0], max: [7, 3, 6]}                   # axis-aligned
  - prism:    {footprint: [[0, 0], [4, 0], [4, 2], [2, 2], [2, 4], [0, 4]], z_min: 0, z_max: 6,
               holes: []}   # a vertical extrusion of a simple polygon (either winding)
origin: {lat: 60.1699, lon: 24.9384, alt_amsl: 12.0}   # optional; WGS84 of the local (0, 0, 0)
buildings: {file: blocks.geojson, level_height: 3.0, default_height: 10.0}   # needs origin
terrain: {file: N36W085.hgt}                 # needs origin; or .tif (extra geo), .npz; voids: fill
                                             # or {synthetic: {cell, ridges, waves}} (uavplan.terrain)
terrain_clearance: 20.0                      # metres above the ground on every checked segment
start_agl: 30.0                              # optional: start's z from the ground (goal_agl too)
```

A footprint is ``[x, y]`` vertices, closed or not; ``holes`` (optional) are rings inside it.
``terrain`` (uavplan.terrain) puts the ground under the world: z stays the height above
``origin.alt_amsl``, so the ground is at dem(x, y) − alt_amsl.

``buildings`` (uavplan.mapdata, loaded only then) adds one prism per polygon of a GeoJSON file.

Every problem with a file is one ``InputError`` line: ``FILE: FIELD: what is wrong``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan.fields import (
    Where,
    describe,
    expect_list,
    expect_mapping,
    expect_non_negative,
    expect_number,
    expect_place,
    expect_positive,
    expect_string,
    expect_vector,
    load_yaml_file,
    require_keys,
)
from uavplan.geometry import (
    Boxes,
    Cylinders,
    Geometry,
    PointField,
    SegmentChecker,
    Spheres,
    signed_distances,
)
from uavplan.prisms import Prisms, clean_ring, footprint_problem

if TYPE_CHECKING:
    from uavplan.terrain import Terrain


@dataclass(frozen=True)
class GeoOrigin:
    """The WGS84 place of the local frame's (0, 0, 0): degrees, and metres above mean sea
    level; z in the world is the height above ``alt_amsl``."""

    lat: float
    lon: float
    alt_amsl: float


ORIGIN_KEYS = ("lat", "lon", "alt_amsl")


def origin_from_data(value: Any, where: Where) -> GeoOrigin:
    """The checked ``origin:`` of a world file."""
    return GeoOrigin(*expect_place(value, where, ORIGIN_KEYS))


@dataclass(frozen=True, eq=False)
class World:
    """A planning problem's space. Arrays are float64, metres, local ENU.

    ``bounds_min``, ``bounds_max``, ``start``, ``goal``: (3,). ``margin`` is the least clearance
    a free point keeps from every obstacle surface.
    """

    bounds_min: np.ndarray
    bounds_max: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    margin: float = 0.0
    spheres: Spheres = field(default_factory=Spheres.empty)
    cylinders: Cylinders = field(default_factory=Cylinders.empty)
    boxes: Boxes = field(default_factory=Boxes.empty)
    prisms: Prisms = field(default_factory=Prisms.empty)
    name: str = ""
    source: str = ""
    origin: GeoOrigin | None = None
    # The buildings file's SHA-256 (the digest covers it) and what reading it warned.
    buildings_sha256: str = ""
    notes: tuple[str, ...] = ()
    terrain: Terrain | None = None
    # The terrain file (its absolute path, for to_dict) and its voids policy, or the synthetic
    # surface's fields.
    terrain_spec: dict[str, Any] = field(default_factory=dict)
    # The engine of its tests (uavplan.engines); not part of its content or digest.
    engine: str = "numpy"

    @property
    def obstacle_count(self) -> int:
        return (
            len(self.spheres.radii)
            + len(self.cylinders.radii)
            + len(self.boxes.mins)
            + len(self.prisms)
        )

    @property
    def extent(self) -> np.ndarray:
        """(3,) side lengths of the bounds."""
        return self.bounds_max - self.bounds_min

    @cached_property
    def scale(self) -> float:
        """A length that sizes the world (the bounds' diagonal / √3: 10 for the paper's 10 m cube).

        Every default length in the planners is a multiple of it, so a 500 m city needs no
        hand-tuned steps.
        """
        return float(np.linalg.norm(self.extent) / math.sqrt(3.0))

    @cached_property
    def geometry(self) -> Geometry:
        """What the collision tests read (geometry.py): obstacles, bounds, margin and scale.
        A compiled world's ground is a ``CompiledTerrain`` (the same heights, compiled tests)."""
        terrain = self.terrain
        if terrain is not None and self.engine == "compiled":
            from uavplan.compiled.terrain import CompiledTerrain

            terrain = CompiledTerrain.of(terrain)
        return Geometry(
            bounds_min=self.bounds_min,
            bounds_max=self.bounds_max,
            margin=self.margin,
            scale=self.scale,
            spheres=self.spheres,
            cylinders=self.cylinders,
            boxes=self.boxes,
            prisms=self.prisms,
            terrain=terrain,
            engine=self.engine,
        )

    def with_engine(self, engine: str) -> World:
        """This world with its tests run by ``engine`` ("numpy" or "compiled"); itself if
        it already is. A new world: its per-world arrays are built again, on first use."""
        if engine == self.engine:
            return self
        return dataclasses.replace(self, engine=engine)

    @property
    def point_field(self) -> PointField:
        """The world's point-distance formula, with its per-world arrays built once."""
        return self.geometry.point_field

    @property
    def segment_checker(self) -> SegmentChecker:
        """The world's exact segment tests, with their per-world arrays built once."""
        return self.geometry.segment_checker

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(N,) True where the (N, 3) points lie inside the bounds (inclusive)."""
        return self.geometry.contains(points)

    @cached_property
    def digest(self) -> str:
        """A fingerprint of the world's content (bounds, start, goal, margin, obstacles; not its
        name or file), so a result can tell which world it was planned on."""
        content = {k: v for k, v in self.to_dict().items() if k != "name"}
        if self.buildings_sha256:
            content["buildings_sha256"] = self.buildings_sha256
        if self.terrain is not None:
            # The DEM's content and how it was read, not where the file lies.
            content["terrain"] = {
                "sha256": self.terrain.sha256,
                "voids": self.terrain_spec.get("voids", "refuse"),
            }
        text = json.dumps(content, sort_keys=True, separators=(",", ":"))
        return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]

    def to_dict(self) -> dict[str, Any]:
        """The world in the world-file format (plain lists), for results and plots."""
        obstacles: list[dict[str, Any]] = []
        for center, radius in zip(self.spheres.centers, self.spheres.radii):
            obstacles.append({"sphere": {"center": center.tolist(), "radius": float(radius)}})
        c = self.cylinders
        for center, radius, low, high in zip(c.centers, c.radii, c.z_min, c.z_max):
            obstacles.append(
                {
                    "cylinder": {
                        "center": center.tolist(),
                        "radius": float(radius),
                        "z_min": float(low),
                        "z_max": float(high),
                    }
                }
            )
        for low, high in zip(self.boxes.mins, self.boxes.maxs):
            obstacles.append({"box": {"min": low.tolist(), "max": high.tolist()}})
        p = self.prisms
        for shell, holes, low, high in zip(p.shells, p.holes, p.z_min, p.z_max):
            body: dict[str, Any] = {"footprint": shell.tolist()}
            if holes:
                body["holes"] = [hole.tolist() for hole in holes]
            body.update(z_min=float(low), z_max=float(high))
            obstacles.append({"prism": body})
        data: dict[str, Any] = {}
        if self.name:
            data["name"] = self.name
        data["bounds"] = {"min": self.bounds_min.tolist(), "max": self.bounds_max.tolist()}
        data["start"] = self.start.tolist()
        data["goal"] = self.goal.tolist()
        data["safety_margin"] = self.margin
        if self.origin is not None:
            data["origin"] = {
                "lat": self.origin.lat,
                "lon": self.origin.lon,
                "alt_amsl": self.origin.alt_amsl,
            }
        if self.terrain is not None:
            data["terrain"] = dict(self.terrain_spec)
            data["terrain_clearance"] = self.terrain.clearance
        data["obstacles"] = obstacles
        return data


# ----------------------------------------------------------------------------------------------
# Loading and validation (fields.py's checks: one wording for one mistake in every file)

_SHAPES = ("box", "cylinder", "prism", "sphere")


def _format(number: float) -> str:
    return f"{number:g}"


def load_world(path: str | Path) -> World:
    """Load and validate a world file. Raises InputError with one line on any problem."""
    return world_from_data(load_yaml_file(path), source=str(path))


def world_from_data(data: Any, source: str = "<world>") -> World:
    """Validate parsed world data (as from YAML) and build a World."""
    root = Where(source)
    if not isinstance(data, dict):
        root.fail(f"must be a mapping of world fields, got {describe(data)}")
    top = require_keys(
        expect_mapping(data, root),
        ("bounds", "start", "goal"),
        ("name", "safety_margin", "obstacles", "origin", "buildings", *_TERRAIN_KEYS),
        root,
    )
    name = expect_string(top["name"], root / "name") if "name" in top else ""
    bounds = require_keys(
        expect_mapping(top["bounds"], root / "bounds"), ("min", "max"), (), root / "bounds"
    )
    low = expect_vector(bounds["min"], root / "bounds" / "min", 3)
    high = expect_vector(bounds["max"], root / "bounds" / "max", 3)
    for axis in range(3):
        if not low[axis] < high[axis]:
            (root / "bounds" / "max" / axis).fail(
                f"must exceed bounds.min[{axis}] ({_format(high[axis])} <= {_format(low[axis])}):"
                " the bounds are empty"
            )
    margin = expect_non_negative(top.get("safety_margin", 0.0), root / "safety_margin")
    start = expect_vector(top["start"], root / "start", 3)
    goal = expect_vector(top["goal"], root / "goal", 3)
    origin = origin_from_data(top["origin"], root / "origin") if "origin" in top else None
    terrain, terrain_spec = _terrain(top, origin, low, high, root)
    spheres, cylinders, boxes, prisms = _obstacles(top.get("obstacles", []), root / "obstacles")
    buildings = None
    if "buildings" in top:
        buildings = _buildings(top["buildings"], origin, low, high, source)
        prisms = _with_footprints(prisms, [_on_ground(f, terrain) for f in buildings.footprints])
    if terrain is not None:
        start = _above_ground(top, "start_agl", start, terrain, root)
        goal = _above_ground(top, "goal_agl", goal, terrain, root)
    world = World(
        bounds_min=low,
        bounds_max=high,
        start=start,
        goal=goal,
        margin=margin,
        spheres=spheres,
        cylinders=cylinders,
        boxes=boxes,
        prisms=prisms,
        name=name,
        source=source,
        origin=origin,
        buildings_sha256="" if buildings is None else buildings.sha256,
        notes=(() if buildings is None else buildings.notes()) + _terrain_notes(terrain),
        terrain=terrain,
        terrain_spec=terrain_spec,
    )
    _check_endpoint(world, start, root / "start")
    _check_endpoint(world, goal, root / "goal")
    if np.array_equal(start, goal):
        (root / "goal").fail("equals start: there is nothing to plan")
    return world


def _buildings(
    value: Any, origin: GeoOrigin | None, low: np.ndarray, high: np.ndarray, source: str
):
    """The checked ``buildings:`` entry's Buildings (uavplan.mapdata), about the origin."""
    from uavplan.mapdata import buildings_spec, load_buildings  # shapely: only for maps
    from uavplan.mission.items import Home

    where = Where(source) / "buildings"
    spec = buildings_spec(value, where, Path(source).parent)
    if origin is None:
        where.fail("needs the world's origin (origin: {lat, lon, alt_amsl}) to place the map")
    home = Home.from_degrees(origin.lat, origin.lon, origin.alt_amsl)
    return load_buildings(spec, home, low, high)


def _with_footprints(prisms: Prisms, footprints) -> Prisms:
    """``prisms`` and, after them, the buildings' (validated and oriented by mapdata)."""
    return Prisms(
        (*prisms.shells, *(f.shell for f in footprints)),
        (*prisms.holes, *(f.holes for f in footprints)),
        np.concatenate([prisms.z_min, [f.z_min for f in footprints]]),
        np.concatenate([prisms.z_max, [f.z_max for f in footprints]]),
    )

def _on_ground(footprint: Any, terrain: Terrain | None) -> Any:
    """A building's footprint standing on the terrain: its heights, measured from the ground,
    become z from the lowest ground under its footprint (base) to the highest plus its height
    (roof): on a slope the prism encloses the building, never less."""
    if terrain is None:
        return footprint
    lowest, highest = terrain.ground_range(footprint.shell.min(axis=0), footprint.shell.max(axis=0))
    return dataclasses.replace(
        footprint, z_min=footprint.z_min + lowest, z_max=footprint.z_max + highest
    )


_TERRAIN_KEYS = ("terrain", "terrain_clearance", "start_agl", "goal_agl")
_VOIDS = ("refuse", "fill")


def _terrain(
    top: dict, origin: GeoOrigin | None, low: np.ndarray, high: np.ndarray, root: Where
) -> tuple[Terrain | None, dict[str, Any]]:
    """The world's terrain (None without ``terrain:``) and its spec as given."""
    if "terrain" not in top:
        for key in _TERRAIN_KEYS[1:]:
            if key in top:
                (root / key).fail("needs a terrain (terrain: {file: DEM})")
        return None, {}
    from uavplan.terrain import LocalFrame, local_terrain, read_dem, synthetic_surface

    where = root / "terrain"
    spec = expect_mapping(top["terrain"], where)
    clearance = expect_non_negative(top.get("terrain_clearance", 0.0), root / "terrain_clearance")
    if "synthetic" in spec:  # a procedural ground given in the file itself (generated worlds)
        require_keys(spec, ("synthetic",), (), where)
        surface = synthetic_surface(spec["synthetic"], where / "synthetic")
        place = f"{root.source}: terrain.synthetic"
        return surface.terrain(low[:2], high[:2], clearance, place), {
            "synthetic": surface.to_dict()
        }
    spec = require_keys(spec, ("file",), ("voids",), where)
    name = expect_string(spec["file"], where / "file")
    voids = expect_string(spec.get("voids", "refuse"), where / "voids")
    if voids not in _VOIDS:
        (where / "voids").fail(f"must be one of {', '.join(_VOIDS)}, got {voids!r}")
    if origin is None:
        where.fail("needs the world's origin (origin: {lat, lon, alt_amsl}) to place the DEM")
    place = f"{root.source}: terrain.file"  # how read_dem names it in an error
    path = Path(root.source).parent / name
    frame = LocalFrame(
        float(low[0]),
        float(low[1]),
        float(high[0]),
        float(high[1]),
        origin.lat,
        origin.lon,
        origin.alt_amsl,
    )
    terrain = local_terrain(read_dem(path, place), frame, clearance, voids == "fill", place)
    # The file by its absolute path, so that the world's data (to_dict) loads from anywhere
    # on this machine (a benchmark's workers rebuild worlds from it).
    given = {"file": str(path.resolve())}
    if voids != "refuse":
        given["voids"] = voids
    return terrain, given


def _above_ground(
    top: dict, key: str, point: np.ndarray, terrain: Terrain, root: Where
) -> np.ndarray:
    """``point`` with its z set ``top[key]`` metres above the ground under it, if given."""
    if key not in top:
        return point
    height = expect_number(top[key], root / key)
    return np.array([point[0], point[1], terrain.ground(point[None, :2])[0] + height])


def _terrain_notes(terrain: Terrain | None) -> tuple[str, ...]:
    if terrain is None or not terrain.voids_filled:
        return ()
    return (f"terrain: {terrain.voids_filled} void DEM posts filled from their neighbours",)


def _obstacles(items: Any, where: Where) -> tuple[Spheres, Cylinders, Boxes, Prisms]:
    items = expect_list([] if items is None else items, where)
    spheres: list[tuple[np.ndarray, float]] = []
    cylinders: list[tuple[np.ndarray, float, float, float]] = []
    boxes: list[tuple[np.ndarray, np.ndarray]] = []
    prisms: list[tuple[np.ndarray, tuple[np.ndarray, ...], float, float]] = []
    for index, item in enumerate(items):
        place = where / index
        if not isinstance(item, dict) or len(item) != 1:
            count = f"{len(item)} keys" if isinstance(item, dict) else describe(item)
            place.fail(
                "must be a mapping with exactly one shape (box, cylinder, prism or sphere),"
                f" got {count}"
            )
        ((kind, body),) = item.items()
        if kind not in _SHAPES:
            (place / str(kind)).fail(f"unknown shape (allowed: {', '.join(_SHAPES)})")
        place = place / kind
        if kind == "sphere":
            fields = require_keys(expect_mapping(body, place), ("center", "radius"), (), place)
            spheres.append(
                (
                    expect_vector(fields["center"], place / "center", 3),
                    expect_positive(fields["radius"], place / "radius"),
                )
            )
        elif kind == "cylinder":
            fields = require_keys(
                expect_mapping(body, place), ("center", "radius", "z_min", "z_max"), (), place
            )
            center = expect_vector(fields["center"], place / "center", 2)
            radius = expect_positive(fields["radius"], place / "radius")
            cylinders.append((center, radius, *_z_range(fields, place)))
        elif kind == "box":
            fields = require_keys(expect_mapping(body, place), ("min", "max"), (), place)
            low = expect_vector(fields["min"], place / "min", 3)
            high = expect_vector(fields["max"], place / "max", 3)
            for axis in range(3):
                if not low[axis] < high[axis]:
                    (place / "max" / axis).fail(
                        f"must exceed min[{axis}] ({_format(high[axis])} <= {_format(low[axis])})"
                    )
            boxes.append((low, high))
        else:
            prisms.append(_prism(body, place))
    return (
        Spheres(
            np.array([c for c, _ in spheres]).reshape(-1, 3), np.array([r for _, r in spheres])
        ),
        Cylinders(
            np.array([c[0] for c in cylinders]).reshape(-1, 2),
            np.array([c[1] for c in cylinders]),
            np.array([c[2] for c in cylinders]),
            np.array([c[3] for c in cylinders]),
        ),
        Boxes(
            np.array([b[0] for b in boxes]).reshape(-1, 3),
            np.array([b[1] for b in boxes]).reshape(-1, 3),
        ),
        Prisms(
            tuple(p[0] for p in prisms),
            tuple(p[1] for p in prisms),
            np.array([p[2] for p in prisms]),
            np.array([p[3] for p in prisms]),
        ),
    )


def _z_range(fields: dict, where: Where) -> tuple[float, float]:
    z_min = expect_number(fields["z_min"], where / "z_min")
    z_max = expect_number(fields["z_max"], where / "z_max")
    if not z_min < z_max:
        (where / "z_max").fail(f"must exceed z_min ({_format(z_max)} <= {_format(z_min)})")
    return z_min, z_max


def _prism(body: Any, where: Where) -> tuple[np.ndarray, tuple[np.ndarray, ...], float, float]:
    fields = require_keys(
        expect_mapping(body, where), ("footprint", "z_min", "z_max"), ("holes",), where
    )
    shell = _ring(fields["footprint"], where / "footprint")
    holes = tuple(
        _ring(hole, where / "holes" / index)
        for index, hole in enumerate(expect_list(fields.get("holes") or [], where / "holes"))
    )
    problem = footprint_problem(shell, list(holes))
    if problem:
        (where / problem[0]).fail(problem[1])
    return shell, holes, *_z_range(fields, where)


def _ring(value: Any, where: Where) -> np.ndarray:
    """(n, 2) a ring's vertices, without a closing repeat of the first or repeats in a row."""
    points = expect_list(value, where)
    return clean_ring(np.array([expect_vector(v, where / i, 2) for i, v in enumerate(points)]))


def _check_endpoint(world: World, point: np.ndarray, where: Where) -> None:
    if not world.contains(point[None, :])[0]:
        where.fail(
            f"{_format_point(point)} lies outside the bounds "
            f"{_format_point(world.bounds_min)}..{_format_point(world.bounds_max)}"
        )
    if world.terrain is not None:
        _check_above_ground(world.terrain, point, world.scale, where)
    distances = signed_distances(world, point[None, :])[0]
    distance = float(distances.min()) if len(distances) else math.inf
    if distance < world.margin:
        inside = "inside an obstacle" if distance < 0 else "within the safety margin of an obstacle"
        where.fail(
            f"{_format_point(point)} lies {inside} (clearance {distance:.3g} m, "
            f"margin {world.margin:g} m)"
        )


def _check_above_ground(terrain: Terrain, point: np.ndarray, scale: float, where: Where) -> None:
    """One line when ``point`` (3,) is under the ground or nearer to it than the clearance."""
    if terrain.points_clear(point[None, :], scale)[0]:
        return
    height = float(terrain.height_above(point[None, :])[0])
    ground = float(terrain.ground(point[None, :2])[0])
    if height < 0:
        where.fail(
            f"{_format_point(point)} lies below the ground ({-height:.3g} m under it; the "
            f"ground is at z = {ground:.6g} m)"
        )
    where.fail(
        f"{_format_point(point)} lies {height:.3g} m above the ground (at z = {ground:.6g} m), "
        f"closer than terrain_clearance {terrain.clearance:g} m"
    )


def _format_point(point: np.ndarray) -> str:
    return "(" + ", ".join(_format(v) for v in point) + ")"

"""A plan result as GeoJSON (RFC 7946), for QGIS, geojson.io and any web map: one
FeatureCollection in WGS84 of the path, the waypoints, the geofence and the world's obstacles.

Features, each with a ``kind`` property:

- ``path`` LineStrings: the planner's path (``stage: "raw"``), the smoothed one and the flown
  waypoints' line, with ``altitudes_m`` (above home) per vertex;
- ``waypoint`` Points: ``index`` (0 = start), ``altitude_m`` above home, ``altitude_amsl_m``,
  and, when the world has terrain, ``agl_m``: the height above the ground under it (the
  world's bilinear surface);
- ``fence`` Polygons: ``inclusion`` true/false (a circle as a 72-gon, with its ``radius_m``);
- ``obstacle`` Polygons: the footprint of each obstacle (``shape``: prism, box, cylinder,
  sphere), ``z_min_m``/``z_max_m`` in the world's frame and ``top_amsl_m``.

Positions are [longitude, latitude] (RFC 7946 section 3.1.1); no third element, because
RFC 7946 altitudes are above the WGS84 ellipsoid and uavplan's are above home or mean sea
level: they are properties. Rings are closed, exteriors counter-clockwise and holes clockwise
(the right-hand rule, section 3.1.6).
"""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan.mission.geo import enu_to_geodetic, origin_home, world_to_geodetic
from uavplan.mission.items import Home, e7_to_degrees

if TYPE_CHECKING:
    from uavplan.mission.items import Mission
    from uavplan.world import World

# Vertices of a circle's polygon (a fence circle, a cylinder's or a sphere's outline).
CIRCLE_VERTICES = 72
# Decimal places of a degree: 1e-9 degree is 0.1 mm, below any map's precision.
DEGREE_DIGITS = 9


def plan_geojson(data: dict[str, Any], mission: Mission, world: World) -> dict[str, Any]:
    """The FeatureCollection of a plan result ``data`` (its paths in ``world``'s frame), its
    ``mission`` (home, waypoints, fence) and the ``world``'s obstacles."""
    home = mission.home
    origin = origin_home(world.origin)
    features: list[dict[str, Any]] = []
    for stage, key in (("raw", "path"), ("smoothed", "smoothed_path"), ("waypoints", "waypoints")):
        points = data.get(key)
        if points:
            features.append(_path_feature(np.asarray(points, dtype=float), stage, home, origin))
    waypoints = data.get("waypoints") or []
    if waypoints:
        local = np.asarray(waypoints, dtype=float)
        geo = world_to_geodetic(local, home, origin)
        agl = None if world.terrain is None else world.terrain.height_above(local)
        for index, (lat, lon, alt) in enumerate(geo):
            properties = {
                "kind": "waypoint",
                "index": index,
                "altitude_m": round(float(alt), 3),
                "altitude_amsl_m": round(float(alt) + home.alt_amsl_m, 3),
            }
            if agl is not None:
                properties["agl_m"] = round(float(agl[index]), 3)
            features.append(
                _feature({"type": "Point", "coordinates": _position(lon, lat)}, properties)
            )
    features.extend(_fence_features(mission))
    features.extend(_obstacle_features(world, home, origin))
    return {"type": "FeatureCollection", "features": features}


def format_geojson(data: dict[str, Any], mission: Mission, world: World) -> str:
    """:func:`plan_geojson` as the text of a .geojson file."""
    return json.dumps(plan_geojson(data, mission, world), allow_nan=False) + "\n"


def _feature(geometry: dict[str, Any], properties: dict[str, Any]) -> dict[str, Any]:
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def _position(lon: float, lat: float) -> list[float]:
    return [round(float(lon), DEGREE_DIGITS), round(float(lat), DEGREE_DIGITS)]


def _path_feature(points: np.ndarray, stage: str, home: Home, origin: Home | None) -> dict:
    """A LineString of (N, 3) world points; a single point is drawn as a Point."""
    geo = world_to_geodetic(points, home, origin)
    coordinates = [_position(lon, lat) for lat, lon, _ in geo]
    geometry = (
        {"type": "LineString", "coordinates": coordinates}
        if len(coordinates) >= 2
        else {"type": "Point", "coordinates": coordinates[0]}
    )
    altitudes = [round(float(alt), 3) for alt in geo[:, 2]]
    return _feature(geometry, {"kind": "path", "stage": stage, "altitudes_m": altitudes})


def _signed_area(ring: np.ndarray) -> float:
    """Twice the signed area of an (N, 2) ring (closed or not): > 0 counter-clockwise."""
    x, y = ring[:, 0], ring[:, 1]
    return float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _ring(lonlat: np.ndarray, exterior: bool) -> list[list[float]]:
    """A closed ring of (N, 2) [lon, lat] in the right-hand rule's direction."""
    ring = lonlat
    if np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    if (_signed_area(ring) > 0) != exterior:
        ring = ring[::-1]
    positions = [_position(lon, lat) for lon, lat in ring]
    return [*positions, positions[0]]


def _polygon(shell: np.ndarray, holes: list[np.ndarray] = ()) -> dict[str, Any]:
    """A GeoJSON Polygon of (N, 2) [lon, lat] rings."""
    return {
        "type": "Polygon",
        "coordinates": [_ring(shell, True), *(_ring(hole, False) for hole in holes)],
    }


def _circle_xy(center: np.ndarray, radius: float) -> np.ndarray:
    angle = np.linspace(0.0, 2 * math.pi, CIRCLE_VERTICES, endpoint=False)
    return np.column_stack([center[0] + radius * np.cos(angle), center[1] + radius * np.sin(angle)])


def _fence_features(mission: Mission) -> list[dict[str, Any]]:
    features = []
    for polygon in mission.fence.polygons:
        lonlat = np.array([[e7_to_degrees(b), e7_to_degrees(a)] for a, b in polygon.vertices])
        features.append(
            _feature(_polygon(lonlat), {"kind": "fence", "inclusion": polygon.inclusion})
        )
    for circle in mission.fence.circles:
        # The circle drawn about its own centre (a local frame there), as the autopilot keeps it.
        center = Home(circle.center[0], circle.center[1], mission.home.alt_amsl_m)
        outline = _circle_xy(np.zeros(2), circle.radius_m)
        geo = enu_to_geodetic(np.column_stack([outline, np.zeros(len(outline))]), center)
        features.append(
            _feature(
                _polygon(geo[:, [1, 0]]),
                {"kind": "fence", "inclusion": circle.inclusion, "radius_m": circle.radius_m},
            )
        )
    return features


def _obstacle_features(world: World, home: Home, origin: Home | None) -> list[dict[str, Any]]:
    """Each obstacle's footprint, from the world-file form (the contract) of the world."""
    anchor_amsl = (origin or home).alt_amsl_m
    features = []
    for index, item in enumerate(world.to_dict()["obstacles"]):
        ((shape, body),) = item.items()
        holes: list[np.ndarray] = []
        if shape == "prism":
            shell = np.asarray(body["footprint"], dtype=float)
            holes = [np.asarray(hole, dtype=float) for hole in body.get("holes") or []]
            z_min, z_max = body["z_min"], body["z_max"]
        elif shape == "box":
            (x0, y0, z_min), (x1, y1, z_max) = body["min"], body["max"]
            shell = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
        elif shape == "cylinder":
            shell = _circle_xy(np.asarray(body["center"], dtype=float), body["radius"])
            z_min, z_max = body["z_min"], body["z_max"]
        elif shape == "sphere":
            center = np.asarray(body["center"], dtype=float)
            shell = _circle_xy(center, body["radius"])
            z_min, z_max = center[2] - body["radius"], center[2] + body["radius"]
        else:  # a kind this writer does not know yet is left out, not guessed
            continue
        rings = [_lonlat(ring, home, origin) for ring in (shell, *holes)]
        features.append(
            _feature(
                _polygon(rings[0], rings[1:]),
                {
                    "kind": "obstacle",
                    "shape": shape,
                    "index": index,
                    "z_min_m": float(z_min),
                    "z_max_m": float(z_max),
                    "top_amsl_m": round(float(z_max) + anchor_amsl, 3),
                },
            )
        )
    return features


def _lonlat(ring_xy: np.ndarray, home: Home, origin: Home | None) -> np.ndarray:
    """(N, 2) world metres to (N, 2) [lon, lat]."""
    flat = np.column_stack([ring_xy, np.zeros(len(ring_xy))])
    geo = world_to_geodetic(flat, home, origin)
    return geo[:, [1, 0]]

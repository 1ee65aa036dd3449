"""`--output PATH.geojson` and `export`: RFC 7946 FeatureCollections, checked by an independent
checker written here from the RFC (not by the writer's own code), and placed right on the map."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from support import ROOT
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.errors import InputError
from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.fence import FenceSettings, Zone, with_fence_and_rally
from uavplan.mission.files import read_mission
from uavplan.mission.geo import geodetic_to_enu
from uavplan.mission.geojson import plan_geojson
from uavplan.mission.items import Home
from uavplan.world import world_from_data

GEOMETRIES = ("Point", "MultiPoint", "LineString", "MultiLineString", "Polygon", "MultiPolygon",
              "GeometryCollection")  # fmt: skip


def shoelace(ring) -> float:
    """Twice the signed area of a closed ring of [lon, lat] positions (> 0 counter-clockwise)."""
    return sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring[:-1], ring[1:]))


def check_position(position, where):
    assert isinstance(position, list) and len(position) in (2, 3), where
    assert all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in position), where
    assert all(math.isfinite(v) for v in position), where
    lon, lat = position[0], position[1]
    assert -180 <= lon <= 180 and -90 <= lat <= 90, f"{where}: {position} is not [lon, lat]"


def check_polygon(rings, where):
    assert isinstance(rings, list) and rings, where
    for r, ring in enumerate(rings):
        assert len(ring) >= 4, f"{where} ring {r}: fewer than 4 positions"
        for position in ring:
            check_position(position, where)
        assert ring[0] == ring[-1], f"{where} ring {r}: not closed"
        area = shoelace(ring)
        # RFC 7946 3.1.6: exterior rings counter-clockwise, holes clockwise.
        assert (area > 0) if r == 0 else (area < 0), f"{where} ring {r}: wrong winding"
    shape = shapely.Polygon(rings[0], rings[1:])
    assert shape.is_valid, f"{where}: {shapely.is_valid_reason(shape)}"


def check_geometry(geometry, where):
    if geometry is None:
        return
    assert isinstance(geometry, dict) and geometry.get("type") in GEOMETRIES, where
    kind = geometry["type"]
    assert "crs" not in geometry
    if kind == "GeometryCollection":
        for g in geometry["geometries"]:
            check_geometry(g, where)
        return
    coordinates = geometry["coordinates"]
    if kind == "Point":
        check_position(coordinates, where)
    elif kind in ("MultiPoint", "LineString"):
        assert kind == "MultiPoint" or len(coordinates) >= 2, f"{where}: a line of one position"
        for position in coordinates:
            check_position(position, where)
    elif kind == "MultiLineString":
        for line in coordinates:
            check_geometry({"type": "LineString", "coordinates": line}, where)
    elif kind == "Polygon":
        check_polygon(coordinates, where)
    else:
        for polygon in coordinates:
            check_polygon(polygon, where)


def check_rfc7946(document):
    """Raises AssertionError where ``document`` breaks RFC 7946 (sections 3, 3.1, 3.2, 3.3, 4)."""
    assert document.get("type") == "FeatureCollection"
    assert "crs" not in document  # 4: no crs member; WGS84 lon/lat only
    assert isinstance(document.get("features"), list)
    for index, feature in enumerate(document["features"]):
        where = f"feature {index}"
        assert feature.get("type") == "Feature", where
        assert "geometry" in feature and "properties" in feature, where
        assert feature["properties"] is None or isinstance(feature["properties"], dict), where
        check_geometry(feature["geometry"], where)
    json.dumps(document, allow_nan=False)  # finite numbers only


def test_the_checker_catches_what_it_checks():
    square = [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]
    good = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [square]}}
    ]}  # fmt: skip
    check_rfc7946(good)
    bad_documents = [
        [square[::-1]],  # clockwise exterior
        [[[0, 0], [1, 0], [1, 1], [0, 1]]],  # not closed
        [square, square],  # a counter-clockwise hole
        [[[0, 0], [0, 91], [1, 1], [0, 0]]],  # latitude out of range
    ]
    for rings in bad_documents:
        document = json.loads(json.dumps(good))
        document["features"][0]["geometry"]["coordinates"] = rings
        with pytest.raises(AssertionError):
            check_rfc7946(document)


ORIGIN = {"lat": 60.1699, "lon": 24.9384, "alt_amsl": 12.0}


def placed_world(**extra):
    data = {
        "bounds": {"min": [0, 0, 0], "max": [120, 100, 40]},
        "start": [5, 5, 10],
        "goal": [110, 90, 12],
        "origin": ORIGIN,
        "obstacles": [
            {"box": {"min": [40, 0, 0], "max": [50, 60, 40]}},
            {"cylinder": {"center": [80, 50], "radius": 6, "z_min": 0, "z_max": 25}},
            {"sphere": {"center": [60, 80, 20], "radius": 5}},
            # clockwise in the file, with a counter-clockwise courtyard: written the other way
            {
                "prism": {
                    "footprint": [[70, 70], [70, 95], [100, 95], [100, 70]],
                    "holes": [[[80, 80], [90, 80], [90, 88], [80, 88]]],
                    "z_min": 0,
                    "z_max": 15,
                }
            },
        ],
    }
    data.update(extra)
    return world_from_data(data, "placed.yaml")


@pytest.mark.parametrize("home_elsewhere", [False, True])
def test_a_placed_plan_is_valid_rfc7946_with_everything_where_it_belongs(home_elsewhere):
    world = placed_world()
    origin = Home.from_degrees(ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt_amsl"])
    home = Home.from_degrees(60.171, 24.941, 20.0) if home_elsewhere else origin
    waypoints = np.array([[5.0, 5.0, 10.0], [30.0, 80.0, 30.0], [110.0, 90.0, 12.0]])
    mission = build_mission(waypoints, MissionSettings(home=home, origin=origin))
    zone = Zone(inclusion=False, label="z", center=(100.0, 20.0), radius_m=4.0)
    mission = with_fence_and_rally(mission, world, waypoints, FenceSettings(zones=(zone,)))
    data = {"path": waypoints.tolist(), "smoothed_path": waypoints.tolist(),
            "waypoints": waypoints.tolist()}  # fmt: skip
    document = plan_geojson(data, mission, world)
    check_rfc7946(document)

    kinds = [f["properties"]["kind"] for f in document["features"]]
    assert kinds.count("waypoint") == 3 and kinds.count("path") == 3
    assert kinds.count("obstacle") == 4 and kinds.count("fence") == 3  # bounds, box, circle
    prism = next(f for f in document["features"] if f["properties"].get("shape") == "prism")
    assert len(prism["geometry"]["coordinates"]) == 2  # the shell and its courtyard
    # Longitude first, at the mission's own positions: the waypoints' points are the items'.
    points = [f for f in document["features"] if f["properties"]["kind"] == "waypoint"]
    items = [item for item in mission.items if item.command == 16]
    for point, item in zip(points, items):
        lon, lat = point["geometry"]["coordinates"]
        assert (round(lat * 1e7), round(lon * 1e7)) == (item.lat_e7, item.lon_e7)
        assert point["properties"]["altitude_m"] == pytest.approx(item.alt_m, abs=1e-3)
    # The box's corners back in the world's frame (about the origin, wherever home is).
    box = next(f for f in document["features"] if f["properties"].get("shape") == "box")
    ring = np.array(box["geometry"]["coordinates"][0])
    local = geodetic_to_enu(np.column_stack([ring[:, 1], ring[:, 0], np.zeros(len(ring))]), origin)
    assert {tuple(np.round(p, 4)) for p in local[:, :2]} == {(40, 0), (50, 0), (50, 60), (40, 60)}
    assert box["properties"]["z_max_m"] == 40 and box["properties"]["top_amsl_m"] == 52.0


def test_plan_and_export_write_the_same_valid_map(tmp_path):
    runner = CliRunner()
    world = ROOT / "envs" / "A.yaml"
    direct, saved, exported = tmp_path / "a.geojson", tmp_path / "a.json", tmp_path / "b.geojson"
    args = ["plan", str(world), "--first-solution", "--seed", "3"]
    assert runner.invoke(app, [*args, "--output", str(direct)]).exit_code == 0
    assert runner.invoke(app, [*args, "--output", str(saved)]).exit_code == 0
    outcome = runner.invoke(app, ["export", str(saved), "--output", str(exported)])
    assert outcome.exit_code == 0, outcome.output
    document = json.loads(direct.read_text())
    check_rfc7946(document)
    assert direct.read_text() == exported.read_text()
    shapes = [f["properties"].get("shape") for f in document["features"]]
    assert shapes.count(None) > 0 and len(shapes) > len(load_obstacles(world))


def load_obstacles(path):
    from uavplan.world import load_world

    return load_world(path).to_dict()["obstacles"]


def test_export_refuses_a_changed_world_and_a_geojson_to_read(tmp_path):
    runner = CliRunner()
    world = tmp_path / "w.yaml"
    world.write_text((ROOT / "envs" / "A.yaml").read_text())
    saved = tmp_path / "a.json"
    runner.invoke(app, ["plan", str(world), "--first-solution", "--output", str(saved)])
    world.write_text(world.read_text().replace("safety_margin: 0.0", "safety_margin: 0.01"))
    outcome = runner.invoke(app, ["export", str(saved), "--output", str(tmp_path / "b.geojson")])
    assert outcome.exit_code == 2 and "has changed since the plan" in outcome.output
    assert len(outcome.output.strip().splitlines()) == 1
    with pytest.raises(InputError, match="b.geojson: a .geojson file is a map, not a mission"):
        read_mission(tmp_path / "b.geojson")


def test_waypoints_carry_their_height_above_the_ground_only_over_terrain():
    # A ridge whose crest runs along x = 60 (a column of the 10 m grid): the ground there is
    # base + height whatever y, so a waypoint on the crest is its z less 3 + 20 above it.
    ridge = {"through": [60.0, 50.0], "angle_deg": 90.0, "height": 20.0, "width": 15.0}
    terrain = {"synthetic": {"cell": 10.0, "base": 3.0, "ridges": [ridge]}}
    waypoints = np.array([[5.0, 5.0, 10.0], [60.0, 37.0, 38.5], [110.0, 90.0, 12.0]])
    data = {"path": waypoints.tolist(), "waypoints": waypoints.tolist()}
    for world, expected in (
        (placed_world(obstacles=[]), None),
        (placed_world(obstacles=[], terrain=terrain, terrain_clearance=2.0), [7.0, 15.5, 9.0]),
    ):
        origin = Home.from_degrees(ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt_amsl"])
        mission = build_mission(waypoints, MissionSettings(home=origin, origin=origin))
        document = plan_geojson(data, mission, world)
        check_rfc7946(document)
        points = [
            f["properties"] for f in document["features"] if f["properties"]["kind"] == "waypoint"
        ]
        if expected is None:
            assert all("agl_m" not in p for p in points)
        else:
            # The foothills far off the crest are the base within the Gaussian's tail.
            assert [p["agl_m"] for p in points] == pytest.approx(expected, abs=1e-3)

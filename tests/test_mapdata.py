"""Buildings from a GeoJSON file (uavplan.mapdata): heights from the tags, the bounds, and every
bad map input as one line (exit 2) or one warning per feature where the rest is usable."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.errors import InputError
from uavplan.mapdata import BuildingsSpec, buildings_from_bytes
from uavplan.mission.geo import enu_to_geodetic
from uavplan.mission.items import Home

ORIGIN = Home.from_degrees(60.1699, 24.9384, 12.0)
LOW, HIGH = np.array([-200.0, -200.0, 0.0]), np.array([200.0, 200.0, 60.0])
SPEC = BuildingsSpec(file=None, level_height=3.0, default_height=10.0)  # type: ignore[arg-type]


def lonlat(points_xy) -> list[list[float]]:
    """Closed ring of local (x, y) metres as [lon, lat] about ORIGIN."""
    xy = np.asarray(points_xy, dtype=float)
    geo = enu_to_geodetic(np.column_stack([xy, np.zeros(len(xy))]), ORIGIN)
    ring = geo[:, [1, 0]].tolist()
    return ring + [ring[0]]


def square(x, y, side=10.0):
    return [[x, y], [x + side, y], [x + side, y + side], [x, y + side]]


def feature(rings, properties=None, ident=None, kind="Polygon"):
    data = {
        "type": "Feature",
        "properties": properties or {},
        "geometry": {"type": kind, "coordinates": rings},
    }
    if ident is not None:
        data["id"] = ident
    return data


def collection(*features):
    return {"type": "FeatureCollection", "features": list(features)}


def read(document, text=None):
    raw = text if text is not None else json.dumps(document).encode()
    return buildings_from_bytes(raw, "map.geojson", SPEC, ORIGIN, LOW, HIGH)


GOOD = feature([lonlat(square(0, 0))], {"height": 12}, "way/1")


def test_heights_from_height_levels_or_the_default_and_floors_honoured():
    buildings = read(collection(
        feature([lonlat(square(0, 0))], {"height": "12.5 m"}),
        feature([lonlat(square(20, 0))], {"building:levels": 4}),
        feature([lonlat(square(40, 0))], {}),
        feature([lonlat(square(60, 0))], {"height": 20, "min_height": 5}),
        feature([lonlat(square(80, 0))], {"building:levels": "6", "building:min_level": 2}),
        feature([lonlat(square(100, 0))], {"height": "7,5"}),
    ))  # fmt: skip
    assert [(f.z_min, f.z_max) for f in buildings.footprints] == [
        (0, 12.5), (0, 12), (0, 10), (5, 20), (6, 18), (0, 7.5)
    ]  # fmt: skip
    assert buildings.warnings == () and buildings.dropped == 0


def test_footprints_are_local_counter_clockwise_and_keep_their_holes():
    shell = square(0, 0, 30)[::-1]  # clockwise in the file
    hole = square(10, 10, 10)  # counter-clockwise in the file
    buildings = read(collection(feature([lonlat(shell), lonlat(hole)])))
    (footprint,) = buildings.footprints
    corners = {tuple(np.round(p, 6) + 0.0) for p in footprint.shell}
    assert corners == {(0.0, 0.0), (30.0, 0.0), (30.0, 30.0), (0.0, 30.0)}
    assert len(footprint.holes) == 1

    def area(ring):
        x, y = ring[:, 0], ring[:, 1]
        return np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) / 2

    assert area(footprint.shell) == pytest.approx(900, abs=1e-3)
    assert area(footprint.holes[0]) == pytest.approx(-100, abs=1e-3)
    obstacle = footprint.to_obstacle()["prism"]
    assert set(obstacle) == {"footprint", "holes", "z_min", "z_max"}


def test_a_multipolygon_is_one_prism_per_part_and_the_outside_is_dropped_and_counted():
    buildings = read(collection(
        feature([[lonlat(square(0, 0))], [lonlat(square(50, 50))]], kind="MultiPolygon"),
        feature([lonlat(square(500, 500))]),  # wholly outside
        feature([lonlat(square(195, 0))]),  # crosses the bounds: kept whole
    ))  # fmt: skip
    assert len(buildings.footprints) == 3 and buildings.dropped == 1
    assert buildings.footprints[2].shell[:, 0].max() == pytest.approx(205, abs=1e-6)


def test_the_digest_covers_the_file():
    a = read(collection(GOOD))
    b = read(collection(feature([lonlat(square(0, 0))], {"height": 12, "name": "x"}, "way/1")))
    assert a.sha256 != b.sha256 and len(a.sha256) == 64


# ----------------------------------------------------------------------------------------------
# Bad map inputs: a whole file that cannot be used is one line; a bad feature is one warning.

FILE_ERRORS = [
    (b"{not json", "map.geojson: not GeoJSON: not valid JSON"),
    (b"\xff\xfe\x00", "map.geojson: not GeoJSON: not UTF-8 text"),
    (json.dumps([1, 2]).encode(), "map.geojson: not GeoJSON: a GeoJSON object has a \"type\""),
    (json.dumps({"features": []}).encode(), "map.geojson: not GeoJSON"),
    (json.dumps(GOOD).encode(), "map.geojson: must be a GeoJSON FeatureCollection, got a Feature"),
    (json.dumps(collection()).encode(), "map.geojson: features: empty: the collection has no buildings"),
    (json.dumps({"type": "FeatureCollection"}).encode(), "map.geojson: features: missing or not a list"),
    (
        json.dumps(collection(feature([[[385000, 6672000], [385010, 6672000], [385010, 6672010], [385000, 6672000]]]))).encode(),
        "map.geojson: feature 0: coordinates (385000, 6.672e+06) are not longitude/latitude (projected metres?)",
    ),
    (
        json.dumps({**collection(GOOD), "crs": {"type": "name", "properties": {"name": "EPSG:3067"}}}).encode(),
        "map.geojson: crs: 'EPSG:3067': coordinates must be WGS84 longitude/latitude",
    ),
    (
        json.dumps(collection(feature([lonlat(square(0, 0))[:-1]]))).encode(),
        "map.geojson: no building footprint can be read (feature 0: ring 0: not closed",
    ),
    (
        # [lat, lon] instead of [lon, lat]: every building far away.
        json.dumps(collection(feature([[[p[1], p[0]] for p in lonlat(square(0, 0))]]))).encode(),
        "map.geojson: every building lies outside the bounds, the nearest over 100 km",
    ),
    (
        json.dumps(collection(feature([], kind="Point"))).encode(),
        "map.geojson: no building footprint can be read (1 feature of geometry Point",
    ),
]  # fmt: skip


@pytest.mark.parametrize(("raw", "message"), FILE_ERRORS)
def test_a_file_that_cannot_be_used_is_one_line(raw, message):
    with pytest.raises(InputError) as caught:
        read(None, raw)
    text = str(caught.value)
    assert text.startswith(message) and "\n" not in text


def bowtie():
    return lonlat([[0, 0], [10, 10], [10, 0], [0, 10]])


FEATURE_WARNINGS = [
    (feature([lonlat(square(0, 0))[:-1]], ident="open"), "feature 1 (id open): ring 0: not closed"),
    (feature([bowtie()], ident="bow"), "feature 1 (id bow): not a simple polygon (Self-intersection"),
    (feature([lonlat([[0, 0], [5, 0], [10, 0]])]), "feature 1: not a simple polygon (zero area)"),
    (feature([lonlat(square(0, 0))[:3]]), "feature 1: ring 0: a ring needs 4 or more positions"),
    (feature([[lonlat(square(0, 0))], []], kind="MultiPolygon"), "feature 1: part 1: polygon has no rings"),
    (feature([], kind="MultiPolygon"), "feature 1: MultiPolygon has no parts"),
    (feature([lonlat(square(0, 0, 5)), lonlat(square(50, 50, 2))]), "feature 1: not a simple polygon (Hole lies outside shell"),
    (feature([[["24.9", "60.1"], [24.91, 60.1], [24.91, 60.11], ["24.9", "60.1"]]]), "feature 1: ring 0: positions must be [longitude, latitude] numbers"),
    (feature([[[24.9], [24.91, 60.1], [24.91, 60.11], [24.9]]]), "feature 1: ring 0: positions must be [longitude, latitude] numbers"),
    ({"type": "Feature", "properties": {}}, None),  # no geometry: nothing to build, no warning
    ({"type": "Thing"}, "feature 1: not a GeoJSON Feature"),
    (feature([lonlat(square(0, 0))], {"height": 5, "min_height": 8}), "feature 1: height 5 m is not above its floor 8 m"),
    ({"type": "Feature", "properties": {}, "geometry": {"type": "Polygon"}}, "feature 1: Polygon coordinates missing"),
]  # fmt: skip


@pytest.mark.parametrize(("bad", "message"), FEATURE_WARNINGS)
def test_a_feature_that_cannot_be_read_is_one_warning_and_the_rest_is_kept(bad, message):
    buildings = read(collection(GOOD, bad, feature([lonlat(square(50, 0))], {"height": 9})))
    assert len(buildings.footprints) == 2
    if message is None:
        assert buildings.warnings == ()
        return
    (warning,) = buildings.warnings
    assert warning.startswith(f"map.geojson: {message}"), warning
    assert warning.endswith("; skipped")


@pytest.mark.parametrize(
    ("tags", "message", "height"),
    [
        ({"height": "tall"}, "height 'tall' is not a number of metres: ignored", 10.0),
        ({"height": "tall", "building:levels": 2}, "height 'tall' is not a number", 6.0),
        ({"height": -3}, "height -3 is not a non-negative number: ignored", 10.0),
        ({"building:levels": "many"}, "building:levels 'many' is not a number", 10.0),
        ({"height": True}, "height True is not a number of metres", 10.0),
    ],
)
def test_a_height_that_is_not_a_number_is_one_warning_and_the_fallback(tags, message, height):
    buildings = read(collection(feature([lonlat(square(0, 0))], tags, "h")))
    (warning,) = buildings.warnings
    assert warning == f"map.geojson: feature 0 (id h): {message}" or warning.startswith(
        f"map.geojson: feature 0 (id h): {message}"
    )
    assert buildings.footprints[0].z_max == height


def test_other_geometries_are_one_warning_for_all():
    point = feature([24.9, 60.1], kind="Point")
    buildings = read(collection(GOOD, point, point))
    assert buildings.warnings == (
        "map.geojson: 2 features of geometry Point (first: feature 1) are not footprints; skipped",
    )


# ----------------------------------------------------------------------------------------------
# Through the world file and the command line


def world_file(tmp_path, buildings, origin=True, geojson=None):
    if geojson is not None:
        (tmp_path / "map.geojson").write_text(json.dumps(geojson))
    data = {
        "bounds": {"min": [-200, -200, 0], "max": [200, 200, 60]},
        "start": [-150, -150, 5],
        "goal": [150, 150, 5],
        "buildings": buildings,
    }
    if origin:
        data["origin"] = {"lat": 60.1699, "lon": 24.9384, "alt_amsl": 12.0}
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("buildings", "origin", "message"),
    [
        ({"file": "map.geojson"}, False, "w.yaml: buildings: needs the world's origin"),
        ({"file": "none.geojson"}, True, "none.geojson: cannot read: no such file"),
        ({}, True, "w.yaml: buildings.file: missing"),
        ({"file": "map.geojson", "level_height": 0}, True, "w.yaml: buildings.level_height: must be > 0"),
        ({"file": "map.geojson", "floors": 3}, True, "w.yaml: buildings.floors: unknown key"),
        ("map.geojson", True, "w.yaml: buildings: must be a mapping"),
    ],
)  # fmt: skip
def test_bad_buildings_entries_exit_2_with_one_line(tmp_path, buildings, origin, message):
    path = world_file(tmp_path, buildings, origin, collection(GOOD))
    outcome = CliRunner().invoke(app, ["plan", str(path)])
    assert outcome.exit_code == 2
    lines = outcome.output.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in outcome.output


def test_a_bad_map_file_exits_2_with_one_line(tmp_path):
    path = world_file(tmp_path, {"file": "map.geojson"}, True, collection())
    outcome = CliRunner().invoke(app, ["plan", str(path)])
    assert outcome.exit_code == 2
    assert outcome.output.strip().endswith(
        "map.geojson: features: empty: the collection has no buildings"
    )

"""A geo-referenced world (``origin:``): the mission's home defaults to the origin, and a home
elsewhere re-expresses the world's points about it instead of assuming it is the origin."""

from __future__ import annotations

import numpy as np
import pytest

from uavplan.errors import InputError
from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.config import MissionConfig, mission_config_from_data
from uavplan.mission.fence import FenceSettings, build_fence
from uavplan.mission.geo import (
    enu_to_geodetic,
    geodetic_to_world,
    origin_home,
    world_to_geodetic,
)
from uavplan.mission.items import Home
from uavplan.world import world_from_data

ORIGIN = {"lat": 60.1699, "lon": 24.9384, "alt_amsl": 12.0}


def world_data(**extra):
    data = {
        "bounds": {"min": [0, 0, 0], "max": [100, 80, 40]},
        "start": [5, 5, 10],
        "goal": [90, 70, 12],
        "obstacles": [{"box": {"min": [40, 0, 0], "max": [50, 80, 40]}}],
    }
    data.update(extra)
    return data


def test_a_world_keeps_its_origin_and_its_digest_covers_it():
    plain = world_from_data(world_data(), "w.yaml")
    placed = world_from_data(world_data(origin=ORIGIN), "w.yaml")
    assert plain.origin is None
    assert (placed.origin.lat, placed.origin.lon, placed.origin.alt_amsl) == (
        60.1699,
        24.9384,
        12.0,
    )
    assert placed.to_dict()["origin"] == ORIGIN
    assert "origin" not in plain.to_dict()
    assert plain.digest != placed.digest
    again = world_from_data(placed.to_dict(), "again.yaml")
    assert again.digest == placed.digest


@pytest.mark.parametrize(
    ("origin", "message"),
    [
        ({"lat": 91, "lon": 0, "alt_amsl": 0}, "w.yaml: origin.lat: latitude 91.0 is outside"),
        ({"lat": 0, "lon": 0}, "w.yaml: origin.alt_amsl: missing"),
        ({"lat": 0, "lon": 0, "alt_amsl": 0, "h": 1}, "w.yaml: origin.h: unknown key"),
        ({"lat": "60", "lon": 0, "alt_amsl": 0}, "w.yaml: origin.lat: must be a number"),
        ([60, 24], "w.yaml: origin: must be a mapping"),
    ],
)
def test_a_bad_origin_is_one_line(origin, message):
    with pytest.raises(InputError, match=message):
        world_from_data(world_data(origin=origin), "w.yaml")


def random_points(rng, count=20):
    return np.column_stack([rng.uniform(-2000, 2000, (count, 2)), rng.uniform(0, 120, count)])


@pytest.mark.parametrize("seed", range(20))
def test_world_points_round_trip_and_keep_their_place_whatever_the_home(seed):
    rng = np.random.default_rng(seed)
    origin = Home.from_degrees(rng.uniform(-70, 70), rng.uniform(-179, 179), rng.uniform(-20, 900))
    home = Home.from_degrees(
        origin.lat + rng.uniform(-0.02, 0.02),
        origin.lon + rng.uniform(-0.02, 0.02),
        origin.alt_amsl_m + rng.uniform(-50, 50),
    )
    points = random_points(rng)
    about_home = world_to_geodetic(points, home, origin)
    about_origin = enu_to_geodetic(points, origin)
    # Latitude and longitude are the world's, wherever home is; altitudes are above home.
    np.testing.assert_allclose(about_home[:, :2], about_origin[:, :2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        about_home[:, 2], points[:, 2] + origin.alt_amsl_m - home.alt_amsl_m, atol=1e-9
    )
    np.testing.assert_allclose(geodetic_to_world(about_home, home, origin), points, atol=1e-6)
    # Without an origin the world is about home, as before.
    np.testing.assert_array_equal(
        world_to_geodetic(points, home, None), enu_to_geodetic(points, home)
    )


def test_the_home_defaults_to_the_origin_and_one_elsewhere_is_converted(tmp_path):
    world = world_from_data(world_data(origin=ORIGIN), "w.yaml")
    origin = origin_home(world.origin)
    source = tmp_path / "m.yaml"
    default = mission_config_from_data({}, source).over(origin)
    assert default.home == origin and default.origin == origin
    far = {"lat": 60.18, "lon": 24.95, "alt": 15.0}
    elsewhere = mission_config_from_data({"home": far}, source).over(origin)
    assert elsewhere.home == Home.from_degrees(60.18, 24.95, 15.0)

    waypoints = np.array([[5.0, 5.0, 10.0], [50.0, 60.0, 20.0], [90.0, 70.0, 12.0]])
    at_origin = build_mission(waypoints, default.mission_settings())
    at_far = build_mission(waypoints, elsewhere.mission_settings())
    for a, b in zip(at_origin.items, at_far.items):
        if a.has_position:
            assert (a.lat_e7, a.lon_e7) == (b.lat_e7, b.lon_e7)  # the same place on the map
    positioned = [item for item in at_far.items if item.command == 16]
    np.testing.assert_allclose([p.alt_m for p in positioned], waypoints[:, 2] + 12.0 - 15.0)
    assert at_far.home == elsewhere.home


def test_a_takeoff_below_home_is_refused_after_conversion(tmp_path):
    config = mission_config_from_data(
        {"home": {"lat": 60.1699, "lon": 24.9384, "alt": 40.0}}, tmp_path / "m.yaml"
    ).over(Home.from_degrees(60.1699, 24.9384, 12.0))
    with pytest.raises(InputError, match="takeoff altitude -18 m"):
        build_mission(np.array([[0, 0, 10.0], [5, 5, 10.0]]), config.mission_settings())


def test_degrees_in_a_mission_are_read_about_the_origin(tmp_path):
    origin = Home.from_degrees(60.1699, 24.9384, 12.0)
    corner = enu_to_geodetic(
        np.array([[20.0, 30.0, 0.0], [40.0, 30.0, 0.0], [40.0, 50.0, 0.0]]), origin
    )
    data = {
        "home": {"lat": 60.175, "lon": 24.94, "alt": 12.0},
        "fence": {"polygons": [{"latlon": corner[:, :2].tolist()}]},
        "rally": [[10, 10, 15]],
    }
    config = mission_config_from_data(data, tmp_path / "m.yaml").over(origin)
    np.testing.assert_allclose(
        config.fence.zones[0].vertices, [[20, 30], [40, 30], [40, 50]], atol=1e-6
    )
    rally = config.rally[0]
    expected = world_to_geodetic(np.array([10.0, 10.0, 15.0]), config.home, origin)
    assert rally.alt_m == pytest.approx(expected[2])


def test_the_fence_of_a_placed_world_is_at_its_place_and_the_ceiling_above_home():
    world = world_from_data(world_data(origin=ORIGIN), "w.yaml")
    origin = origin_home(world.origin)
    home = Home.from_degrees(60.171, 24.94, 20.0)
    path = np.array([[5.0, 5.0, 10.0], [20.0, 60.0, 20.0], [90.0, 70.0, 12.0]])
    fence = build_fence(world, path, home, FenceSettings(margin_m=0.0))
    assert fence.ceiling_m == pytest.approx(40.0 + 12.0 - 20.0)
    expected = world_to_geodetic(
        np.array([[0.0, 0, 0], [100, 0, 0], [100, 80, 0], [0, 80, 0]]), home, origin
    )
    got = np.array(fence.polygons[0].vertices) / 1e7
    np.testing.assert_allclose(got, expected[:, :2], atol=2e-7)


def test_a_world_without_origin_works_as_before(tmp_path):
    settings = MissionSettings()
    assert settings.origin is None
    config = mission_config_from_data({}, tmp_path / "m.yaml")
    assert config.over(None) is config
    assert config.origin is None and config.home == settings.home
    assert MissionConfig().over(Home.from_degrees(1, 2, 3)).home == Home.from_degrees(1, 2, 3)

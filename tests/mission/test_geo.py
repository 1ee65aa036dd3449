"""Local ENU <-> WGS84 about home (user-needs 12)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavplan.mission.geo import enu_to_geodetic, geodetic_to_enu
from uavplan.mission.items import DEFAULT_HOME, Home, degrees_to_e7

# WGS84, for an independent check of the scale.
A = 6378137.0
E2 = 6.69437999014e-3


def radii(home: Home) -> tuple[float, float]:
    """Meridian (north-south) and prime-vertical radii of curvature at home's height."""
    s = math.sin(math.radians(home.lat))
    w = math.sqrt(1 - E2 * s * s)
    return A * (1 - E2) / w**3 + home.alt_amsl_m, A / w + home.alt_amsl_m


def test_home_is_the_origin():
    lat, lon, alt = enu_to_geodetic(np.zeros(3), DEFAULT_HOME)
    assert (degrees_to_e7(lat), degrees_to_e7(lon)) == (DEFAULT_HOME.lat_e7, DEFAULT_HOME.lon_e7)
    assert alt == 0.0


def test_100_m_east_changes_only_the_longitude():
    lat, lon, alt = enu_to_geodetic(np.array([100.0, 0.0, 0.0]), DEFAULT_HOME)
    assert degrees_to_e7(lat) == DEFAULT_HOME.lat_e7
    _, prime_vertical = radii(DEFAULT_HOME)
    expected = math.degrees(100.0 / (prime_vertical * math.cos(math.radians(DEFAULT_HOME.lat))))
    assert lon - DEFAULT_HOME.lon == pytest.approx(expected, rel=1e-6)
    assert alt == 0.0


def test_100_m_north_changes_only_the_latitude():
    lat, lon, alt = enu_to_geodetic(np.array([0.0, 100.0, 0.0]), DEFAULT_HOME)
    assert degrees_to_e7(lon) == DEFAULT_HOME.lon_e7
    meridian, _ = radii(DEFAULT_HOME)
    assert lat - DEFAULT_HOME.lat == pytest.approx(math.degrees(100.0 / meridian), rel=1e-6)
    assert alt == 0.0


def test_z_is_the_altitude_above_home_and_moves_nothing_else():
    low = enu_to_geodetic(np.array([300.0, -200.0, 0.0]), DEFAULT_HOME)
    high = enu_to_geodetic(np.array([300.0, -200.0, 123.456]), DEFAULT_HOME)
    assert high[2] == 123.456
    np.testing.assert_array_equal(low[:2], high[:2])


@pytest.mark.parametrize("extent", [10.0, 1_000.0, 20_000.0])
def test_round_trip_enu_geodetic_enu(extent):
    rng = np.random.default_rng(7)
    home = Home.from_degrees(47.397742, 8.545594, 488.0)
    points = rng.uniform([-extent, -extent, -20], [extent, extent, 500], size=(500, 3))
    back = geodetic_to_enu(enu_to_geodetic(points, home), home)
    np.testing.assert_allclose(back, points, rtol=0, atol=1e-6)


def test_round_trip_is_exact_in_degrees_e7():
    rng = np.random.default_rng(8)
    home = DEFAULT_HOME
    points = rng.uniform([-3000, -3000, 0], [3000, 3000, 200], size=(500, 3))
    geodetic = enu_to_geodetic(points, home)
    again = enu_to_geodetic(geodetic_to_enu(geodetic, home), home)
    to_e7 = np.vectorize(degrees_to_e7)
    np.testing.assert_array_equal(to_e7(again[:, :2]), to_e7(geodetic[:, :2]))
    np.testing.assert_allclose(again[:, 2], geodetic[:, 2], atol=0.01)


def test_shapes_are_kept_and_bad_input_refused():
    assert enu_to_geodetic(np.zeros((4, 3)), DEFAULT_HOME).shape == (4, 3)
    assert geodetic_to_enu(
        np.array([DEFAULT_HOME.lat, DEFAULT_HOME.lon, 5.0]), DEFAULT_HOME
    ).shape == (3,)
    with pytest.raises(ValueError, match="shape"):
        enu_to_geodetic(np.zeros((4, 2)), DEFAULT_HOME)
    with pytest.raises(ValueError, match="finite"):
        enu_to_geodetic(np.array([0.0, math.nan, 0.0]), DEFAULT_HOME)
    with pytest.raises(ValueError, match="latitude"):
        geodetic_to_enu(np.array([91.0, 0.0, 0.0]), DEFAULT_HOME)

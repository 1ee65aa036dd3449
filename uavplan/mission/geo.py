"""Local ENU metres <-> WGS84, about the mission's home.

The world is local East-North-Up: x east, y north, z up, in metres, with the origin (0, 0, 0)
at the home position, or at the world's ``origin`` when it has one (see world_to_geodetic). The conversion is defined as:

- x, y are a horizontal position on the plane tangent to the WGS84 ellipsoid at home
  (pymap3d's ENU frame); latitude and longitude are those of the point (x, y, 0).
- z is the height above home, exactly: it is what MAV_FRAME_GLOBAL_RELATIVE_ALT carries.

Why z is not the ENU "up" of the point: the tangent plane rises away from the Earth's surface
by d²/2R (8 cm at 1 km, 7.8 m at 10 km). Obstacles stand on the ground and an autopilot's
relative altitude is measured above home, so a world's z reads as height above home ground;
carrying the tangent plane's rise into the mission would make altitudes drift with distance.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pymap3d

from uavplan.mission.items import Home

if TYPE_CHECKING:
    from uavplan.world import GeoOrigin

# Fixed-point steps of geodetic_to_enu; each shrinks the error by about d/R. Three make it the
# inverse of enu_to_geodetic to about 1e-8 m out to 100 km.
_INVERSE_STEPS = 3


def _as_points(points: np.ndarray, name: str) -> np.ndarray:
    array = np.asarray(points, dtype=float)
    if array.ndim not in (1, 2) or array.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return array


def enu_to_geodetic(points_enu: np.ndarray, home: Home) -> np.ndarray:
    """Local ENU points to WGS84.

    points_enu: (N, 3) or (3,) [x east, y north, z up] metres, origin at home.
    Returns the same shape: [latitude deg, longitude deg, altitude above home m] (= z).
    """
    points = _as_points(points_enu, "points_enu")
    flat = np.atleast_2d(points)
    lat, lon, _ = pymap3d.enu2geodetic(
        flat[:, 0], flat[:, 1], np.zeros(len(flat)), home.lat, home.lon, home.alt_amsl_m
    )
    result = np.column_stack([np.asarray(lat, float), np.asarray(lon, float), flat[:, 2]])
    return result.reshape(points.shape)


def geodetic_to_enu(points_geodetic: np.ndarray, home: Home) -> np.ndarray:
    """WGS84 points to local ENU: the inverse of :func:`enu_to_geodetic`.

    points_geodetic: (N, 3) or (3,) [latitude deg, longitude deg, altitude above home m].
    Returns the same shape: [x east, y north, z up] metres, origin at home.
    """
    points = _as_points(points_geodetic, "points_geodetic")
    flat = np.atleast_2d(points)
    lat, lon = flat[:, 0], flat[:, 1]
    if np.any(np.abs(lat) > 90.0) or np.any(np.abs(lon) > 180.0):
        raise ValueError("latitude must be in [-90, 90] and longitude in [-180, 180]")
    # Find the tangent-plane point (x, y, 0) above (lat, lon): start at home's height and
    # correct by the plane's height above the ellipsoid there.
    height = np.full(len(flat), home.alt_amsl_m)
    for _ in range(_INVERSE_STEPS):
        east, north, _ = pymap3d.geodetic2enu(lat, lon, height, home.lat, home.lon, home.alt_amsl_m)
        _, _, height = pymap3d.enu2geodetic(
            east, north, np.zeros(len(flat)), home.lat, home.lon, home.alt_amsl_m
        )
    east, north, _ = pymap3d.geodetic2enu(lat, lon, height, home.lat, home.lon, home.alt_amsl_m)
    result = np.column_stack([np.asarray(east, float), np.asarray(north, float), flat[:, 2]])
    return result.reshape(points.shape)


# ----------------------------------------------------------------------------------------------
# A geo-referenced world (one with an ``origin``): its frame is anchored at the origin, not at
# home. Its points are re-expressed about home, never assumed to be about it.


def origin_home(origin: GeoOrigin | None) -> Home | None:
    """A world's ``origin`` as a Home (the anchor of its frame), or None without one."""
    if origin is None:
        return None
    return Home.from_degrees(origin.lat, origin.lon, origin.alt_amsl)


def world_to_geodetic(points_world: np.ndarray, home: Home, origin: Home | None) -> np.ndarray:
    """World points to WGS84 about ``home``.

    points_world: (N, 3) or (3,) metres in the world's frame: about ``origin`` (z above the
    origin's altitude) when it has one, else about home. Returns the same shape: [latitude
    deg, longitude deg, altitude above home m].
    """
    if origin is None:
        return enu_to_geodetic(points_world, home)
    result = enu_to_geodetic(points_world, origin)
    result[..., 2] += origin.alt_amsl_m - home.alt_amsl_m
    return result


def geodetic_to_world(points_geodetic: np.ndarray, home: Home, origin: Home | None) -> np.ndarray:
    """The inverse of :func:`world_to_geodetic`: (N, 3) or (3,) [lat, lon, alt above home] to
    world metres (about ``origin`` when given, else about home)."""
    if origin is None:
        return geodetic_to_enu(points_geodetic, home)
    points = np.array(points_geodetic, dtype=float)
    points[..., 2] -= origin.alt_amsl_m - home.alt_amsl_m
    return geodetic_to_enu(points, origin)

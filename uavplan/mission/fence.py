"""Geofence and rally points: from the world and the mission file, checked against the path,
and as the items the fence and rally mission types carry.

The fence made from a world (:func:`world_zones`):

- one inclusion polygon, the world's horizontal bounds grown by ``margin_m`` (a few metres by
  default: a start on the boundary must not breach it with ordinary GPS error);
- one exclusion zone per obstacle that stands on the floor and reaches the ceiling (z_min at
  or below the floor, z_max at or above the ceiling): a capped cylinder becomes a circle, a
  box or a prism a polygon, at the obstacle's own footprint (a prism's outer ring: fence
  polygons have no holes). Nothing inside the world can fly over or
  under these, so the fence never contradicts the planned path; the path keeps the world's
  safety margin from them, which is the vehicle's room for error. Spheres and shorter
  obstacles are left to the path.

The ceiling (the world's top) is not a fence item: the fence protocol cannot carry it. It is
kept as ``GeoFence.ceiling_m``, the value of ArduPilot's FENCE_ALT_MAX or PX4's
GF_MAX_VER_DIST.

:func:`build_fence` checks every waypoint and every leg between them against every zone
(2-D, within :data:`FENCE_TOLERANCE_M`): a zone from the world that would exclude one is
dropped with a warning (it cannot happen for a collision-free path; the check makes sure), a
zone from the mission file that does is an InputError naming it.

Items (common.xml, as QGroundControl uploads them): a polygon is one
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION/_EXCLUSION (5001/5002) per vertex, param1 the
polygon's vertex count; a circle one MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION/_EXCLUSION
(5003/5004), param1 its radius; both in MAV_FRAME_GLOBAL, altitude 0. A rally point is a
MAV_CMD_NAV_RALLY_POINT (5100) in MAV_FRAME_GLOBAL_RELATIVE_ALT. A fence return point (5000)
is read past: a GeoFence does not hold one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from uavplan.errors import InputError
from uavplan.mission.geo import enu_to_geodetic, geodetic_to_enu, origin_home, world_to_geodetic
from uavplan.mission.items import (
    Command,
    FenceCircle,
    FencePolygon,
    Frame,
    GeoFence,
    Home,
    Mission,
    MissionItem,
    RallyPoint,
    degrees_to_e7,
    e7_to_degrees,
)
from uavplan.world import World

DEFAULT_FENCE_MARGIN_M = 3.0
FENCE_TOLERANCE_M = 0.01  # a path that grazes a zone's edge is inside it
ALTITUDE_PARAMETERS = {"ardupilot": "FENCE_ALT_MAX", "px4": "GF_MAX_VER_DIST"}

WarningSink = Callable[[str], None]


@dataclass(frozen=True, eq=False)
class Zone:
    """One fence zone in world metres (local ENU, origin at home).

    ``vertices``: (N, 2) [x east, y north] metres, N >= 3, for a polygon; None for a circle,
    which has ``center`` (x, y) and ``radius_m``. ``label`` says where it came from, for
    messages; ``from_world`` marks the zones made from the world (dropped, not refused, when
    the check finds one contradicting the path).
    """

    inclusion: bool
    label: str
    vertices: np.ndarray | None = None
    center: tuple[float, float] = (0.0, 0.0)
    radius_m: float = 0.0
    from_world: bool = False

    @property
    def is_circle(self) -> bool:
        return self.vertices is None


@dataclass(frozen=True)
class FenceSettings:
    """The mission file's ``fence:`` section: on/off, the margin around the world's bounds,
    and extra zones (already in world metres)."""

    enabled: bool = True
    margin_m: float = DEFAULT_FENCE_MARGIN_M
    zones: tuple[Zone, ...] = ()


# ------------------------------------------------------------------------- from the world


def world_zones(world: World, margin_m: float = DEFAULT_FENCE_MARGIN_M) -> list[Zone]:
    """The bounds as an inclusion polygon and the floor-to-ceiling obstacles as exclusions."""
    (x0, y0, floor), (x1, y1, ceiling) = world.bounds_min, world.bounds_max
    m = float(margin_m)
    zones = [
        Zone(
            inclusion=True,
            label=f"the world's bounds + {m:g} m",
            vertices=np.array(
                [[x0 - m, y0 - m], [x1 + m, y0 - m], [x1 + m, y1 + m], [x0 - m, y1 + m]]
            ),
            from_world=True,
        )
    ]
    c = world.cylinders
    for index in range(len(c.radii)):
        if c.z_min[index] <= floor and c.z_max[index] >= ceiling:
            zones.append(
                Zone(
                    inclusion=False,
                    label=f"cylinder {index}",
                    center=(float(c.centers[index][0]), float(c.centers[index][1])),
                    radius_m=float(c.radii[index]),
                    from_world=True,
                )
            )
    b = world.boxes
    for index in range(len(b.mins)):
        (bx0, by0, bz0), (bx1, by1, bz1) = b.mins[index], b.maxs[index]
        if bz0 <= floor and bz1 >= ceiling:
            zones.append(
                Zone(
                    inclusion=False,
                    label=f"box {index}",
                    vertices=np.array(
                        [[bx0, by0], [bx1, by0], [bx1, by1], [bx0, by1]], dtype=float
                    ),
                    from_world=True,
                )
            )
    p = world.prisms
    for index in range(len(p)):
        if p.z_min[index] <= floor and p.z_max[index] >= ceiling:
            # The shell alone: fence polygons have no holes, and a courtyard walled from floor
            # to ceiling cannot be reached from outside (a path inside one drops the zone).
            zones.append(
                Zone(
                    inclusion=False,
                    label=f"prism {index}",
                    vertices=np.array(p.shells[index], dtype=float),
                    from_world=True,
                )
            )
    return zones


# ------------------------------------------------------------------------- the check


def _distance_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    length2 = float(d @ d)
    t = 0.0 if length2 == 0 else min(1.0, max(0.0, float((p - a) @ d) / length2))
    return float(np.linalg.norm(p - (a + t * d)))


def _polygon_side(vertices: np.ndarray, p: np.ndarray) -> int:
    """+1 inside, -1 outside, 0 within the tolerance of the boundary (ray casting)."""
    edges = zip(vertices, np.roll(vertices, -1, axis=0))
    if min(_distance_to_segment(p, a, b) for a, b in edges) <= FENCE_TOLERANCE_M:
        return 0
    inside = False
    for (ax, ay), (bx, by) in zip(vertices, np.roll(vertices, -1, axis=0)):
        if (ay > p[1]) != (by > p[1]):
            x = ax + (p[1] - ay) * (bx - ax) / (by - ay)
            if x > p[0]:
                inside = not inside
    return 1 if inside else -1


def _crossings(vertices: np.ndarray, a: np.ndarray, b: np.ndarray) -> list[float]:
    """Parameters t in (0, 1) where segment a->b meets a polygon edge."""
    d = b - a
    found = []
    for p, q in zip(vertices, np.roll(vertices, -1, axis=0)):
        e = q - p
        denominator = d[0] * e[1] - d[1] * e[0]
        if denominator == 0:
            continue  # parallel: the pieces' midpoints decide
        w = p - a
        t = (w[0] * e[1] - w[1] * e[0]) / denominator
        s = (w[0] * d[1] - w[1] * d[0]) / denominator
        if 0 < t < 1 and -1e-12 <= s <= 1 + 1e-12:
            found.append(float(t))
    return found


def _breach(zone: Zone, a: np.ndarray, b: np.ndarray) -> bool:
    """True where the leg a->b (2-D; a == b for a single waypoint) leaves an inclusion zone
    or enters an exclusion zone by more than the tolerance."""
    if zone.is_circle:
        center = np.asarray(zone.center, dtype=float)
        if zone.inclusion:  # convex: the end points decide
            far = max(np.linalg.norm(a - center), np.linalg.norm(b - center))
            return bool(far > zone.radius_m + FENCE_TOLERANCE_M)
        return _distance_to_segment(center, a, b) < zone.radius_m - FENCE_TOLERANCE_M
    vertices = zone.vertices
    assert vertices is not None
    # Cut the leg where it meets an edge; each piece lies wholly on one side, so its
    # midpoint (and the end points) decide.
    cuts = sorted({0.0, 1.0, *_crossings(vertices, a, b)})
    probes = [a, b] + [a + (t0 + t1) / 2 * (b - a) for t0, t1 in zip(cuts, cuts[1:])]
    sides = [_polygon_side(vertices, p) for p in probes]
    return any(s < 0 for s in sides) if zone.inclusion else any(s > 0 for s in sides)


def first_breach(zone: Zone, waypoints_enu: np.ndarray) -> str | None:
    """A description of the first waypoint or leg ``zone`` excludes, or None.

    waypoints_enu: (N, 3) metres; only x, y matter (the fence is horizontal).
    """
    xy = np.asarray(waypoints_enu, dtype=float)[:, :2]
    for index, point in enumerate(xy):
        if _breach(zone, point, point):
            return f"waypoint {index} at ({point[0]:.2f}, {point[1]:.2f})"
    for index in range(len(xy) - 1):
        if _breach(zone, xy[index], xy[index + 1]):
            return f"the leg from waypoint {index} to {index + 1}"
    return None


# ------------------------------------------------------------------------- the fence


def _e7(point: np.ndarray) -> tuple[int, int]:
    return degrees_to_e7(float(point[0])), degrees_to_e7(float(point[1]))


def zone_to_geodetic(zone: Zone, home: Home) -> FencePolygon | FenceCircle:
    if zone.is_circle:
        center = enu_to_geodetic(np.array([*zone.center, 0.0]), home)
        return FenceCircle(_e7(center), float(zone.radius_m), zone.inclusion)
    assert zone.vertices is not None
    flat = np.column_stack([zone.vertices, np.zeros(len(zone.vertices))])
    geodetic = enu_to_geodetic(flat, home)
    return FencePolygon(tuple(_e7(p) for p in geodetic), zone.inclusion)


def build_fence(
    world: World,
    waypoints_enu: np.ndarray,
    home: Home,
    settings: FenceSettings,
    warn: WarningSink | None = None,
) -> GeoFence:
    """The fence for a path through ``world``: its zones and the mission file's, each checked
    against every waypoint and leg (see the module docstring). Empty when disabled."""
    if not settings.enabled:
        return GeoFence()
    # A geo-referenced world's zones are about its origin; the ceiling is above home.
    frame = origin_home(world.origin) or home
    polygons: list[FencePolygon] = []
    circles: list[FenceCircle] = []
    for zone in (*world_zones(world, settings.margin_m), *settings.zones):
        breach = first_breach(zone, waypoints_enu)
        if breach is not None:
            kind = "inclusion" if zone.inclusion else "exclusion"
            if not zone.from_world:
                raise InputError(f"fence: {zone.label} ({kind}) excludes {breach} of the path")
            if warn is not None:
                warn(f"fence: {zone.label} left out: it would exclude {breach}")
            continue
        shape = zone_to_geodetic(zone, frame)
        (circles if isinstance(shape, FenceCircle) else polygons).append(shape)
    ceiling = float(world.bounds_max[2]) + frame.alt_amsl_m - home.alt_amsl_m
    return GeoFence(tuple(polygons), tuple(circles), ceiling_m=ceiling)


def fence_local_outlines(fence: GeoFence, home: Home) -> list[tuple[bool, np.ndarray]]:
    """Each zone's outline in world metres, for plotting: (inclusion, (K, 2) x, y), closed."""
    outlines = []
    for polygon in fence.polygons:
        geodetic = np.array(
            [[e7_to_degrees(a), e7_to_degrees(b), 0.0] for a, b in polygon.vertices]
        )
        xy = geodetic_to_enu(geodetic, home)[:, :2]
        outlines.append((polygon.inclusion, np.vstack([xy, xy[:1]])))
    for circle in fence.circles:
        c = geodetic_to_enu(
            np.array([e7_to_degrees(circle.center[0]), e7_to_degrees(circle.center[1]), 0.0]), home
        )
        angle = np.linspace(0.0, 2 * math.pi, 73)
        xy = np.column_stack(
            [c[0] + circle.radius_m * np.cos(angle), c[1] + circle.radius_m * np.sin(angle)]
        )
        outlines.append((circle.inclusion, xy))
    return outlines


def rally_point(point_enu: Sequence[float], home: Home, origin: Home | None = None) -> RallyPoint:
    """A rally point at (x, y, z) world metres (about ``origin`` when given, else home)."""
    lat, lon, alt = world_to_geodetic(np.asarray(point_enu, dtype=float), home, origin)
    return RallyPoint(degrees_to_e7(float(lat)), degrees_to_e7(float(lon)), float(alt))


# ------------------------------------------------------------------------- items


def _vertex_command(inclusion: bool) -> int:
    return int(
        Command.NAV_FENCE_POLYGON_VERTEX_INCLUSION
        if inclusion
        else Command.NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    )


def _circle_command(inclusion: bool) -> int:
    return int(
        Command.NAV_FENCE_CIRCLE_INCLUSION if inclusion else Command.NAV_FENCE_CIRCLE_EXCLUSION
    )


def fence_items(fence: GeoFence) -> tuple[MissionItem, ...]:
    """The fence as the items of mission_type FENCE: polygons first, then circles."""
    items: list[MissionItem] = []
    for polygon in fence.polygons:
        count = float(len(polygon.vertices))
        for lat_e7, lon_e7 in polygon.vertices:
            items.append(
                MissionItem(
                    _vertex_command(polygon.inclusion),
                    int(Frame.GLOBAL),
                    (count, 0.0, 0.0, 0.0),
                    lat_e7,
                    lon_e7,
                    0.0,
                )
            )
    for circle in fence.circles:
        items.append(
            MissionItem(
                _circle_command(circle.inclusion),
                int(Frame.GLOBAL),
                (float(circle.radius_m), 0.0, 0.0, 0.0),
                circle.center[0],
                circle.center[1],
                0.0,
            )
        )
    return tuple(items)


_VERTEX_COMMANDS = {_vertex_command(True): True, _vertex_command(False): False}
_CIRCLE_COMMANDS = {_circle_command(True): True, _circle_command(False): False}


def fence_from_items(items: Sequence[MissionItem], source: str = "fence") -> GeoFence:
    """The inverse of :func:`fence_items`; polygons are runs of vertices of one kind whose
    param1 is the run's length. Raises InputError on a malformed run or an unknown command."""
    polygons: list[FencePolygon] = []
    circles: list[FenceCircle] = []
    index = 0
    while index < len(items):
        item = items[index]
        command = int(item.command)
        if command in _VERTEX_COMMANDS:
            count = item.params[0]
            if not (math.isfinite(count) and float(count).is_integer() and count >= 3):
                raise InputError(
                    f"{source}: item {index}: a polygon needs param1 = its vertex "
                    f"count (3 or more), not {count}"
                )
            run = items[index : index + int(count)]
            if len(run) < count or any(
                int(v.command) != command or v.params[0] != count for v in run
            ):
                raise InputError(
                    f"{source}: item {index}: the polygon of {int(count)} vertices "
                    "is not followed by that many of its kind"
                )
            polygons.append(
                FencePolygon(tuple((v.lat_e7, v.lon_e7) for v in run), _VERTEX_COMMANDS[command])
            )
            index += int(count)
            continue
        if command in _CIRCLE_COMMANDS:
            radius = item.params[0]
            if not (math.isfinite(radius) and radius > 0):
                raise InputError(
                    f"{source}: item {index}: a circle needs a positive radius "
                    f"(param1), not {radius}"
                )
            circles.append(
                FenceCircle((item.lat_e7, item.lon_e7), float(radius), _CIRCLE_COMMANDS[command])
            )
        elif command != Command.NAV_FENCE_RETURN_POINT:
            raise InputError(f"{source}: item {index}: command {command} is not a fence item")
        index += 1
    return GeoFence(tuple(polygons), tuple(circles))


def rally_items(points: Sequence[RallyPoint]) -> tuple[MissionItem, ...]:
    """Rally points as the items of mission_type RALLY."""
    return tuple(
        MissionItem(
            int(Command.NAV_RALLY_POINT),
            int(Frame.GLOBAL_RELATIVE_ALT),
            (0.0, 0.0, 0.0, 0.0),
            p.lat_e7,
            p.lon_e7,
            float(p.alt_m),
        )
        for p in points
    )


def rally_from_items(items: Sequence[MissionItem], source: str = "rally") -> tuple[RallyPoint, ...]:
    """The inverse of :func:`rally_items`; InputError on any other command."""
    points = []
    for index, item in enumerate(items):
        if int(item.command) != Command.NAV_RALLY_POINT:
            raise InputError(f"{source}: item {index}: command {item.command} is not a rally point")
        points.append(RallyPoint(item.lat_e7, item.lon_e7, float(item.alt_m)))
    return tuple(points)


def with_fence_and_rally(
    mission: Mission,
    world: World,
    waypoints_enu: np.ndarray,
    settings: FenceSettings,
    rally: Sequence[RallyPoint] = (),
    warn: WarningSink | None = None,
) -> Mission:
    """``mission`` with the fence for its path (:func:`build_fence`) and ``rally`` points."""
    fence = build_fence(world, waypoints_enu, mission.home, settings, warn)
    return replace(mission, fence=fence, rally=tuple(rally))


def fence_summary(fence: GeoFence) -> str | None:
    """One line on the fence and the ceiling parameter to set, or None without a fence."""
    if fence.empty:
        return None
    inclusion = sum(p.inclusion for p in fence.polygons) + sum(c.inclusion for c in fence.circles)
    exclusion = len(fence.polygons) + len(fence.circles) - inclusion
    line = f"{inclusion} inclusion, {exclusion} exclusion zone{'s' if exclusion != 1 else ''}"
    if fence.ceiling_m is not None:
        line += (
            f"; ceiling {fence.ceiling_m:g} m above home is a parameter, not a fence item: "
            f"set ArduPilot {ALTITUDE_PARAMETERS['ardupilot']}={fence.ceiling_m:g} "
            f"or PX4 {ALTITUDE_PARAMETERS['px4']}={fence.ceiling_m:g}"
        )
    return line

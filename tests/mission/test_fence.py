"""The geofence from the world and the mission file: its zones, the check against the path,
its items, and the property that matters: it never excludes a collision-free path."""

from __future__ import annotations

import numpy as np
import pytest

from uavplan.errors import InputError
from uavplan.geometry import path_free
from uavplan.mission.fence import (
    FenceSettings,
    Zone,
    build_fence,
    fence_from_items,
    fence_items,
    fence_local_outlines,
    first_breach,
    rally_from_items,
    rally_items,
    world_zones,
)
from uavplan.mission.items import (
    Command,
    FenceCircle,
    FencePolygon,
    Frame,
    GeoFence,
    Home,
    MissionItem,
    RallyPoint,
)
from uavplan.world import world_from_data

HOME = Home.from_degrees(-35.363261, 149.165230, 584.0)


def pillar_world(margin: float = 0.3) -> object:
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [20, 20, 10]},
            "start": [1, 1, 2],
            "goal": [19, 19, 5],
            "safety_margin": margin,
            "obstacles": [
                {"cylinder": {"center": [6, 6], "radius": 1.5, "z_min": 0, "z_max": 10}},
                {"cylinder": {"center": [14, 6], "radius": 1.0, "z_min": 0, "z_max": 6}},  # short
                {"box": {"min": [10, 12, 0], "max": [13, 15, 12]}},  # through the ceiling
                {"box": {"min": [3, 14, 1], "max": [5, 16, 10]}},  # floats: can be flown under
                {"sphere": {"center": [15, 15, 5], "radius": 2}},
            ],
        }
    )


def test_world_zones_are_the_bounds_and_the_floor_to_ceiling_obstacles():
    zones = world_zones(pillar_world(), margin_m=3.0)
    inclusion, circle, box = zones
    assert inclusion.inclusion and inclusion.from_world
    np.testing.assert_allclose(inclusion.vertices, [[-3, -3], [23, -3], [23, 23], [-3, 23]])
    assert circle.is_circle and not circle.inclusion
    assert circle.center == (6.0, 6.0) and circle.radius_m == 1.5  # its own footprint
    assert not box.inclusion
    np.testing.assert_allclose(box.vertices, [[10, 12], [13, 12], [13, 15], [10, 15]])


def test_prisms_reaching_the_ceiling_are_exclusion_polygons_at_their_footprint():
    l_shape = [[2, 2], [8, 2], [8, 4], [4, 4], [4, 8], [2, 8]]
    courtyard = [[10, 10], [18, 10], [18, 18], [10, 18]]
    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [20, 20, 10]},
            "start": [1, 1, 2],
            "goal": [19, 1, 5],
            "obstacles": [
                {"prism": {"footprint": l_shape, "z_min": 0, "z_max": 10}},
                {"prism": {"footprint": l_shape, "z_min": 0, "z_max": 9}},  # flown over
                {"prism": {"footprint": l_shape, "z_min": 1, "z_max": 12}},  # flown under
                {
                    "prism": {
                        "footprint": courtyard,
                        "holes": [[[12, 12], [16, 12], [16, 16], [12, 16]]],
                        "z_min": -1,
                        "z_max": 15,
                    }
                },
            ],
        }
    )
    _, tall, yard = world_zones(world, margin_m=3.0)
    assert not tall.inclusion and tall.label == "prism 0" and tall.from_world
    np.testing.assert_array_equal(tall.vertices, l_shape)
    assert yard.label == "prism 3"
    np.testing.assert_array_equal(yard.vertices, courtyard)
    path = np.array([[1, 1, 2], [1, 9, 2], [9, 9, 2], [19, 1, 5]])
    assert path_free(world, path)
    fence = build_fence(world, path, HOME, FenceSettings(margin_m=3.0))
    assert len(fence.polygons) == 3


def circle(center, radius, inclusion=False):
    return Zone(inclusion=inclusion, label="c", center=center, radius_m=radius)


def polygon(vertices, inclusion=False):
    return Zone(inclusion=inclusion, label="p", vertices=np.array(vertices, dtype=float))


SQUARE = [[0, 0], [2, 0], [2, 2], [0, 2]]


@pytest.mark.parametrize(
    "zone, path, excluded",
    [
        (circle((0, 0), 1), [[-2, 0.5, 1], [2, 0.5, 1]], True),  # a leg through it
        (circle((0, 0), 1), [[-2, 1.0, 1], [2, 1.0, 1]], False),  # tangent: allowed
        (circle((0, 0), 1), [[0.5, 0, 1]], True),  # a waypoint in it
        (circle((0, 0), 5, inclusion=True), [[-3, 0, 1], [3, 3, 1]], False),
        (circle((0, 0), 5, inclusion=True), [[-3, 0, 1], [3, 4.5, 1]], True),
        (polygon(SQUARE), [[-1, 1, 0], [3, 1, 0]], True),  # straight through
        (polygon(SQUARE), [[-1, 1.5, 0], [1.5, -1, 0]], True),  # cuts a corner, ends outside
        (polygon(SQUARE), [[0, 0, 0], [2, 2, 0]], True),  # corner to corner: the diagonal
        (polygon(SQUARE), [[-1, 0, 0], [3, 0, 0]], False),  # along an edge: allowed
        (polygon(SQUARE), [[-1, 3, 0], [3, 3, 0]], False),
        # An L-shaped inclusion: a leg across the notch leaves it though both ends are in.
        (
            polygon([[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]], inclusion=True),
            [[3, 0.5, 0], [0.5, 3, 0]],
            True,
        ),
        (
            polygon([[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]], inclusion=True),
            [[3, 0.5, 0], [0.5, 0.5, 0], [0.5, 3, 0]],
            False,
        ),
    ],
)
def test_the_check_finds_every_waypoint_and_leg_a_zone_excludes(zone, path, excluded):
    assert (first_breach(zone, np.array(path, dtype=float)) is not None) is excluded


def random_pillar_world(rng: np.random.Generator, margin: float):
    obstacles = []
    for _ in range(int(rng.integers(2, 7))):
        x, y = rng.uniform(3, 17, size=2)
        if rng.random() < 0.5:
            r = float(rng.uniform(0.5, 2.0))
            obstacles.append(
                {
                    "cylinder": {
                        "center": [x, y],
                        "radius": r,
                        "z_min": 0,
                        "z_max": float(rng.choice([10, 12, 5])),
                    }
                }
            )
        else:
            w, h = rng.uniform(0.5, 3.0, size=2)
            obstacles.append(
                {"box": {"min": [x, y, 0], "max": [x + w, y + h, float(rng.choice([10, 14, 4]))]}}
            )
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [20, 20, 10]},
            "start": [0, 0, 1],
            "goal": [20, 20, 9],
            "safety_margin": margin,
            "obstacles": obstacles,
        }
    )


def random_free_path(rng: np.random.Generator, world) -> np.ndarray | None:
    """A random polyline that keeps the world's margin (the geometry module's exact check)."""
    for _ in range(200):
        count = int(rng.integers(2, 8))
        inner = rng.uniform(world.bounds_min, world.bounds_max, size=(count, 3))
        # Some waypoints on the bounds, as a start or goal can be.
        inner[rng.random(count) < 0.3, 0] = world.bounds_min[0]
        path = np.vstack([world.start, inner, world.goal])
        if path_free(world, path):
            return path
    return None


@pytest.mark.parametrize("margin", [0.0, 0.5])
def test_the_generated_fence_never_excludes_a_collision_free_path(margin):
    rng = np.random.default_rng(12)
    checked = 0
    for _ in range(150):
        world = random_pillar_world(rng, margin)
        path = random_free_path(rng, world)
        if path is None:
            continue
        warnings: list[str] = []
        fence = build_fence(world, path, HOME, FenceSettings(margin_m=3.0), warnings.append)
        assert warnings == []  # no zone from the world had to be left out
        expected = len(world_zones(world, 3.0))
        assert len(fence.polygons) + len(fence.circles) == expected
        for zone in world_zones(world, 3.0):
            assert first_breach(zone, path) is None
        checked += 1
    assert checked > 50


def test_a_zone_from_the_world_that_contradicts_the_path_is_left_out_with_a_warning():
    world = pillar_world()
    path = np.array([[1, 1, 2], [6, 6, 2], [6, 19, 5], [19, 19, 5]])  # through the pillar
    warnings: list[str] = []
    fence = build_fence(world, path, HOME, FenceSettings(), warnings.append)
    assert warnings == ["fence: cylinder 0 left out: it would exclude waypoint 1 at (6.00, 6.00)"]
    assert len(fence.circles) == 0 and len(fence.polygons) == 2  # bounds + the tall box


def test_a_zone_from_the_mission_file_that_excludes_the_path_is_an_input_error():
    world = pillar_world()
    path = np.array([[1, 1, 2], [1, 19, 2], [19, 19, 5]])
    zone = Zone(inclusion=False, label="fence.circles[0]", center=(1.0, 10.0), radius_m=2.0)
    with pytest.raises(
        InputError,
        match=r"fence\.circles\[0\] \(exclusion\) excludes the leg "
        r"from waypoint 0 to 1",
    ):
        build_fence(world, path, HOME, FenceSettings(zones=(zone,)))


def test_a_disabled_fence_is_empty():
    fence = build_fence(pillar_world(), np.zeros((1, 3)), HOME, FenceSettings(enabled=False))
    assert fence.empty and fence.ceiling_m is None


def test_fence_geodetic_outlines_come_back_to_world_metres():
    world = pillar_world()
    fence = build_fence(world, np.array([[1, 1, 2], [19, 1, 2]]), HOME, FenceSettings())
    assert fence.ceiling_m == 10.0
    outlines = fence_local_outlines(fence, HOME)
    inclusion = outlines[0][1]
    # 1e-7 degree is about 1 cm: the outline survives the trip to degrees within that.
    np.testing.assert_allclose(inclusion[:4], [[-3, -3], [23, -3], [23, 23], [-3, 23]], atol=0.02)
    (_, ring) = outlines[-1]
    np.testing.assert_allclose(np.linalg.norm(ring - [6, 6], axis=1), 1.5, atol=0.02)


FENCE = GeoFence(
    polygons=(
        FencePolygon(((1, 2), (3, 4), (5, 6)), inclusion=True),
        FencePolygon(((7, 8), (9, 10), (11, 12), (13, 14)), inclusion=False),
    ),
    circles=(FenceCircle((15, 16), 2.5, inclusion=False), FenceCircle((17, 18), 100.0)),
)


def test_fence_items_follow_common_xml_and_round_trip():
    items = fence_items(FENCE)
    assert [int(i.command) for i in items] == [5001] * 3 + [5002] * 4 + [5004, 5003]
    assert [i.params[0] for i in items] == [3.0] * 3 + [4.0] * 4 + [2.5, 100.0]
    assert all(i.frame == Frame.GLOBAL for i in items)
    assert fence_from_items(items) == FENCE
    # A return point is read past.
    return_point = MissionItem(int(Command.NAV_FENCE_RETURN_POINT), int(Frame.GLOBAL))
    assert fence_from_items((return_point, *items)) == FENCE


@pytest.mark.parametrize(
    "items, problem",
    [
        ((MissionItem(5001, 0, (3.0, 0, 0, 0)),) * 2, "not followed by that many"),
        ((MissionItem(5001, 0, (2.0, 0, 0, 0)),) * 2, "3 or more"),
        ((MissionItem(5003, 0, (0.0, 0, 0, 0)),), "positive radius"),
        ((MissionItem(16, 3),), "not a fence item"),
    ],
)
def test_malformed_fence_items_are_input_errors(items, problem):
    with pytest.raises(InputError, match=problem):
        fence_from_items(items, "vehicle fence")


def test_rally_items_round_trip():
    points = (RallyPoint(1, 2, 10.0), RallyPoint(-3, -4, 20.5))
    items = rally_items(points)
    assert all(int(i.command) == 5100 and i.frame == Frame.GLOBAL_RELATIVE_ALT for i in items)
    assert rally_from_items(items) == points
    with pytest.raises(InputError, match="not a rally point"):
        rally_from_items((MissionItem(16, 3),))

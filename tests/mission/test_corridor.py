"""The corner model and the certified swept corridor (issue 25): bounds per autopilot, the
certification against an independent dense check, repairs and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from corridor_support import dense_triangle_points
from support import random_world

from uavplan.geometry import clearance
from uavplan.mission.cornering import PLANE, AutopilotSettings, corner_regions, turn_radius
from uavplan.mission.corridor import (
    HOLD_S,
    TANGENCY_PER_SCALE,
    certify_corridor,
    triangle_clearance,
    triangles_free,
)
from uavplan.world import world_from_data

# An L-shaped path around the corner at (5, 5): the inside of the turn is toward (0, 10).
L_PATH = np.array([[1.0, 5.0, 2.0], [3.0, 5.0, 2.0], [5.0, 5.0, 2.0], [5.0, 7.0, 2.0], [5, 9, 2]])


def sphere_world(center, radius: float, margin: float = 0.0):
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 5]},
            "start": [1, 5, 2],
            "goal": [5, 9, 2],
            "safety_margin": margin,
            "obstacles": [{"sphere": {"center": list(center), "radius": radius}}],
        }
    )


def regions(firmware: str, settings: AutopilotSettings, param2=0.5, hold=None, speed=5.0):
    n = len(L_PATH)
    return corner_regions(
        L_PATH, firmware, settings, np.full(n, param2), np.zeros(n) if hold is None else hold, speed
    )


def test_defaults_are_the_firmware_defaults():
    settings = AutopilotSettings()
    assert (settings.WPNAV_SPEED, settings.WPNAV_ACCEL, settings.WPNAV_RADIUS) == (10, 2.5, 2)
    assert settings.corner_accel == 5.0  # WPNAV_ACCEL_C 0: twice WPNAV_ACCEL
    assert (settings.MPC_XY_CRUISE, settings.MPC_ACC_HOR, settings.NAV_ACC_RAD) == (5, 3, 10)
    assert AutopilotSettings(WPNAV_ACCEL_C=1.5).corner_accel == 1.5
    assert settings.acceptance(np.array([0.0, 0.7])).tolist() == [10.0, 0.7]
    assert turn_radius(10.0, 45.0) == pytest.approx(100.0 / 9.80665)


def test_ardupilot_cuts_at_most_half_of_each_leg_and_not_at_a_hold():
    cut = regions("ardupilot", AutopilotSettings())
    assert cut.index.tolist() == [1, 2, 3]
    np.testing.assert_allclose(cut.entry[1], [4.0, 5.0, 2.0])
    np.testing.assert_allclose(cut.exit[1], [5.0, 6.0, 2.0])
    held = regions("ardupilot", AutopilotSettings(), hold=np.array([0, 0, HOLD_S, 0, 0]))
    np.testing.assert_allclose(held.entry[1], L_PATH[2])
    np.testing.assert_allclose(held.exit[1], L_PATH[2])


def test_px4_cuts_at_its_acceptance_radius_and_beyond_half_a_leg_is_not_modelled():
    cut = regions("px4", AutopilotSettings(), param2=0.5)
    np.testing.assert_allclose(cut.entry[1], [4.5, 5.0, 2.0])
    np.testing.assert_allclose(cut.exit[1], [5.0, 5.5, 2.0])
    assert cut.modelled.all()
    default = regions("px4", AutopilotSettings(), param2=0.0)  # NAV_ACC_RAD 10 m
    assert not default.modelled.any()


def test_a_plane_turns_on_its_radius():
    settings = AutopilotSettings(vehicle=PLANE, bank_deg=45.0)
    cut = regions("ardupilot", settings, speed=2.0)
    reach = turn_radius(2.0, 45.0) * math.tan(math.radians(90) / 2)
    np.testing.assert_allclose(np.linalg.norm(cut.entry[1] - cut.corner[1]), reach)
    assert cut.modelled[1]
    assert not regions("ardupilot", settings, speed=5.0).modelled[1]  # 2.5 m > half a leg


@pytest.mark.parametrize("seed", range(6))
def test_certification_agrees_with_a_dense_check(seed):
    rng = np.random.default_rng(7000 + seed)
    world = random_world(rng, margin=float(rng.uniform(0.0, 0.3)), count=10)
    triangles = rng.uniform([0, 0, 0], [10, 10, 10], size=(40, 1, 3)) + rng.normal(
        0.0, 0.8, size=(40, 3, 3)
    )
    lower, best = triangle_clearance(world, triangles)
    free = triangles_free(world, lower)
    tangency = TANGENCY_PER_SCALE * world.scale
    for triangle, low, found, ok in zip(triangles, lower, best, free, strict=True):
        dense = clearance(world, dense_triangle_points(triangle, 40)).min()
        assert low <= dense + 1e-12  # a lower bound, never above a point of the triangle
        assert low <= found
        if ok:
            assert dense >= -tangency
        if dense < -tangency:
            assert not ok
    assert free.any() and (~free).any()  # both answers were exercised


def _l_prism(rng: np.random.Generator) -> dict:
    """A random L-shaped (non-convex) prism in the 10 m world."""
    x, y = rng.uniform(2, 6, 2)
    w, h = rng.uniform(1.0, 3.0, 2)
    a, b = rng.uniform(0.3, 0.7, 2)
    z_min = float(rng.uniform(0, 4))
    ring = [
        [x, y],
        [x + w, y],
        [x + w, y + b * h],
        [x + a * w, y + b * h],
        [x + a * w, y + h],
        [x, y + h],
    ]
    return {"prism": {"footprint": ring, "z_min": z_min, "z_max": z_min + rng.uniform(1, 5)}}


@pytest.mark.parametrize("seed", range(4))
def test_certification_agrees_with_a_dense_check_near_non_convex_prisms(seed):
    # A tangent plane of a non-convex prism's distance is no lower bound: the check must not
    # rely on one (the corner inside an L is where it would be optimistic).
    rng = np.random.default_rng(7100 + seed)
    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0.2, 0.2, 9.8],
            "goal": [9.8, 9.8, 9.8],
            "safety_margin": float(rng.uniform(0.0, 0.3)),
            "obstacles": [_l_prism(rng) for _ in range(4)],
        }
    )
    triangles = rng.uniform([1, 1, 0], [9, 9, 9], size=(40, 1, 3)) + rng.normal(
        0.0, 0.8, size=(40, 3, 3)
    )
    lower, _ = triangle_clearance(world, triangles)
    free = triangles_free(world, lower)
    tangency = TANGENCY_PER_SCALE * world.scale
    for triangle, low, ok in zip(triangles, lower, free, strict=True):
        dense = clearance(world, dense_triangle_points(triangle, 40)).min()
        assert low <= dense + 1e-12
        if dense < -tangency:
            assert not ok
    assert free.any() and (~free).any()


def test_a_corner_whose_legs_graze_an_obstacle_outside_the_turn_is_certified():
    # The sphere touches both legs from outside the turn (below y = 5 and right of x = 5).
    world = sphere_world([5.0 + 1.0, 5.0 - 1.0, 2.0], 1.0)
    corridor = certify_corridor(world, L_PATH, "ardupilot", AutopilotSettings(), 0.5, 5.0)
    assert corridor.broken == 0 and corridor.safe and not corridor.repairs


def test_ardupilot_holds_where_the_cut_breaks_the_margin():
    world = sphere_world([4.6, 5.4, 2.0], 0.2, margin=0.1)  # inside the turn, off the legs
    corridor = certify_corridor(world, L_PATH, "ardupilot", AutopilotSettings(), 0.5, 5.0)
    assert corridor.broken == 1 and corridor.safe
    assert corridor.hold_s.tolist() == [0, 0, HOLD_S, 0, 0]
    assert "waypoint 2" in corridor.repairs[0] and "hold" in corridor.repairs[0]
    assert corridor.clearance_m[2] >= -TANGENCY_PER_SCALE * world.scale


def test_px4_shrinks_the_acceptance_radius_where_the_turn_breaks_the_margin():
    world = sphere_world([4.6, 5.4, 2.0], 0.2, margin=0.1)
    corridor = certify_corridor(world, L_PATH, "px4", AutopilotSettings(), 0.0, 5.0)
    assert corridor.safe and corridor.broken == 3  # NAV_ACC_RAD 10 m: no corner modelled
    assert corridor.acceptance_m[2] < 0.5 and (corridor.hold_s == 0).all()
    assert any("waypoint 2" in line and "param2" in line for line in corridor.repairs)


def test_a_plane_that_cannot_turn_in_time_is_refused():
    world = sphere_world([4.6, 5.4, 2.0], 0.2, margin=0.1)
    settings = AutopilotSettings(vehicle=PLANE)
    corridor = certify_corridor(world, L_PATH, "px4", settings, 0.5, 5.0)
    assert (
        not corridor.safe and len(corridor.refusals) == 1 and "waypoint 2" in corridor.refusals[0]
    )
    data = corridor.to_dict()
    assert data["safe"] is False and len(data["clearance_m"]) == len(L_PATH)
    assert [c["waypoint"] for c in data["corners"]] == [1, 2, 3]

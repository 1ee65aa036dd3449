"""The flight model (issue 25): random missions in random worlds flown as ArduPilot, PX4 and
a plane would fly them stay inside their certified corridor and keep the margin."""

from __future__ import annotations

import numpy as np
import pytest
from corridor_support import point_segment_distance, point_triangle_distance

from uavplan.emulator.flight import LegProfile, fly, fly_mission
from uavplan.geometry import clearance
from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.cornering import PLANE, AutopilotSettings
from uavplan.mission.corridor import TANGENCY_PER_SCALE, certify_corridor
from uavplan.run import RunSettings, plan_mission
from uavplan.settings import RunChoices
from uavplan.worldgen import generate_world

SPEED = 5.0
VARIANTS = [
    ("ardupilot", AutopilotSettings()),
    ("px4", AutopilotSettings()),
    ("px4", AutopilotSettings(vehicle=PLANE, bank_deg=60.0)),
]


def corridor_distance(points, waypoints, regions) -> np.ndarray:
    """(P,) distance of each point to the legs and corner triangles."""
    legs = point_segment_distance(points, waypoints[:-1], waypoints[1:]).min(axis=1)
    if not len(regions.index):
        return legs
    return np.minimum(legs, point_triangle_distance(points, regions.triangles).min(axis=1))


@pytest.fixture(scope="module")
def missions():
    """(world, waypoints) of planned missions in generated worlds of three kinds."""
    planned = []
    for kind, seed in [(k, s) for k in ("paper", "passage", "clutter") for s in range(3)] + [
        ("city", 3)
    ]:
        world = generate_world(kind, 25_000 + seed).world
        settings = RunSettings.resolve(
            overrides=RunChoices(seed=seed, iterations=600, first_solution=True)
        )
        run = plan_mission(world, settings)
        if run.solved:
            planned.append((world, run.stages.waypoints))
    assert len(planned) >= 8
    return planned


@pytest.mark.parametrize("firmware, autopilot", VARIANTS, ids=["ardupilot", "px4", "plane"])
def test_flown_tracks_stay_inside_the_certified_corridor(missions, firmware, autopilot):
    flown = cut = 0
    for world, waypoints in missions:
        corridor = certify_corridor(world, waypoints, firmware, autopilot, 0.5, SPEED)
        if not corridor.safe:
            continue  # refused: never flown
        track = fly(
            waypoints, firmware, autopilot, corridor.hold_s, corridor.acceptance_m, SPEED
        ).positions
        tangency = TANGENCY_PER_SCALE * world.scale
        assert corridor_distance(track, waypoints, corridor.regions).max() <= tangency
        assert clearance(world, track).min() >= -tangency
        legs = point_segment_distance(track, waypoints[:-1], waypoints[1:]).min(axis=1)
        cut += bool((legs > 1e-3).any())  # the model really cut a corner
        flown += 1
    assert flown >= 3 and cut >= 2


def test_a_leg_profile_is_rest_to_rest_within_its_limits():
    for length in (0.3, 2.0, 40.0):
        leg = LegProfile.of(length, 5.0, 2.5)
        t = np.linspace(0.0, leg.duration, 2001)
        distance = leg.distance(t)
        assert distance[0] == 0.0 and distance[-1] == pytest.approx(length)
        assert (np.diff(distance) >= -1e-12).all()
        speeds = np.diff(distance) / np.diff(t)
        assert speeds.max() <= 5.0 + 1e-9
        assert np.abs(np.diff(speeds) / np.diff(t)[1:]).max() <= 2.5 * 1.01
        # The speed-up covers at most half the leg (as SCurve's acceleration phase does).
        assert float(leg.distance(np.array(leg.ramp_s))) <= length / 2 + 1e-9


def test_ardupilot_blends_without_a_hold_and_stops_with_one():
    waypoints = np.array([[0.0, 0, 2], [10, 0, 2], [10, 10, 2]])
    autopilot = AutopilotSettings()
    blended = fly(waypoints, "ardupilot", autopilot, np.zeros(3), np.zeros(3), SPEED)
    held = fly(waypoints, "ardupilot", autopilot, np.array([0, 1.0, 0]), np.zeros(3), SPEED)
    off = lambda track: point_segment_distance(track.positions, waypoints[:-1], waypoints[1:])  # noqa: E731
    assert off(blended).min(axis=1).max() > 0.05
    assert off(held).min(axis=1).max() < 1e-9
    assert held.times[-1] > blended.times[-1] + 1.0
    # The blend's middle is within WPNAV_RADIUS of the corner: a tight radius cuts less.
    tight = fly(
        waypoints, "ardupilot", AutopilotSettings(WPNAV_RADIUS=0.3), np.zeros(3), np.zeros(3), 5.0
    )
    corner = np.linalg.norm(tight.positions - waypoints[1], axis=1).min()
    assert corner < np.linalg.norm(blended.positions - waypoints[1], axis=1).min()


def test_fly_mission_flies_the_items_it_holds():
    waypoints = np.array([[0.0, 0, 2], [10, 0, 2], [10, 10, 3], [0, 10, 3]])
    settings = MissionSettings(firmware="px4", cruise_speed=4.0)
    mission = build_mission(waypoints, settings, np.zeros(4), np.array([0.5, 2.0, 1.0, 0.5]))
    autopilot = AutopilotSettings()
    track = fly_mission(mission, autopilot)
    direct = fly(waypoints, "px4", autopilot, np.zeros(4), np.array([0.5, 2.0, 1.0, 0.5]), 4.0)
    assert len(track.positions) == len(direct.positions)
    assert np.abs(track.positions - direct.positions).max() < 0.02  # 1e-7 degrees

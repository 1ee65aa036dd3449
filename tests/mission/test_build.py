"""Waypoints in ENU -> mission items (user-needs 4, 6, 7, 15)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavplan.errors import InputError
from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.geo import enu_to_geodetic
from uavplan.mission.items import DEFAULT_HOME, PX4, Command, Frame, Home, degrees_to_e7

PATH = np.array([[0.0, 0.0, 2.0], [3.0, 4.0, 3.0], [6.0, 5.0, 4.5], [10.0, 10.0, 5.0]])


def commands(mission) -> list[int]:
    return [item.command for item in mission.items]


def test_default_mission_is_takeoff_speed_waypoints_land():
    mission = build_mission(PATH, MissionSettings())
    assert commands(mission) == [
        Command.NAV_TAKEOFF,
        Command.DO_CHANGE_SPEED,
        *[Command.NAV_WAYPOINT] * len(PATH),
        Command.NAV_LAND,
    ]
    assert mission.home == DEFAULT_HOME
    assert mission.firmware == "ardupilot"


def test_takeoff_at_the_start_to_the_start_height_by_default():
    takeoff = build_mission(PATH, MissionSettings()).items[0]
    start = enu_to_geodetic(PATH[0], DEFAULT_HOME)
    assert takeoff.frame == Frame.GLOBAL_RELATIVE_ALT
    assert (takeoff.lat_e7, takeoff.lon_e7) == (degrees_to_e7(start[0]), degrees_to_e7(start[1]))
    assert takeoff.alt_m == 2.0
    assert takeoff.params[:3] == (0.0, 0.0, 0.0) and math.isnan(takeoff.params[3])


def test_takeoff_altitude_can_be_set_and_must_be_above_home():
    mission = build_mission(PATH, MissionSettings(takeoff_alt_m=7.5))
    assert mission.items[0].alt_m == 7.5
    on_the_ground = PATH.copy()
    on_the_ground[0, 2] = 0.0
    with pytest.raises(InputError, match="start's z"):
        build_mission(on_the_ground, MissionSettings())
    with pytest.raises(InputError, match="takeoff_alt"):
        build_mission(PATH, MissionSettings(takeoff_alt_m=-1.0))
    # Without a takeoff the start may be on the ground.
    assert build_mission(on_the_ground, MissionSettings(include_takeoff=False)).items


def test_speed_change_right_after_takeoff_or_first():
    speed = build_mission(PATH, MissionSettings(cruise_speed=4.5)).items[1]
    assert speed.command == Command.DO_CHANGE_SPEED
    assert speed.frame == Frame.MISSION
    assert speed.params == (1.0, 4.5, -1.0, 0.0)
    assert (speed.lat_e7, speed.lon_e7, speed.alt_m) == (0, 0, 0.0)
    first = build_mission(PATH, MissionSettings(include_takeoff=False)).items[0]
    assert first.command == Command.DO_CHANGE_SPEED
    without = build_mission(PATH, MissionSettings(include_speed_change=False))
    assert Command.DO_CHANGE_SPEED not in commands(without)


def test_one_waypoint_per_point_with_explicit_acceptance_radius_and_nan_yaw():
    home = Home.from_degrees(47.397742, 8.545594, 488.0)
    mission = build_mission(PATH, MissionSettings(home=home, acceptance_radius_m=0.8))
    waypoints = [item for item in mission.items if item.command == Command.NAV_WAYPOINT]
    geodetic = enu_to_geodetic(PATH, home)
    assert len(waypoints) == len(PATH)
    for item, (lat, lon, alt), point in zip(waypoints, geodetic, PATH, strict=True):
        assert item.frame == Frame.GLOBAL_RELATIVE_ALT
        assert isinstance(item.lat_e7, int) and isinstance(item.lon_e7, int)
        assert (item.lat_e7, item.lon_e7) == (degrees_to_e7(lat), degrees_to_e7(lon))
        assert item.alt_m == point[2] == alt
        assert item.params[:3] == (0.0, 0.8, 0.0) and math.isnan(item.params[3])
        assert item.autocontinue


def test_finish_land_at_the_goal_rtl_or_nothing():
    land = build_mission(PATH, MissionSettings(finish="land")).items[-1]
    goal = enu_to_geodetic(PATH[-1], DEFAULT_HOME)
    assert land.command == Command.NAV_LAND and land.frame == Frame.GLOBAL_RELATIVE_ALT
    assert (land.lat_e7, land.lon_e7, land.alt_m) == (
        degrees_to_e7(goal[0]),
        degrees_to_e7(goal[1]),
        0.0,
    )
    rtl = build_mission(PATH, MissionSettings(finish="rtl")).items[-1]
    assert rtl.command == Command.NAV_RETURN_TO_LAUNCH and rtl.frame == Frame.MISSION
    none = build_mission(PATH, MissionSettings(finish="none")).items[-1]
    assert none.command == Command.NAV_WAYPOINT


def test_firmware_and_speeds_go_to_the_mission():
    mission = build_mission(PATH, MissionSettings(firmware=PX4, cruise_speed=6.0, hover_speed=2.0))
    assert (mission.firmware, mission.cruise_speed, mission.hover_speed) == (PX4, 6.0, 2.0)


def test_a_single_waypoint_is_a_mission():
    mission = build_mission(PATH[:1], MissionSettings())
    assert commands(mission) == [
        Command.NAV_TAKEOFF,
        Command.DO_CHANGE_SPEED,
        Command.NAV_WAYPOINT,
        Command.NAV_LAND,
    ]


@pytest.mark.parametrize(
    "waypoints", [np.zeros((0, 3)), np.zeros((3, 2)), np.zeros(3), np.array([[0.0, 0.0, math.inf]])]
)
def test_bad_waypoints_are_refused(waypoints):
    with pytest.raises(ValueError):
        build_mission(waypoints, MissionSettings())


@pytest.mark.parametrize(
    "settings",
    [
        {"finish": "crash"},
        {"firmware": "inav"},
        {"cruise_speed": 0.0},
        {"hover_speed": -1.0},
        {"acceptance_radius_m": -0.1},
        {"takeoff_alt_m": math.nan},
        {"cruise_speed": math.inf},
    ],
)
def test_bad_settings_are_refused(settings):
    with pytest.raises(ValueError):
        MissionSettings(**settings)

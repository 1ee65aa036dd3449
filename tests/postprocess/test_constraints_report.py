"""Yaw / climb / descent report (section 2.2, eq. 3-6) on hand-made paths."""

from __future__ import annotations

import json

import numpy as np
import pytest

from uavplan.kinematics import KinematicLimits
from uavplan.postprocess.constraints import check_path


def test_right_angle_turn_is_90_degrees_at_its_waypoint():
    path = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    report = check_path(path, KinematicLimits(max_yaw_deg=60))
    assert report.max_yaw_deg == pytest.approx(90.0)
    (violation,) = report.violations
    assert (violation.index, violation.kind) == (1, "yaw")
    assert violation.angle_deg == pytest.approx(90.0) and violation.limit_deg == 60
    assert check_path(path, KinematicLimits(max_yaw_deg=90)).ok


def test_45_degree_climb_names_the_leg_start():
    path = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 1], [3, 0, 1]], float)
    report = check_path(path, KinematicLimits(max_climb_deg=30))
    (violation,) = report.violations
    assert (violation.index, violation.kind) == (1, "climb")
    assert violation.angle_deg == pytest.approx(45.0)
    assert report.max_climb_deg == pytest.approx(45.0) and report.max_descent_deg == 0.0
    assert report.max_yaw_deg == pytest.approx(0.0, abs=1e-12)


def test_climb_and_descent_have_separate_limits():
    up_down = np.array([[0, 0, 0], [1, 0, 1], [2, 0, 0]], float)  # 45° up, then 45° down
    climb_only = check_path(up_down, KinematicLimits(max_climb_deg=30, max_descent_deg=60))
    assert [(v.index, v.kind) for v in climb_only.violations] == [(0, "climb")]
    descent_only = check_path(up_down, KinematicLimits(max_climb_deg=60, max_descent_deg=30))
    assert [(v.index, v.kind) for v in descent_only.violations] == [(1, "descent")]
    assert descent_only.max_descent_deg == pytest.approx(45.0)
    # Straight up and down in the plane: no heading change.
    assert climb_only.max_yaw_deg == pytest.approx(0.0, abs=1e-12)


def test_several_violations_in_index_order():
    path = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 2], [0, 1, 2], [0, 0, 0]], float)
    report = check_path(path, KinematicLimits(max_yaw_deg=45, max_climb_deg=30, max_descent_deg=30))
    assert [(v.index, v.kind) for v in report.violations] == [
        (1, "yaw"),
        (1, "climb"),
        (2, "yaw"),
        (3, "yaw"),
        (3, "descent"),
    ]
    assert report.of_kind("yaw")[1].angle_deg == pytest.approx(90.0)
    assert report.of_kind("climb")[0].angle_deg == pytest.approx(np.degrees(np.arctan(2.0)))


def test_u_turn_is_180_and_a_vertical_leg_has_no_heading():
    u_turn = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0.5]], float)
    assert check_path(u_turn, KinematicLimits()).max_yaw_deg == pytest.approx(180.0)
    vertical = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 1]], float)
    report = check_path(vertical, KinematicLimits(max_climb_deg=80))
    assert report.max_yaw_deg == 0.0
    assert [(v.index, v.kind, v.angle_deg) for v in report.violations] == [(0, "climb", 90.0)]


def test_two_point_path_and_json():
    report = check_path(np.array([[0, 0, 0], [3, 4, 0]], float), KinematicLimits())
    assert report.ok and report.waypoint_count == 2 and report.max_yaw_deg == 0.0
    bad = check_path(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float), KinematicLimits(10))
    data = json.loads(json.dumps(bad.to_dict(), allow_nan=False))
    assert data["ok"] is False
    assert data["violations"] == [
        {"index": 1, "kind": "yaw", "angle_deg": pytest.approx(90.0), "limit_deg": 10}
    ]


def test_a_repeated_point_does_not_hide_the_turn_at_it():
    # A planner's trees join at a point both hold: a zero-length leg, which has no heading.
    path = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0.0]], float)
    report = check_path(path, KinematicLimits(max_yaw_deg=60))
    assert [(v.index, v.kind) for v in report.violations] == [(1, "yaw"), (3, "yaw")]
    assert report.waypoint_count == 5
    climbing = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 1.0]], float)
    (violation,) = check_path(climbing, KinematicLimits(max_climb_deg=30)).violations
    assert (violation.index, violation.kind) == (2, "climb")  # the leg from the last copy

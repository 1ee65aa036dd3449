"""Yaw and pitch of paths (eq. 3-6): path_within agrees with the per-leg and per-vertex tests."""

from __future__ import annotations

import numpy as np
import pytest

from uavplan.kinematics import KinematicLimits, path_within, pitch_angles, turn_angles


@pytest.mark.parametrize("seed", range(20))
def test_path_within_matches_the_angles(seed):
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.normal(0, 1, (int(rng.integers(2, 9)), 3)), axis=0)
    limits = KinematicLimits(rng.uniform(20, 170), rng.uniform(10, 80), rng.uniform(10, 80))
    pitch = pitch_angles(path[:-1], path[1:])
    turns = turn_angles(path[:-2], path[1:-1], path[2:]) if len(path) > 2 else np.zeros(0)
    expected = bool(
        (pitch <= limits.max_climb_deg + 1e-9).all()
        and (-pitch <= limits.max_descent_deg + 1e-9).all()
        and (turns <= limits.max_yaw_deg + 1e-9).all()
    )
    assert path_within(path, limits) is expected


def test_path_within_on_simple_cases():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    assert path_within(square, KinematicLimits(max_yaw_deg=90.0))
    assert not path_within(square, KinematicLimits(max_yaw_deg=89.0))
    steep = np.array([[0, 0, 0], [1, 0, 2]], float)
    assert not path_within(steep, KinematicLimits(max_climb_deg=45.0))
    assert path_within(steep[::-1], KinematicLimits(max_climb_deg=45.0))  # a descent
    assert path_within(steep[:1], KinematicLimits(max_climb_deg=1.0))  # one point: no legs

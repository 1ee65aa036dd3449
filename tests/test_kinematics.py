"""Yaw and pitch of paths (eq. 3-6): path_within agrees with the per-leg and per-vertex tests."""

from __future__ import annotations

import numpy as np
import pytest

from uavplan import kinematics
from uavplan.kinematics import KinematicLimits, path_within, pitch_angles, turn_angles, turn_within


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


@pytest.mark.parametrize("seed", range(8))
def test_turn_within_decides_as_the_angles_do(seed):
    # A few vertices are decided in Python floats; the answer must be numpy's, also at
    # exact right angles, straight lines, reversals and vertical legs (grid points).
    rng = np.random.default_rng(900 + seed)
    scalar = 0
    for yaw in (30.0, 45.0, 90.0, 135.0, 180.0):
        limits = KinematicLimits(max_yaw_deg=yaw)
        for _ in range(300):
            n = int(rng.integers(1, kinematics.SCALAR_TURNS + 3))
            a, b, c = (rng.normal(0, 3, (n, 3)) for _ in range(3))
            kind = rng.random()
            if kind < 0.3:
                a, b, c = (np.round(x) for x in (a, b, c))
            elif kind < 0.4:
                c[:, :2] = b[:, :2]
            expected = turn_angles(a, b, c) <= yaw + 1e-9
            got = turn_within(a, b, c, limits)
            assert got.dtype == bool and np.array_equal(got, expected)
            scalar += kinematics._turns_within_scalar(a, b, c, yaw + 1e-9) is not None
    assert scalar > 300  # the Python path was exercised

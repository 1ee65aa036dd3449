"""Waypoints from the curve: exact ends, free straight legs, spacing and count respected."""

from __future__ import annotations

import numpy as np
import pytest
from support import (
    BUNDLED_WORLDS,
    SEEDS,
    SLALOM_SEEDS,
    bundled_case,
    corner_world,
    dense_path_clearance,
    random_case,
    slalom_case,
)

from uavplan.geometry import path_free
from uavplan.postprocess.prune import prune_path
from uavplan.postprocess.resample import resample_curve
from uavplan.postprocess.smooth import smooth_path


def _curve(world, raw):
    return smooth_path(world, prune_path(world, raw)).curve


def _legs(points):
    return np.linalg.norm(np.diff(points, axis=0), axis=1)


def _check_waypoints(world, curve, waypoints):
    assert np.array_equal(waypoints[0], curve[0]) and np.array_equal(waypoints[-1], curve[-1])
    assert path_free(world, waypoints)
    assert dense_path_clearance(world, waypoints) >= -1e-9
    assert np.all(_legs(waypoints) > 0)


@pytest.mark.parametrize("seed", SEEDS)
def test_waypoints_by_spacing(seed):
    world, raw = random_case(seed)
    curve = _curve(world, raw)
    for spacing in (0.1 * world.scale, 0.35 * world.scale):
        result = resample_curve(world, curve, spacing=spacing)
        _check_waypoints(world, curve, result.waypoints)
        assert _legs(result.waypoints).max() <= spacing + 1e-9
        assert result.merged_points == 0 and result.spacing <= spacing


@pytest.mark.parametrize("seed", SEEDS)
def test_adaptive_waypoints_are_fewer_and_free(seed):
    world, raw = random_case(seed)
    curve = _curve(world, raw)
    plain = resample_curve(world, curve, spacing=0.05 * world.scale)
    adaptive = resample_curve(world, curve, spacing=0.05 * world.scale, adaptive=True)
    _check_waypoints(world, curve, adaptive.waypoints)
    assert len(adaptive.waypoints) == len(plain.waypoints) - adaptive.merged_points
    assert len(adaptive.waypoints) < len(plain.waypoints)


@pytest.mark.parametrize("seed", SEEDS)
def test_max_waypoints_is_respected(seed):
    world, raw = random_case(seed)
    curve = _curve(world, raw)
    for count in (5, 10, 30):
        result = resample_curve(world, curve, max_waypoints=count)
        _check_waypoints(world, curve, result.waypoints)
        assert len(result.waypoints) <= count, result.notes
    # With a spacing too fine for the cap, the spacing is widened, and said so.
    fine = resample_curve(world, curve, spacing=0.02 * world.scale, max_waypoints=10)
    assert len(fine.waypoints) <= 10 and fine.spacing > 0.02 * world.scale
    assert any("widened" in note for note in fine.notes)


@pytest.mark.parametrize("seed", SLALOM_SEEDS)
def test_slalom_worlds(seed):
    world, raw = slalom_case(seed)
    curve = _curve(world, raw)
    for options in ({}, {"adaptive": True}, {"max_waypoints": 20}, {"spacing": 0.3 * world.scale}):
        result = resample_curve(world, curve, **options)
        _check_waypoints(world, curve, result.waypoints)
        if "max_waypoints" in options:
            assert len(result.waypoints) <= 20
        elif not options.get("adaptive"):
            spacing = options.get("spacing", 0.1 * world.scale)
            assert _legs(result.waypoints).max() <= spacing + 1e-9


@pytest.mark.parametrize("path", BUNDLED_WORLDS, ids=lambda p: p.stem)
def test_bundled_worlds(path):
    world, raw = bundled_case(path)
    curve = _curve(world, raw)
    for options in ({}, {"adaptive": True}, {"max_waypoints": 5}, {"spacing": 2.5}):
        result = resample_curve(world, curve, **options)
        _check_waypoints(world, curve, result.waypoints)


def test_a_straight_curve_needs_two_waypoints_when_adaptive():
    world = corner_world(start=(1, 1, 5), goal=(9, 2, 7))
    curve = np.linspace(world.start, world.goal, 50)
    result = resample_curve(world, curve, spacing=1.0, adaptive=True)
    assert np.array_equal(result.waypoints, curve[[0, -1]])
    spaced = resample_curve(world, curve, spacing=1.0)
    assert len(spaced.waypoints) == int(np.ceil(np.linalg.norm(curve[-1] - curve[0]))) + 1


def test_legs_that_cut_the_corner_get_curve_points_back():
    world = corner_world()
    corner = np.array([6.0, 4.0, 5.0])
    polyline = np.array([world.start, corner, world.goal])
    # Equal arc-length waypoints skip the corner; the legs across it would cut into the box.
    result = resample_curve(world, polyline, spacing=1.3)
    _check_waypoints(world, polyline, result.waypoints)
    assert result.restored_points >= 1 and result.notes
    assert np.any(np.all(result.waypoints == corner, axis=1))


def test_an_impossible_cap_is_reported_not_violated_silently():
    world = corner_world()
    polyline = np.array([world.start, [6.0, 4.0, 5.0], world.goal])
    result = resample_curve(world, polyline, max_waypoints=2)
    _check_waypoints(world, polyline, result.waypoints)
    assert len(result.waypoints) == 3
    assert any("cannot be met" in note for note in result.notes)


def test_bad_arguments():
    world = corner_world()
    polyline = np.array([world.start, [6.0, 4.0, 5.0], world.goal])
    with pytest.raises(ValueError, match="max_waypoints"):
        resample_curve(world, polyline, max_waypoints=1)
    with pytest.raises(ValueError, match="spacing"):
        resample_curve(world, polyline, spacing=0.0)


@pytest.mark.parametrize("adaptive", [False, True])
@pytest.mark.parametrize("seed", SLALOM_SEEDS)
def test_anchors_are_waypoints_and_arc_is_where_each_lies(seed, adaptive):
    world, raw = slalom_case(seed)
    curve = _curve(world, raw)
    anchors = tuple(range(7, len(curve) - 1, max(1, len(curve) // 5)))
    result = resample_curve(world, curve, adaptive=adaptive, anchors=anchors)
    _check_waypoints(world, curve, result.waypoints)
    held = {tuple(point) for point in result.waypoints.tolist()}
    assert all(tuple(curve[i]) in held for i in anchors)  # exactly the curve's points
    arc = np.concatenate([[0.0], np.cumsum(_legs(curve))])
    assert len(result.arc) == len(result.waypoints) and np.all(np.diff(result.arc) > 0)
    assert np.allclose(np.interp(result.arc, arc, curve[:, 0]), result.waypoints[:, 0])
    if not adaptive:
        assert _legs(result.waypoints).max() <= 0.1 * world.scale + 1e-9

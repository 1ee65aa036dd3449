"""B-spline smoothing (eq. 26-28) kept collision-free: repair and fallback."""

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
from uavplan.postprocess.smooth import DEFAULT_MAX_REPAIR_ROUNDS, smooth_path


def _distance_to_polyline(points, polyline):
    """(P,) distance of each point to the polyline (exact, point-segment)."""
    a, b = polyline[:-1], polyline[1:]
    d = b - a
    t = np.einsum("pkj,kj->pk", points[:, None] - a[None], d) / np.einsum("kj,kj->k", d, d)
    nearest = a[None] + np.clip(t, 0, 1)[..., None] * d[None]
    return np.linalg.norm(points[:, None] - nearest, axis=-1).min(axis=1)


def _check_curve(world, polygon, result):
    curve = result.curve
    assert np.array_equal(curve[0], polygon[0]) and np.array_equal(curve[-1], polygon[-1])
    assert path_free(world, curve)
    assert dense_path_clearance(world, curve) >= -1e-9
    assert result.min_clearance_after >= -1e-9
    assert len(curve) >= len(polygon)


@pytest.mark.parametrize("seed", SEEDS)
def test_smoothed_random_paths_are_free(seed):
    world, raw = random_case(seed)
    pruned = prune_path(world, raw)
    result = smooth_path(world, pruned)
    _check_curve(world, pruned, result)
    assert not result.used_polyline
    # Samples are dense relative to the world: no gap wider than twice the sample spacing.
    assert np.linalg.norm(np.diff(result.curve, axis=0), axis=1).max() <= 0.02 * world.scale


@pytest.mark.parametrize("seed", SLALOM_SEEDS)
def test_smoothed_slalom_paths_are_free(seed):
    world, raw = slalom_case(seed)
    pruned = prune_path(world, raw)
    result = smooth_path(world, pruned)
    _check_curve(world, pruned, result)
    assert len(pruned) >= 6 and result.repaired_corners  # many corners, some repaired


@pytest.mark.parametrize("path", BUNDLED_WORLDS, ids=lambda p: p.stem)
def test_smoothed_bundled_paths_are_free(path):
    world, raw = bundled_case(path)
    for polygon in (raw, prune_path(world, raw)):  # also the unpruned, tortuous path
        _check_curve(world, polygon, smooth_path(world, polygon))


def test_two_point_and_collinear_paths_stay_straight():
    world = corner_world(start=(1, 1, 5), goal=(9, 2, 7))
    for polygon in (
        np.array([world.start, world.goal]),
        np.linspace(world.start, world.goal, 6),
    ):
        result = smooth_path(world, polygon)
        assert result.rounds == 0 and not result.notes
        assert _distance_to_polyline(result.curve, polygon[[0, -1]]).max() < 1e-12
        along = (result.curve - world.start) @ (world.goal - world.start)
        assert np.all(np.diff(along) > 0)  # straight, and never turning back


def test_a_gentle_corner_is_smoothed_without_repair():
    world = corner_world(start=(1, 1, 5), goal=(9, 3, 5))
    polygon = np.array([world.start, [5, 1.5, 5], world.goal])
    result = smooth_path(world, polygon)
    assert result.rounds == 0 and not result.notes
    assert _distance_to_polyline(result.curve, polygon).max() > 0.01  # it cut the corner


def test_a_curve_that_cuts_into_the_box_is_repaired():
    world = corner_world()
    corner = np.array([6.15, 3.85, 5.0])
    polygon = np.array([world.start, corner, world.goal])
    assert path_free(world, polygon)
    result = smooth_path(world, polygon)
    _check_curve(world, polygon, result)
    assert result.repaired_corners == (1,) and result.fallback_corners == ()
    assert result.rounds >= 1 and not result.used_polyline
    assert len(result.notes) == 1 and "repaired" in result.notes[0]
    # Still a curve: it does not pass through the corner, which it rounds by a little.
    assert np.linalg.norm(result.curve - corner, axis=1).min() > 1e-3
    assert result.min_clearance_after < result.min_clearance_before


def test_a_corner_hugging_a_margin_is_repaired():
    margin = 0.3
    world = corner_world(margin=margin, start=(1, 4 - margin, 5), goal=(6 + margin, 9, 5))
    polygon = np.array([world.start, [6 + margin, 4 - margin, 5], world.goal])
    assert path_free(world, polygon)  # both legs graze the inflated faces
    result = smooth_path(world, polygon)
    _check_curve(world, polygon, result)
    assert result.repaired_corners == (1,) and result.fallback_corners == ()


def test_a_corner_on_the_obstacle_falls_back_to_the_polyline():
    world = corner_world()
    corner = np.array([6.0, 4.0, 5.0])  # the box's edge itself: any cut enters the box
    polygon = np.array([world.start, corner, world.goal])
    assert path_free(world, polygon)
    result = smooth_path(world, polygon, max_repair_rounds=4)
    _check_curve(world, polygon, result)
    assert result.fallback_corners == (1,) and result.repaired_corners == ()
    assert any("polyline itself is flown" in note for note in result.notes)
    assert np.linalg.norm(result.curve - corner, axis=1).min() < 1e-12  # through the corner
    assert _distance_to_polyline(result.curve, polygon).max() < 1e-9  # along the legs


def test_fallback_is_local_the_other_corners_stay_smooth():
    world = corner_world(goal=(9, 9.5, 5))
    polygon = np.array([world.start, [6.0, 4.0, 5.0], [7, 8, 5], world.goal])
    assert path_free(world, polygon)
    result = smooth_path(world, polygon, max_repair_rounds=4)
    _check_curve(world, polygon, result)
    assert result.fallback_corners == (1,)
    assert np.linalg.norm(result.curve - polygon[2], axis=1).min() > 1e-3  # corner 2 rounded


def test_a_colliding_input_is_refused():
    world = corner_world()
    with pytest.raises(ValueError, match="not collision-free"):
        smooth_path(world, np.array([world.start, world.goal]))


def test_start_levels_make_a_sharp_corner_that_is_exactly_on_the_curve():
    world = corner_world()
    polygon = np.array([world.start, [6.5, 3.5, 5.0], [7.0, 7.0, 5.0], world.goal])
    smooth = smooth_path(world, polygon)
    assert smooth.anchors == () and not (smooth.curve == polygon[1]).all(axis=1).any()
    sharp_level = DEFAULT_MAX_REPAIR_ROUNDS + 1
    sharp = smooth_path(world, polygon, start_levels=np.array([0, sharp_level, 0, 0]))
    _check_curve(world, polygon, sharp)
    (anchor,) = sharp.anchors
    assert np.array_equal(sharp.curve[anchor], polygon[1]) and sharp.levels[1] == sharp_level
    assert sharp.fallback_corners == ()  # asked for, not a collision repair: no note
    assert len(sharp.parameters) == len(sharp.curve) and np.all(np.diff(sharp.parameters) >= 0)

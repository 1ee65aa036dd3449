"""Triangle-inequality pruning (section 4.5): free, never longer, exact ends, a subsequence."""

from __future__ import annotations

import numpy as np
import pytest
from support import (
    BUNDLED_WORLDS,
    SEEDS,
    bundled_case,
    corner_world,
    dense_path_clearance,
    random_case,
)

from uavplan.geometry import path_free, segments_free
from uavplan.kinematics import KinematicLimits
from uavplan.polyline import drop_repeated_points, path_length, prune_path
from uavplan.postprocess import PostprocessOptions, postprocess
from uavplan.postprocess.constraints import check_path
from uavplan.postprocess.prune import min_clearance_along, prune_within_limits


def _check_pruned(world, raw, pruned):
    assert np.array_equal(pruned[0], raw[0]) and np.array_equal(pruned[-1], raw[-1])
    assert path_free(world, pruned)
    assert dense_path_clearance(world, pruned) >= -1e-9
    assert path_length(pruned) <= path_length(raw) + 1e-9
    # A subsequence of the raw path's points, in order.
    index = [int(np.flatnonzero(np.all(raw == p, axis=1))[0]) for p in pruned]
    assert index == sorted(index) and len(set(index)) == len(index)


@pytest.mark.parametrize("seed", SEEDS)
def test_pruned_random_paths_are_free_and_not_longer(seed):
    world, raw = random_case(seed)
    pruned = prune_path(world, raw)
    _check_pruned(world, raw, pruned)
    assert len(pruned) < len(raw)


@pytest.mark.parametrize("path", BUNDLED_WORLDS, ids=lambda p: p.stem)
def test_pruned_bundled_paths_are_free_and_not_longer(path):
    world, raw = bundled_case(path)
    _check_pruned(world, raw, prune_path(world, raw))


@pytest.mark.parametrize("seed", range(8))
def test_each_jump_is_the_farthest_visible_point(seed):
    world, raw = random_case(seed)
    pruned = prune_path(world, raw)
    index = [int(np.flatnonzero(np.all(raw == p, axis=1))[0]) for p in pruned]
    for here, there in zip(index[:-1], index[1:], strict=True):
        later = raw[there + 1 :]
        if len(later):
            assert not segments_free(world, np.broadcast_to(raw[here], later.shape), later).any()


def test_pruning_is_idempotent():
    world, raw = random_case(3)
    once = prune_path(world, raw)
    assert np.array_equal(prune_path(world, once), once)


def test_a_free_straight_line_prunes_to_its_ends():
    world = corner_world(start=(1, 1, 5), goal=(9, 1, 5))
    raw = np.linspace(world.start, world.goal, 17)
    assert np.array_equal(prune_path(world, raw), raw[[0, -1]])


def test_a_blocking_obstacle_keeps_the_corner():
    world = corner_world()
    raw = np.array([world.start, [6.2, 3.8, 5], [6.5, 6, 5], world.goal])
    pruned = prune_path(world, raw)
    assert np.array_equal(pruned, raw[[0, 1, 3]])


def test_repeated_points_are_dropped_and_ends_kept():
    raw = np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]], float)
    assert np.array_equal(drop_repeated_points(raw), raw[[0, 2, 4]])
    assert len(drop_repeated_points(raw[:2])) == 2


def test_min_clearance_along_matches_a_dense_check():
    for seed in range(6):
        world, raw = random_case(seed)
        measured = min_clearance_along(world, raw)
        dense = dense_path_clearance(world, raw, spacing=5e-4)
        # Both are upper bounds of the truth: the measure within its tolerance (1e-4 · scale),
        # the dense check within half its spacing.
        assert abs(measured - dense) <= 1e-4 * world.scale + 2.5e-4


UNLIMITED = KinematicLimits(180.0, 90.0, 90.0)


def _limits_of(path):
    """The tightest limits ``path`` keeps: its own largest turn, climb and descent."""
    report = check_path(path, UNLIMITED)
    return KinematicLimits(report.max_yaw_deg, report.max_climb_deg, report.max_descent_deg)


def test_a_shortcut_that_turns_too_sharply_gets_the_path_back():
    # Around the box's edge (6, 4) in steps of 30 deg at most; the shortcut turns 68 deg at once.
    world = corner_world()
    arc = [[6.0, 3.5, 5], [6.25, 3.567, 5], [6.433, 3.75, 5], [6.5, 4.0, 5]]
    raw = np.array([world.start, [4.0, 3.4, 5], *arc, [6.8, 6.5, 5], world.goal])
    limits = _limits_of(raw)
    pruned = prune_path(world, raw)
    assert not check_path(pruned, limits).ok  # the plain shortcut breaks the limits
    kept, notes = prune_within_limits(world, raw, limits)
    assert check_path(kept, limits).ok and len(kept) > len(pruned)
    _check_pruned(world, raw, kept)
    assert len(notes) == 1 and "put back" in notes[0] and "limits" in notes[0]
    unlimited, none = prune_within_limits(world, raw, UNLIMITED)
    assert np.array_equal(unlimited, pruned) and none == ()
    # Where the path itself breaks a limit, nothing can be put back there.
    too_tight = KinematicLimits(max_yaw_deg=1.0)
    same, nothing = prune_within_limits(world, raw, too_tight)
    assert np.array_equal(same, pruned) and nothing == ()


@pytest.mark.parametrize("seed", SEEDS)
def test_pruned_within_limits_keeps_them_wherever_the_path_does(seed):
    world, raw = random_case(seed)
    # The waypoints of a smoothed path turn gently, as a limited planner's path does; the
    # jumps of pruning between them may turn (and pitch) more sharply than any of them.
    raw = postprocess(world, raw, PostprocessOptions(limits=UNLIMITED)).waypoints
    limits = _limits_of(raw)
    kept, notes = prune_within_limits(world, raw, limits)
    _check_pruned(world, raw, kept)
    assert check_path(kept, limits).ok
    assert bool(notes) == (not check_path(prune_path(world, raw), limits).ok)

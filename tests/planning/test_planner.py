"""Every preset over many seeds: collision-free by an independent dense check, exact ends,
kinematic limits held, anytime cost monotone and never below the straight line."""

from __future__ import annotations

import numpy as np
import pytest
from support import BUNDLED_WORLDS, dense_path_clearance, random_world

from uavplan.geometry import segment_free
from uavplan.kinematics import pitch_angles, turn_angles
from uavplan.planning.planner import Setup, plan
from uavplan.planning.presets import PRESETS, PlannerParameters, get_preset
from uavplan.planning.problem import Budget, PlannerStatus
from uavplan.polyline import path_length, prune_path
from uavplan.postprocess import PostprocessOptions, postprocess
from uavplan.world import load_world, world_from_data

WORLDS = {path.stem: load_world(path) for path in BUNDLED_WORLDS}
SETUPS = {name: Setup.for_preset(preset) for name, preset in PRESETS.items()}


def check_path(world, path):
    assert np.array_equal(path[0], world.start) and np.array_equal(path[-1], world.goal)
    assert dense_path_clearance(world, path) >= -1e-9


def run(world, name, seed, budget, params=PlannerParameters()):
    result, _ = plan(world, get_preset(name), params, budget, seed, SETUPS[name])
    return result


# The ablations (baifr-no-X) each switch off one mechanism that baifr and baifr-paper cover.
@pytest.mark.parametrize("name", sorted(n for n in PRESETS if not n.startswith("baifr-no-")))
@pytest.mark.parametrize("world_name", sorted(WORLDS))
def test_every_preset_over_30_seeds(name, world_name):
    world = WORLDS[world_name]
    for seed in range(30):
        result = run(world, name, seed, Budget(5000, 20.0, first_solution=True))
        assert result.solved, (name, seed)
        check_path(world, result.path)
        assert result.first_solution.samples == result.samples
        assert result.length_m == pytest.approx(
            np.linalg.norm(np.diff(result.path, axis=0), axis=1).sum()
        )
        # The whole chain to waypoints: the legs the vehicle flies stay clear too (issue 4).
        processed = postprocess(world, result.path, PostprocessOptions())
        check_path(world, processed.waypoints)
        # The report is the waypoints' own: every turn over the limit flagged, no other.
        waypoints, report = processed.waypoints, processed.report
        assert report.waypoint_count == len(waypoints)
        turns = turn_angles(waypoints[:-2], waypoints[1:-1], waypoints[2:])
        over = np.flatnonzero(turns > report.limits.max_yaw_deg + 1e-9) + 1
        assert [v.index for v in report.of_kind("yaw")] == over.tolist()


@pytest.mark.parametrize("name", ["rrt-star", "bi-informed-rrt-star", "baifr"])
def test_anytime_cost_never_rises_and_stays_above_the_line(name):
    for seed in range(5):
        world = random_world(np.random.default_rng(seed))
        result = run(world, name, seed, Budget(400, 20.0))
        if not result.solved:
            continue
        lengths = [length for _, _, length in result.history]
        assert all(b <= a + 1e-12 for a, b in zip(lengths, lengths[1:]))
        assert result.length_m >= np.linalg.norm(world.goal - world.start) - 1e-9
        assert result.length_m == pytest.approx(lengths[-1])
        check_path(world, result.path)


def test_yaw_and_pitch_limits_hold_on_the_path():
    params = PlannerParameters(max_yaw_deg=60.0, max_climb_deg=30.0, max_descent_deg=20.0)
    world = WORLDS["A"]
    for seed in range(10):
        result = run(world, "bi-rrt-star", seed, Budget(4000, 20.0, first_solution=True), params)
        if not result.solved:
            continue
        path = result.path
        pitch = pitch_angles(path[:-1], path[1:])
        assert pitch.max() <= 30.0 + 1e-6 and -pitch.min() <= 20.0 + 1e-6
        # Turns within each tree are limited; the junction at a link is checked too.
        assert turn_angles(path[:-2], path[1:-1], path[2:]).max() <= 60.0 + 1e-6


def test_same_seed_same_path_and_other_seeds_differ():
    world = WORLDS["A"]
    a = run(world, "baifr", 7, Budget(200, 20.0))
    b = run(world, "baifr", 7, Budget(200, 20.0))
    c = run(world, "baifr", 8, Budget(200, 20.0))
    assert np.array_equal(a.path, b.path)
    assert all(np.array_equal(x, y) for (_, x), (_, y) in zip(a.trees, b.trees))
    # Another seed grows other trees (its path may still be the same taut one: on A the
    # refined path converges to one shortest way around the obstacles).
    assert not all(
        x.shape == y.shape and np.array_equal(x, y) for (_, x), (_, y) in zip(a.trees, c.trees)
    )


def test_sealed_goal_ends_within_budget():
    # The goal's corner of the world walled off on every open side.
    shell = [
        {"box": {"min": [6.5, 6.5, 3], "max": [10, 10, 3.5]}},
        {"box": {"min": [6.5, 6.5, 6.5], "max": [10, 10, 7]}},
        {"box": {"min": [6.5, 6.5, 3], "max": [7, 10, 7]}},
        {"box": {"min": [6.5, 6.5, 3], "max": [10, 7, 7]}},
    ]
    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 2],
            "goal": [9, 9, 5],
            "obstacles": shell,
        }
    )
    result = run(world, "baifr", 0, Budget(300, 5.0))
    assert result.status is PlannerStatus.NO_PATH and result.samples == 300 and result.path is None


def test_invalid_start_reported():
    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 2],
            "goal": [9, 9, 5],
            "obstacles": [],
        }
    )
    import dataclasses

    moved = dataclasses.replace(world, start=np.array([0.0, 0.0, -1.0]))
    assert run(moved, "rrt-star", 0, Budget(10)).status is PlannerStatus.INVALID_START


@pytest.mark.parametrize("world_name", sorted(WORLDS))
def test_baifr_returns_its_trees_first_path_pruned(world_name):
    # Pruning draws no random number, so to its first path baifr-v1 grows the same trees as
    # baifr-unpruned; its first path is that path pruned (section 4.5) whenever the pruned
    # path is flyable, and never longer.
    world = WORLDS[world_name]
    budget = Budget(5000, 20.0, first_solution=True)
    shorter = bent = 0
    for seed in range(30):
        raw = run(world, "baifr-unpruned", seed, budget)
        pruned = run(world, "baifr-v1", seed, budget)
        assert pruned.samples == raw.samples
        expected = prune_path(world, raw.path)
        assert np.array_equal(pruned.path, expected)
        assert pruned.first_solution.length_m == pytest.approx(path_length(expected))
        assert pruned.length_m <= raw.length_m + 1e-9
        shorter += pruned.length_m < raw.length_m - 1e-6
        bent += len(raw.path) > 3  # more than two straight halves through the middle point
    assert shorter >= 0.8 * bent  # (B: both halves are in plain sight, nothing to prune)


def test_pruned_paths_stay_within_tight_limits():
    # With tight limits a pruned path that would turn too sharply is refused, not returned.
    params = PlannerParameters(max_yaw_deg=35.0, max_climb_deg=30.0, max_descent_deg=30.0)
    world = WORLDS["A"]
    checked = 0
    for seed in range(15):
        result = run(world, "baifr", seed, Budget(1200, 20.0), params)
        if not result.solved:
            continue
        checked += 1
        path = result.path
        pitch = pitch_angles(path[:-1], path[1:])
        assert pitch.max() <= 30.0 + 1e-6 and -pitch.min() <= 30.0 + 1e-6
        # Every turn is limited, the one at the middle point where the halves join included,
        # and pruning may not add one.
        assert turn_angles(path[:-2], path[1:-1], path[2:]).max(initial=0.0) <= 35.0 + 1e-6
    assert checked >= 10


@pytest.mark.parametrize(
    "preset", ["baifr", "baifr-no-dense-prune", "baifr-unpruned", "bd-informed-rrt-star"]
)
def test_four_tree_first_paths_turn_within_the_limit_at_the_middle_point(preset):
    # The first path joins two halves at the middle point; that turn is limited like any other
    # (it was once only reported). Tight limits on several worlds make a sharp join likely.
    params = PlannerParameters(max_yaw_deg=25.0)
    checked = at_middle = 0
    for seed in range(12):
        world = WORLDS["A"] if seed % 2 else random_world(np.random.default_rng(500 + seed))
        result = run(world, preset, seed, Budget(4000, 20.0, first_solution=True), params)
        if not result.solved:
            continue
        checked += 1
        path = result.path
        assert turn_angles(path[:-2], path[1:-1], path[2:]).max(initial=0.0) <= 25.0 + 1e-6
        at_middle += result.middle is not None and any(
            np.array_equal(point, result.middle) for point in path[1:-1]
        )
        check_path(world, path)
    assert checked >= 8
    # baifr's dense prune cuts the corner at the middle point on most of these paths, so the
    # join itself is exercised by the presets without it.
    refiner = get_preset(preset).refiner
    assert at_middle >= 4 or (refiner is not None and refiner.dense_spacing is not None)


@pytest.mark.parametrize("seed", range(8))
def test_a_half_in_plain_sight_is_one_straight_link(seed):
    # A pair of the four-tree search whose roots see each other is solved before any sample
    # by the straight link, as a visible goal is for the whole problem.
    world = random_world(np.random.default_rng(300 + seed))
    result = run(world, "bd-informed-rrt-star", seed, Budget(5000, 20.0, first_solution=True))
    if not result.solved or result.middle is None:
        pytest.skip("no path, or no middle point")
    path, middle = result.path, result.middle
    at_middle = next(k for k, point in enumerate(path) if np.array_equal(point, middle))
    halves = ((world.start, middle, path[: at_middle + 1]), (middle, world.goal, path[at_middle:]))
    for a, b, half in halves:
        if segment_free(world, a, b):
            # Straight (a join too sharp at the middle may keep the search going, and nodes
            # then grown on that line tie with the link in length).
            assert path_length(half) == pytest.approx(np.linalg.norm(b - a), abs=1e-9)
    check_path(world, path)


def test_both_halves_in_plain_sight_need_no_sample():
    world = WORLDS["B"]  # the start and the goal both see B's middle point
    result = run(world, "baifr-v1", 0, Budget(5000, 20.0, first_solution=True))
    assert result.samples == 0 and result.first_solution.samples == 0
    assert not segment_free(world, world.start, world.goal)
    assert np.array_equal(result.path, [world.start, result.middle, world.goal])

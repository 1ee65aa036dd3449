"""Baselines as users know them (issue 10): the single-tree presets' goal bias, and the
budget's refine phase after the first path."""

from __future__ import annotations

import json

import numpy as np
from support import ROOT
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.planning.pair import SearchPair
from uavplan.planning.planner import Setup, plan
from uavplan.planning.presets import PlannerParameters, get_preset
from uavplan.planning.problem import DEFAULT_BUDGET, Budget
from uavplan.planning.samplers import UniformSampler
from uavplan.world import world_from_data
from uavplan.worldgen import generate_world

WORLD_A = str(ROOT / "envs" / "A.yaml")
EMPTY = world_from_data(
    {"bounds": {"min": [0, 0, 0], "max": [10, 10, 10]}, "start": [0, 0, 2], "goal": [10, 10, 5]}
)


def test_goal_bias_takes_the_target_at_its_rate_until_the_pair_is_solved():
    pair = SearchPair(EMPTY, EMPTY.start, EMPTY.goal, ("a", "b"))
    sampler = UniformSampler(goal_bias=0.05)
    rng = np.random.default_rng(3)
    draws = [sampler.sample(rng, pair, EMPTY.goal) for _ in range(4000)]
    targets = [d for d in draws if d.is_target]
    assert all(np.array_equal(d.point, EMPTY.goal) for d in targets)
    assert 0.04 < len(targets) / len(draws) < 0.06
    pair.bound = 20.0  # a path exists: no more goal samples
    assert not any(sampler.sample(rng, pair, EMPTY.goal).is_target for _ in range(500))


def test_no_goal_bias_draws_exactly_what_the_plain_sampler_draws():
    pair = SearchPair(EMPTY, EMPTY.start, EMPTY.goal, ("a", "b"))
    a, b = np.random.default_rng(9), np.random.default_rng(9)
    for _ in range(50):
        plain = UniformSampler().sample(a, pair, EMPTY.goal)
        zero = UniformSampler(goal_bias=0.0).sample(b, pair, EMPTY.goal)
        assert np.array_equal(plain.point, zero.point) and not zero.is_target


def run(world, name, seed, budget, params=PlannerParameters()):
    preset = get_preset(name)
    return plan(world, preset, params, budget, seed, Setup.for_preset(preset))[0]


def test_goal_bias_is_the_single_tree_presets_and_speeds_them_up():
    # One sphere across the line: cheap samples, and a goal that uniform sampling finds late.
    world = world_from_data(
        {
            **EMPTY.to_dict(),
            "obstacles": [{"sphere": {"center": [5.0, 5.0, 3.5], "radius": 2.0}}],
        }
    )
    first = Budget(600, 30.0, first_solution=True)  # unsolved runs count 600
    unbiased = PlannerParameters(goal_bias=0.0)
    slow = [run(world, "rrt-star", seed, first, unbiased).samples for seed in range(4)]
    fast = [run(world, "rrt-star", seed, first).samples for seed in range(4)]
    assert np.median(fast) < 0.5 * np.median(slow), (fast, slow)
    # Two trees already grow toward each other: the parameter leaves them as they were.
    for seed in range(3):
        a = run(world, "bi-rrt-star", seed, first, unbiased)
        b = run(world, "bi-rrt-star", seed, first)
        assert np.array_equal(a.path, b.path) and a.samples == b.samples


def test_the_refine_phase_ends_after_its_samples_or_its_time():
    world = generate_world("clutter", 2).world
    by_samples = run(world, "bi-rrt-star", 0, Budget(time_s=30.0, refine_iterations=40))
    assert by_samples.solved
    assert by_samples.samples == by_samples.first_solution.samples + 40
    by_time = run(world, "bi-rrt-star", 0, Budget(time_s=30.0, refine_time_s=0.05))
    assert by_time.time_s >= by_time.first_solution.time_s + 0.05
    assert by_time.samples > by_time.first_solution.samples
    # Whichever ends first: the overall caps still hold.
    capped = run(world, "bi-rrt-star", 0, Budget(iterations=60, time_s=30.0, refine_iterations=500))
    assert capped.samples == 60


def test_plan_without_a_budget_finds_the_first_path_then_refines_a_little():
    result = CliRunner().invoke(app, ["plan", WORLD_A, "--planner", "rrt-star", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    first = data["first_solution"]
    refined = data["samples"] - first["samples"]
    assert 0 < refined <= 1000
    # Stopped by its 1000 samples or by its second, whichever came first.
    assert refined == 1000 or data["time_s"] >= first["time_s"] + 1.0
    assert DEFAULT_BUDGET == Budget(time_s=30.0, refine_iterations=1000, refine_time_s=1.0)

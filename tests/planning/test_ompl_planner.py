"""The OMPL presets (extra ``ompl``): exact collision-free paths, seeds, budgets, the missing extra."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from support import ROOT, dense_path_clearance, random_world

from uavplan.bench.runner import BenchBudget, BenchConfig, run_bench
from uavplan.planning.ompl_planner import OMPL_PLANNERS, ompl_seed
from uavplan.planning.planner import plan
from uavplan.planning.presets import PRESETS, PlannerParameters, get_preset
from uavplan.planning.problem import Budget, PlannerStatus
from uavplan.world import load_world

OMPL_PRESETS = sorted(name for name, preset in PRESETS.items() if preset.ompl is not None)
OPTIMISING = sorted(f"ompl:{p.name}" for p in OMPL_PLANNERS.values() if p.optimising)
ITERATION_COUNTED = sorted(
    f"ompl:{p.name}" for p in OMPL_PLANNERS.values() if p.counter == "iterations"
)
WORLD_A = load_world(ROOT / "envs" / "A.yaml")

needs_ompl = pytest.mark.skipif(
    __import__("importlib").util.find_spec("ompl") is None, reason="the ompl extra is not installed"
)


def run(world, name, seed, budget):
    return plan(world, get_preset(name), PlannerParameters(), budget, seed)[0]


def test_the_presets_named_in_the_issue_are_there():
    for name in ("RRTConnect", "RRTstar", "InformedRRTstar", "BITstar", "AORRTC"):
        assert PRESETS[f"ompl:{name}"].ompl == name


def test_ompl_seeds_are_positive_32_bit():
    for seed in (0, 1, 2**32 - 2, 2**32 - 1, 2**40):
        assert 1 <= ompl_seed(seed) < 2**32


@needs_ompl
@pytest.mark.parametrize("name", OMPL_PRESETS)
def test_paths_are_exactly_collision_free_with_a_margin(name):
    """uavplan's exact segment test is OMPL's motion validator: random worlds with margins,
    every path checked by the independent dense point check."""
    for seed in range(6):
        world = random_world(np.random.default_rng(100 + seed), margin=0.1 + 0.05 * seed)
        result = run(world, name, seed, Budget(300, 10.0))
        if not result.solved:
            continue
        assert np.array_equal(result.path[0], world.start)
        assert np.allclose(result.path[-1], world.goal, rtol=0, atol=1e-12)
        assert dense_path_clearance(world, result.path) >= -1e-9
        assert result.length_m == pytest.approx(
            np.linalg.norm(np.diff(result.path, axis=0), axis=1).sum()
        )


@needs_ompl
@pytest.mark.parametrize("name", OMPL_PRESETS)
def test_the_same_seed_gives_the_same_path(name):
    budget = Budget(150, 10.0)
    paths = {}
    for seed in (0, 1, 2):
        first, again = run(WORLD_A, name, seed, budget), run(WORLD_A, name, seed, budget)
        assert first.solved and again.solved
        assert np.array_equal(first.path, again.path)
        assert (first.samples, first.nodes) == (again.samples, again.nodes)
        paths[seed] = first.path
    assert any(not np.array_equal(paths[0], paths[s]) for s in (1, 2)), "seeds change nothing"


@needs_ompl
@pytest.mark.parametrize("name", ITERATION_COUNTED)
def test_an_iteration_budget_is_exact(name):
    for iterations in (40, 250):
        result = run(WORLD_A, name, 0, Budget(iterations, 30.0))
        assert result.samples == iterations
        if result.solved:
            assert result.first_solution.samples <= iterations


@needs_ompl
@pytest.mark.parametrize("name", ["ompl:RRT", "ompl:RRTConnect", "ompl:AORRTC"])
def test_planners_without_an_iteration_count_stay_within_the_budget(name):
    result = run(WORLD_A, name, 0, Budget(3, 30.0))
    assert result.samples <= 3


@needs_ompl
@pytest.mark.parametrize("name", OPTIMISING)
def test_the_first_solution_budget_stops_at_the_first_path(name):
    for seed in range(3):
        result = run(WORLD_A, name, seed, Budget(20000, 30.0, first_solution=True))
        assert result.solved
        assert result.first_solution.samples == result.samples
        assert result.first_solution.length_m == pytest.approx(result.length_m)
        assert len(result.history) == 1


@needs_ompl
@pytest.mark.parametrize("name", OPTIMISING)
def test_a_time_budget_runs_its_time_and_improves_monotonically(name):
    result = run(WORLD_A, name, 0, Budget(None, 0.3))
    assert result.solved
    assert 0.3 <= result.time_s < 0.3 + 2.0  # the check ends the run; one iteration may overrun
    lengths = [length for _, _, length in result.history]
    assert all(b < a for a, b in zip(lengths, lengths[1:]))
    assert result.length_m == pytest.approx(lengths[-1])
    assert result.first_solution.length_m == lengths[0] >= result.length_m


@needs_ompl
def test_an_invalid_start_is_reported_as_for_every_preset():
    world = dataclasses.replace(random_world(np.random.default_rng(7)), margin=50.0)
    result = run(world, "ompl:RRTstar", 0, Budget(50, 5.0))
    assert result.status is PlannerStatus.INVALID_START and not result.solved


@needs_ompl
def test_bench_records_are_the_same_on_one_worker_and_on_two():
    budgets = (BenchBudget.of(Budget(120, 10.0)),)

    def records(workers):
        config = BenchConfig(
            worlds=(str(ROOT / "envs" / "C.yaml"),),
            planners=("ompl:RRTstar", "ompl:AORRTC", "ompl:BITstar"),
            budgets=budgets,
            runs=3,
            workers=workers,
        )
        return [
            {k: v for k, v in r.to_dict().items() if "time" not in k and k != "history"}
            | {"history": [(h[0], h[2]) for h in r.history]}
            for r in run_bench(config).records
        ]

    assert records(1) == records(2)


def _cli(args, block_ompl=False):
    script = textwrap.dedent(
        f"""
        import sys
        if {block_ompl!r}:
            class Block:
                def find_spec(self, name, path=None, target=None):
                    if name.split(".")[0] == "ompl":
                        raise ModuleNotFoundError(name)
            sys.meta_path.insert(0, Block())
        from uavplan.cli import main
        sys.argv = ["uavplan", *{args!r}]
        main()
        """
    )
    return subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, timeout=120
    )


def test_without_the_extra_one_line_says_how_to_install_it():
    for args in (
        ["plan", "envs/A.yaml", "--planner", "ompl:RRTstar"],
        ["bench", "envs/A.yaml", "--planners", "baifr,ompl:BITstar", "--runs", "1"],
    ):
        done = _cli(args, block_ompl=True)
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and "pip install 'uavplan[ompl]'" in lines[0], done.stderr
    listed = _cli(["planners"], block_ompl=True)
    assert listed.returncode == 0
    assert "ompl:RRTstar" in listed.stdout and "uavplan[ompl]" in listed.stdout


@needs_ompl
def test_the_whole_chain_to_a_plan_file_and_no_noise_on_stderr(tmp_path):
    target = tmp_path / "ompl.plan"
    done = _cli(["plan", "envs/A.yaml", "-p", "ompl:RRTConnect", "--seed", "2", "-o", str(target)])
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # no nanobind "leaked instances" report
    assert '"fileType": "Plan"' in target.read_text()


@pytest.mark.parametrize("seed", range(4))
def test_a_path_ompl_returns_counts_only_if_it_joins_start_to_goal_through_free_space(seed):
    # AORRTC on large worlds has reported a best cost and handed back a 2-point, 0-length
    # path; the wrapper must not call that solved.
    from uavplan.planning.ompl_planner import _path_flaw

    world = random_world(np.random.default_rng(5100 + seed))
    straight = np.array([world.start, world.goal])
    through_free = world.segment_checker.free(straight[:1], straight[1:])[0]
    assert (_path_flaw(world, straight) is None) == through_free
    assert "points" in _path_flaw(world, straight[:1])
    assert "not at the start" in _path_flaw(world, np.array([world.goal, world.goal]))
    assert "not at the goal" in _path_flaw(world, np.array([world.start, world.start]))
    if world.segment_checker.obstacle_count:
        centre = world.segment_checker.bound_centers[0]
        detour = np.array([world.start, centre, world.goal])
        assert "is not free" in _path_flaw(world, detour)

"""A tiny real benchmark: seeds, records, workers, the JSON file and the command line."""

from __future__ import annotations

import json

import pytest
from support import make_app
from typer.testing import CliRunner

from uavplan.bench.runner import BenchBudget, BenchConfig, RunRecord, run_bench
from uavplan.commands import bench as bench_command
from uavplan.errors import EXIT_BAD_INPUT, InputError
from uavplan.planning.planner import plan
from uavplan.planning.presets import PlannerParameters, get_preset
from uavplan.planning.problem import Budget
from uavplan.world import load_world

# The quantities a run's seed determines (times are not among them).
DETERMINED = (
    "world",
    "planner",
    "seed",
    "run",
    "budget",
    "success",
    "first_samples",
    "first_length_m",
    "length_m",
    "samples",
    "nodes",
    "path_points",
)


def invoke(*args):
    return CliRunner().invoke(make_app(bench_command), [str(a) for a in args])


def test_every_run_is_recorded_with_its_seed(tiny_bench):
    records = tiny_bench.records
    assert len(records) == 2 * 2 * 2  # budgets × planners × runs
    assert [(r.budget, r.planner, r.run, r.seed) for r in records[:4]] == [
        ("first solution", "baifr", 0, 5),
        ("first solution", "baifr", 1, 6),
        ("first solution", "bi-rrt-star", 0, 5),
        ("first solution", "bi-rrt-star", 1, 6),
    ]
    for r in records:
        assert r.world_name == "B" and r.success and r.status == "solved"
        assert r.length_m > 0 and r.time_s > 0 and r.first_time_s <= r.time_s
        if r.budget_first_solution:
            assert r.first_length_m == pytest.approx(r.length_m) and r.first_samples == r.samples
        else:
            assert r.samples == 60 and r.length_m <= r.first_length_m + 1e-9
        assert r.history and r.history[-1][2] == pytest.approx(r.length_m)


def test_a_run_replays_alone_with_its_seed(tiny_bench, world_b):
    run = next(r for r in tiny_bench.records if r.planner == "baifr" and r.run == 1)
    result, _ = plan(
        load_world(world_b),
        get_preset("baifr"),
        PlannerParameters(),
        Budget(20000, 30.0, True),
        run.seed,
    )
    assert (result.samples, result.length_m, result.nodes) == (run.samples, run.length_m, run.nodes)


def test_two_worker_processes_measure_what_one_does(tiny_bench, world_b):
    config = BenchConfig(
        worlds=(world_b,),
        planners=("baifr", "bi-rrt-star"),
        budgets=tiny_bench.config.budgets,
        runs=2,
        seed=5,
        workers=2,
    )
    seen = []
    parallel = run_bench(config, on_progress=lambda done, total: seen.append((done, total)))
    assert [_determined(r) for r in parallel.records] == [
        _determined(r) for r in tiny_bench.records
    ]
    assert seen[0] == (0, 8) and seen[-1] == (8, 8)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def _determined(record):
    return tuple(getattr(record, name) for name in DETERMINED)


def test_json_record_keys(tiny_bench):
    data = json.loads(json.dumps([r.to_dict() for r in tiny_bench.records], allow_nan=False))
    first = data[0]
    assert first["schema"] == 1
    assert set(first) == {
        "schema",
        "world",
        "world_name",
        "planner",
        "seed",
        "run",
        "budget",
        "success",
        "status",
        "first_time_s",
        "first_samples",
        "first_length_m",
        "length_m",
        "time_s",
        "samples",
        "nodes",
        "path_points",
        "history",
    }
    assert first["budget"] == {
        "label": "first solution",
        "iterations": 20000,
        "time_s": 30.0,
        "first_solution": True,
    }
    assert set(first["history"][0]) == {"samples", "time_s", "length_m"}


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"planners": ()}, "--planners"),
        ({"planners": ("baifr", "nope")}, "unknown planner 'nope'"),
        ({"planners": ("baifr", "baifr")}, "named twice"),
        ({"runs": 0}, "--runs"),
        ({"workers": 0}, "--workers"),
        ({"budgets": ()}, "budget"),
    ],
)
def test_bad_configurations_are_input_errors(world_b, changes, message):
    settings = {
        "worlds": (world_b,),
        "planners": ("baifr",),
        "budgets": (BenchBudget.of(Budget(10, 1.0, False)),),
        **changes,
    }
    with pytest.raises(InputError, match=message):
        BenchConfig(**settings)


def test_cli_prints_table_2_and_writes_the_json_records(world_b, tmp_path):
    out = tmp_path / "runs.json"
    result = invoke(
        "bench",
        world_b,
        "--planners",
        "baifr,bi-rrt-star",
        "--runs",
        "2",
        "--workers",
        "1",
        "--seed",
        "3",
        "--json",
        out,
    )
    assert result.exit_code == 0, result.output
    assert "Path length (m)" in result.stdout and "Running time (ms)" in result.stdout
    assert "relative to bi-rrt-star" in result.stdout
    assert "8 runs" not in result.stdout and "4 runs in" in result.stdout
    assert result.stderr == ""  # no progress bar without a terminal
    records = json.loads(out.read_text())
    assert [(r["planner"], r["seed"]) for r in records] == [
        ("baifr", 3),
        ("baifr", 4),
        ("bi-rrt-star", 3),
        ("bi-rrt-star", 4),
    ]


def test_cli_iteration_budgets_print_one_table_3(world_b):
    result = invoke(
        "bench",
        world_b,
        "--planners",
        "bi-rrt-star,baifr",
        "--runs",
        "1",
        "--workers",
        "1",
        "--iterations",
        "30, 40",
        "--against",
        "baifr",
    )
    assert result.exit_code == 0, result.output
    assert "Avg length (m)" in result.stdout and "Path length (m)" not in result.stdout
    assert "30 iterations" in result.stdout and "40 iterations" in result.stdout
    assert "relative to baifr" in result.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--planners", "baifr,wat"], "unknown planner 'wat'"),
        (["--against", "rrt-star", "--planners", "baifr"], "--against"),
        (["--iterations", "100,x"], "--iterations"),
        (["--iterations", "0"], "--iterations"),
        (["--iterations", "100,100"], "twice"),
        (["--time", "-1"], "--time"),
        (["--runs", "0"], "--runs"),
        (["--plot", "chart.bmp"], "--plot"),
        (["--json", "no/such/folder/x.json"], "--json"),
    ],
)
def test_cli_bad_options_exit_2_with_one_line(world_b, args, message):
    result = invoke("bench", world_b, "--workers", "1", "--runs", "1", *args)
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]


def test_cli_unknown_world_file_exits_2(tmp_path):
    result = invoke("bench", tmp_path / "missing.yaml", "--workers", "1")
    assert result.exit_code == EXIT_BAD_INPUT and "no such file" in result.stderr


def test_a_run_that_raises_is_a_failed_run_not_a_crash(tiny_bench, monkeypatch):
    from uavplan.bench import runner

    def plan_failing_on_seed_6(world, preset, params, budget, seed, setup):
        if seed == 6 and budget.iterations == 60:  # warm-up runs use seed 0
            raise ValueError("boom")
        return plan(world, preset, params, budget, seed, setup)

    monkeypatch.setattr(runner, "plan", plan_failing_on_seed_6)
    result = run_bench(tiny_bench.config)
    failed = [r for r in result.records if not r.success]
    assert [(r.planner, r.seed, r.budget) for r in failed] == [
        ("baifr", 6, "60 iterations"),
        ("bi-rrt-star", 6, "60 iterations"),
    ]
    assert all(r.status == "error: ValueError: boom" and r.length_m is None for r in failed)
    ok = [_determined(r) for r in result.records if r.success]
    assert ok == [
        _determined(r) for r in tiny_bench.records if (r.seed, r.budget) != (6, "60 iterations")
    ]


def test_records_round_trip_with_or_without_their_schema(tiny_bench):
    # Records written before the "schema" key (older --resume files) still read back.
    for record in tiny_bench.records:
        data = json.loads(json.dumps(record.to_dict()))
        assert RunRecord.from_dict(data) == record
        del data["schema"]
        assert RunRecord.from_dict(data) == record

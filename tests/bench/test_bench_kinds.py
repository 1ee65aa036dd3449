"""Benchmarks on generated worlds (issue 10): worlds given as data, `bench --generate`, and the
per-kind summary of per-world ratios to the reference planner."""

from __future__ import annotations

import dataclasses
import math

import pytest
from support import make_app
from typer.testing import CliRunner

from uavplan.bench.runner import BenchBudget, BenchConfig, RunRecord, load_bench_worlds, run_bench
from uavplan.bench.tables import Stat, format_kind_summaries, kind_rows, summarize
from uavplan.commands import bench as bench_command
from uavplan.errors import InputError
from uavplan.planning.problem import Budget
from uavplan.worldgen import generate_world


def record(world, planner, run, time_ms, samples=None, length=None):
    """A first-solution run on ``world``; ``time_ms`` None means it failed."""
    ok = time_ms is not None
    samples = samples if samples is not None else (None if not ok else int(time_ms))
    length = length if length is not None else (None if not ok else 10.0)
    return RunRecord(
        world=world,
        world_name=world,
        planner=planner,
        seed=run,
        run=run,
        budget="first solution",
        budget_iterations=20000,
        budget_time_s=30.0,
        budget_first_solution=True,
        success=ok,
        status="solved" if ok else "no path within the budget",
        first_time_s=time_ms / 1e3 if ok else None,
        first_samples=samples,
        first_length_m=length,
        length_m=length,
        time_s=time_ms / 1e3 if ok else 30.0,
        samples=samples if ok else 20000,
        nodes=1,
        path_points=3 if ok else 0,
    )


@pytest.fixture
def corpus():
    return [
        # w1: p's median time 4 ms against ref's 8 ms (0.5); a slow run does not move a median
        record("w1", "p", 0, 2.0, length=9.0),
        record("w1", "p", 1, 4.0, length=9.0),
        record("w1", "p", 2, 100.0, length=12.0),
        record("w1", "ref", 0, 8.0),
        record("w1", "ref", 1, 8.0),
        # w2: level with the reference (1.0)
        record("w2", "p", 0, 3.0),
        record("w2", "ref", 0, 3.0),
        # w3: p never solves it (an infinite ratio, the worst world)
        record("w3", "p", 0, None),
        record("w3", "ref", 0, 5.0),
        # w4: the reference never solves it: no ratio, but p's success counts
        record("w4", "p", 0, 7.0),
        record("w4", "ref", 0, None),
        # another kind
        record("v1", "p", 0, 30.0),
        record("v1", "ref", 0, 10.0),
    ]


KINDS = {"w1": "k", "w2": "k", "w3": "k", "w4": "k", "v1": "other"}


def test_stat_median_over_finite_values():
    assert Stat.of([5.0, 1.0, None, 100.0, math.inf, 2.0]).median == 3.5


def test_kind_rows_take_the_median_of_per_world_ratios_and_name_the_worst(corpus):
    rows = {(r.kind, r.planner): r for r in kind_rows(summarize(corpus), KINDS, "ref")}
    mine = rows[("k", "p")]
    assert (mine.worlds, mine.runs, mine.successes) == (4, 6, 5)
    assert mine.time.worlds == 3  # w4 has no ratio: the reference never solved it
    assert mine.time.median == pytest.approx(1.0)  # median of 0.5, 1.0, inf
    assert math.isinf(mine.time.worst) and mine.time.worst_world == "w3"
    assert mine.time.above == 1  # w3 alone: w1 is faster (0.5), w2 level (1.0)
    assert mine.samples.median == pytest.approx(1.0)
    # Length is the mean over runs: (9 + 9 + 12) / 3 = 10 against 10 on w1.
    assert mine.length.median == pytest.approx(1.0)
    assert rows[("other", "p")].time.median == pytest.approx(3.0)
    assert rows[("other", "p")].time.worst_world == "v1"
    reference = rows[("k", "ref")]
    assert (reference.runs, reference.successes) == (5, 4) and reference.time.median is None


def test_kind_summary_prints_one_table_per_kind(corpus):
    text = format_kind_summaries(summarize(corpus), KINDS, "ref")
    assert "Kind k — 4 worlds, first solution" in text and "Kind other — 1 world," in text
    assert "never solved (w3)" in text and "3.00 (v1)" in text
    assert "5/6 (83%)" in text
    assert "1 of 3" in text and "1 of 1" in text  # k: slower on w3 alone; other: on v1


def test_worlds_given_as_data_run_alike_in_one_process_and_in_two():
    generated = generate_world("paper", 4)
    config = BenchConfig(
        worlds=(generated.name,),
        planners=("bi-rrt-star",),
        budgets=(BenchBudget.of(Budget(20000, 30.0, True)),),
        runs=2,
        seed=7,
        workers=1,
    )
    one = run_bench(config, worlds={generated.name: generated.world})
    two = run_bench(
        dataclasses.replace(config, workers=2), worlds={generated.name: generated.world}
    )
    assert [r.world_name for r in one.records] == [generated.name] * 2
    for a, b in zip(one.records, two.records):
        assert (a.seed, a.success, a.first_samples, a.first_length_m) == (
            b.seed,
            b.success,
            b.first_samples,
            b.first_length_m,
        )
    with pytest.raises(InputError, match="does not name"):
        load_bench_worlds(config, {"elsewhere": generated.world})


def invoke(*args):
    return CliRunner().invoke(make_app(bench_command), [str(a) for a in args])


def test_cli_generate_prints_the_per_world_tables_and_a_summary_per_kind():
    result = invoke(
        "bench",
        "--generate",
        "paper:2,clutter:1",
        "--seed",
        "1000",
        "--planners",
        "bi-rrt-star,rrt-star",
        "--runs",
        "1",
        "--workers",
        "1",
    )
    assert result.exit_code == 0, result.output
    for name in ("paper-1000", "paper-1001", "clutter-1000"):
        assert f"Environment {name} — first path" in result.stdout
    assert "Kind paper — 2 worlds, first solution" in result.stdout
    assert "Kind clutter — 1 world, first solution" in result.stdout
    assert "6 runs in" in result.stdout


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("moon:3", "unknown world kind 'moon'"),
        ("paper", "give KIND:COUNT"),
        ("paper:0", "give KIND:COUNT"),
        ("paper:2,paper:1", "given twice"),
        (",", "at least one"),
    ],
)
def test_cli_bad_generate_exits_2_with_one_line(spec, message):
    result = invoke("bench", "--generate", spec, "--runs", "1")
    assert result.exit_code == 2, result.output
    assert message in result.output and "--generate" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_cli_without_worlds_or_generate_exits_2():
    result = invoke("bench", "--runs", "1")
    assert result.exit_code == 2 and "--generate" in result.output

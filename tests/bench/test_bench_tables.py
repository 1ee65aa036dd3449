"""The statistics and the paper's table formats, on synthetic run records."""

from __future__ import annotations

import math

import pytest

from uavplan.bench.runner import RunRecord
from uavplan.bench.tables import (
    MINUS,
    Stat,
    format_budget_table,
    format_first_path_table,
    format_percent,
    format_tables,
    relative_change,
    summarize,
)


def record(
    planner, run, length, time_ms, samples, budget="first solution", nodes=None, world="w.yaml"
):
    """A synthetic run: ``length`` None means the run failed."""
    first = budget == "first solution"
    ok = length is not None
    return RunRecord(
        world=world,
        world_name="W",
        planner=planner,
        seed=100 + run,
        run=run,
        budget=budget,
        budget_iterations=20000 if first else int(budget.split()[0]),
        budget_time_s=30.0,
        budget_first_solution=first,
        success=ok,
        status="solved" if ok else "no path within the budget",
        first_time_s=time_ms / 1e3 if ok else None,
        first_samples=samples if ok else None,
        first_length_m=length if ok and first else (length + 1.0 if ok else None),
        length_m=length,
        time_s=time_ms / 1e3 if first or ok else 0.5,
        samples=samples,
        nodes=samples if nodes is None else nodes,
        path_points=5 if ok else 0,
    )


@pytest.fixture
def first_path_records():
    return [
        # "fast": three successes and a failure (excluded from every statistic but success)
        record("fast", 0, 10.0, 4.0, 30),
        record("fast", 1, 12.0, 6.0, 40),
        record("fast", 2, 14.0, 8.0, 50),
        record("fast", 3, None, 900.0, 20000),
        # the reference: averages 20 m, 10 ms, 80 samples
        record("ref", 0, 18.0, 5.0, 60),
        record("ref", 1, 22.0, 15.0, 100),
        # slower than the reference
        record("slow", 0, 22.0, 12.0, 88),
        record("slow", 1, 22.0, 12.0, 88),
    ]


def test_stat_max_average_min_over_finite_values():
    stat = Stat.of([3.0, None, 1.0, math.inf, 2.0])
    assert (stat.maximum, stat.average, stat.minimum, stat.count) == (3.0, 2.0, 1.0, 3)
    assert Stat.of([None, None]) is None


def test_summary_excludes_failed_runs_but_counts_them_in_the_success_rate(first_path_records):
    summary = summarize(first_path_records)
    fast = summary.row("w.yaml", "first solution", "fast")
    assert (fast.runs, fast.successes, fast.success_rate) == (4, 3, 0.75)
    assert (fast.length_m.maximum, fast.length_m.average, fast.length_m.minimum) == (
        14.0,
        12.0,
        10.0,
    )
    assert fast.time_ms.average == pytest.approx(6.0)
    assert (fast.samples.maximum, fast.samples.minimum) == (50, 30)  # not the failed 20000
    assert summary.planners == ("fast", "ref", "slow")
    assert fast.seeds == (100, 101, 102, 103)


def test_relative_change_and_its_signs():
    assert relative_change(14.968, 16.896) == pytest.approx(-0.1141, abs=1e-4)
    assert format_percent(relative_change(14.968, 16.896)) == f"{MINUS}11.4%"
    assert format_percent(0.03) == "+3.0%"
    assert format_percent(0.0) == "0.0%"
    assert format_percent(-0.00001) == "0.0%"  # no "−0.0%"
    assert format_percent(None) == "n/a"
    assert relative_change(1.0, 0.0) is None and relative_change(None, 1.0) is None


def test_table_2_layout_values_and_changes(first_path_records):
    text = format_first_path_table(summarize(first_path_records), "w.yaml", "first solution", "ref")
    lines = text.splitlines()
    assert lines[0].startswith("Environment W (w.yaml) — first path, 2–4 runs per planner")
    assert "changes relative to ref" in lines[0]
    assert "Path length (m)" in lines[1] and "Running time (ms)" in lines[1]
    assert "Sampling points" in lines[1] and "Success" in lines[1]
    assert "Per sample (µs)" in lines[1]
    assert lines[2].split() == ["Algorithm"] + ["Max", "Average", "Min"] * 3 + ["Average", "rate"]
    fast = next(line for line in lines if line.startswith("fast "))
    assert fast.split() == [
        "fast",
        "14.000",
        "12.000",
        "10.000",
        "8.0",
        "6.0",
        "4.0",
        "50",
        "40.0",
        "30",
        "148",  # (4/30 + 6/40 + 8/50) ms / 3 per sample: the failed run is not counted
        "3/4",
        "(75%)",
    ]
    # averages: fast 12 m vs 20 m, 6 ms vs 10 ms, 40 vs 80 samples; slow 22 m, 12 ms, 88 samples
    changes = text.split("relative to ref:")[1].splitlines()
    fast_change = next(line for line in changes if line.startswith("fast"))
    slow_change = next(line for line in changes if line.startswith("slow"))
    assert fast_change.split()[1:] == [f"{MINUS}40.0%", f"{MINUS}40.0%", f"{MINUS}50.0%"]
    assert slow_change.split()[1:] == ["+10.0%", "+20.0%", "+10.0%"]
    assert not any(line.startswith("ref") for line in changes)  # no change against itself


def test_table_2_without_a_reference_has_no_changes(first_path_records):
    text = format_first_path_table(summarize(first_path_records), "w.yaml", "first solution", None)
    assert "relative" not in text and "%)" in text  # only the success rates


def test_a_planner_that_never_succeeds_shows_dashes_and_na():
    records = [record("ref", 0, 10.0, 1.0, 5), record("never", 0, None, 50.0, 20000)]
    text = format_first_path_table(summarize(records), "w.yaml", "first solution", "ref")
    never = next(line for line in text.splitlines() if line.startswith("never "))
    assert never.split()[1:10] == ["—"] * 9 and never.endswith("0/1 (0%)")
    assert "n/a" in text.split("relative to ref:")[1]


def test_tables_3_4_one_row_per_budget_and_planner():
    records = []
    for budget, scale in (("100 iterations", 1.0), ("200 iterations", 2.0)):
        n = int(budget.split()[0])
        records += [
            record("ref", 0, 16.0, 50.0 * scale, n, budget, nodes=90),
            record("ref", 1, 16.0, 50.0 * scale, n, budget, nodes=90),
            record("baifr", 0, 14.0, 25.0 * scale, n, budget, nodes=45),
            record("baifr", 1, None, 0.0, n, budget, nodes=10),
        ]
    summary = summarize(records)
    text = format_budget_table(summary, "w.yaml", ["100 iterations", "200 iterations"], "ref")
    lines = text.splitlines()
    assert lines[0].startswith("Environment W (w.yaml) — fixed budgets, 2 runs per planner")
    assert lines[1].split("  ")[0] == "Budget"
    for heading in ("Avg length (m)", "Avg time (ms)", "Avg samples", "Avg nodes", "Success"):
        assert heading in lines[1]
    body = lines[2:]
    assert len(body) == 4
    assert body[0].startswith("100 iterations") and body[2].startswith("200 iterations")
    assert body[1].startswith(" ") and body[3].startswith(" ")  # the budget printed once
    cells = [c.strip() for c in body[0].split("  ") if c.strip()]
    assert cells == [
        "100 iterations",
        "ref",
        "16.000",
        "50.0",
        "100.0",
        "90.0",
        "500",
        "2/2 (100%)",
    ]
    cells = [c.strip() for c in body[1].split("  ") if c.strip()]
    assert cells == [
        "baifr",
        f"14.000 ({MINUS}12.5%)",
        f"25.0 ({MINUS}50.0%)",
        "100.0 (0.0%)",
        f"45.0 ({MINUS}50.0%)",
        f"250 ({MINUS}50.0%)",
        "1/2 (50%)",
    ]
    # the whole report: every world, the fixed budgets together
    assert format_tables(summary, "ref") == text


def test_first_and_fixed_budgets_of_two_worlds_each_get_their_tables():
    records = [
        record("ref", 0, 16.0, 5.0, 40, world="a.yaml"),
        record("ref", 0, 15.0, 50.0, 100, "100 iterations", world="a.yaml"),
        record("ref", 0, 17.0, 5.0, 40, world="b.yaml"),
    ]
    text = format_tables(summarize(records), "ref")
    assert text.count("Environment W (a.yaml)") == 2 and text.count("Environment W (b.yaml)") == 1
    assert text.count("Path length (m)") == 2 and text.count("Avg length (m)") == 1

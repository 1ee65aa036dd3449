"""The OMPL benchmark log, read back the way ompl_benchmark_statistics.py reads it."""

from __future__ import annotations

import io
import math

import pytest
from ompl_log_reader import read_benchmark_log

from uavplan.bench.ompl_log import (
    OMPL_STATUSES,
    experiment_name,
    ompl_log_paths,
    ompl_log_text,
    write_ompl_logs,
)


def parse(text: str):
    return read_benchmark_log(io.StringIO(text))


@pytest.mark.parametrize("budget", ["first solution", "60 iterations"])
def test_the_log_parses_and_holds_every_run(tiny_bench, world_b, budget):
    log = parse(ompl_log_text(tiny_bench, world_b, budget))
    experiment = log.experiment
    assert experiment["name"] == experiment_name("B", budget)
    assert experiment["version"] == "uavplan 0.1.0"
    assert experiment["seed"] == "5" and experiment["runcount"] == 2
    assert experiment["timelimit"] == 30.0 and experiment["memorylimit"] == 0.0
    assert "envs/B.yaml" in experiment["setup"] and budget in experiment["setup"]
    assert experiment["cpuinfo"].strip()
    assert log.planners == ["geometric_baifr", "geometric_bi-rrt-star"]
    assert log.enum("status") == list(OMPL_STATUSES)
    for planner in ("baifr", "bi-rrt-star"):
        records = [r for r in tiny_bench.records if r.planner == planner and r.budget == budget]
        runs = log.runs(f"geometric_{planner}")
        assert len(runs) == len(records) == 2
        for row, record in zip(runs, records, strict=True):
            assert row["seed"] == record.seed
            assert row["solved"] == 1 and OMPL_STATUSES[row["status"]] == "Exact solution"
            assert row["solution_length"] == pytest.approx(record.length_m, rel=1e-12)
            assert row["time"] == pytest.approx(record.time_s, rel=1e-12)
            assert row["iterations"] == record.samples and row["graph_states"] == record.nodes
            assert row["first_solution_time"] == pytest.approx(record.first_time_s, rel=1e-12)
            assert row["first_solution_iterations"] == record.first_samples
            assert row["solution_segments"] == record.path_points - 1
            progress = log.progress(row["id"])
            assert [p["iterations"] for p in progress] == [h[0] for h in record.history]
            assert progress[-1]["best_cost"] == pytest.approx(record.length_m, rel=1e-12)
    total = sum(r.time_s for r in tiny_bench.records if r.budget == budget)
    assert experiment["totaltime"] == pytest.approx(total)


def test_a_failed_run_has_empty_values_and_the_timeout_status(tiny_bench, world_b):
    records = list(tiny_bench.records)
    failed = records[0].__class__(
        **{
            **records[0].__dict__,
            "success": False,
            "status": "no path within the budget",
            "first_time_s": None,
            "first_samples": None,
            "first_length_m": None,
            "length_m": None,
            "path_points": 0,
            "history": (),
        }
    )
    result = tiny_bench.__class__(**{**tiny_bench.__dict__, "records": (failed, *records[1:])})
    row = parse(ompl_log_text(result, world_b, "first solution")).runs("geometric_baifr")[0]
    assert row["solved"] == 0 and OMPL_STATUSES[row["status"]] == "Timeout"
    for column in ("solution_length", "first_solution_time", "solution_segments"):
        assert row[column] is None
    assert not math.isnan(row["time"])


def test_one_file_per_world_and_budget(tiny_bench, tmp_path):
    paths = ompl_log_paths(tiny_bench, tmp_path / "bench.log")
    assert [p.name for p, _, _ in paths] == [
        "bench.B.first_solution.log",
        "bench.B.60_iterations.log",
    ]
    written = write_ompl_logs(tiny_bench, tmp_path / "bench.log")
    assert written == [p for p, _, _ in paths]
    for path in written:
        parse(path.read_text(encoding="utf-8"))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)


def test_a_single_experiment_goes_to_the_file_named(tiny_bench, tmp_path):
    config = tiny_bench.config.__class__(
        **{**tiny_bench.config.__dict__, "budgets": tiny_bench.config.budgets[:1]}
    )
    result = tiny_bench.__class__(**{**tiny_bench.__dict__, "config": config})
    assert [p for p, _, _ in ompl_log_paths(result, tmp_path / "x.log")] == [tmp_path / "x.log"]

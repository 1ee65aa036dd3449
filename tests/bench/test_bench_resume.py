"""bench --resume: records kept as they arrive; a second invocation runs only what is missing."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest
from support import make_app
from typer.testing import CliRunner

from uavplan.bench.resume import run_resumable
from uavplan.bench.runner import BenchBudget, BenchConfig, RunRecord, run_bench
from uavplan.commands import bench as bench_command
from uavplan.errors import EXIT_BAD_INPUT, InputError
from uavplan.planning.problem import Budget
from uavplan.world import load_world


class Interrupted(Exception):
    """Stands for Ctrl-C: raised from the progress callback after some runs."""


def determined(record):
    data = record.to_dict()
    return {k: v for k, v in data.items() if k not in ("time_s", "first_time_s", "history")}


def interrupt_after(count):
    def on_progress(done, total):
        if done >= count:
            raise Interrupted

    return on_progress


def log_lines(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.mark.parametrize("workers", [1, 2])
def test_resume_after_an_interruption_completes_without_repeats(tiny_bench, tmp_path, workers):
    config = BenchConfig(**{**tiny_bench.config.__dict__, "workers": workers})
    path = tmp_path / "runs.jsonl"
    with pytest.raises(Interrupted):
        run_resumable(config, path, on_progress=interrupt_after(3))
    kept = log_lines(path)[1:]
    assert len(kept) == 3  # each record was on disk as soon as it arrived
    result = run_resumable(config, path)
    assert result.resumed == 3
    assert [determined(r) for r in result.records] == [determined(r) for r in tiny_bench.records]
    records = log_lines(path)[1:]
    assert records[:3] == kept  # the finished runs were not run again...
    keys = [(r["world"], r["budget"]["label"], r["planner"], r["run"]) for r in records]
    assert len(keys) == len(set(keys)) == 8  # ...and each missing one ran once
    again = run_resumable(config, path)  # all done: nothing runs
    assert again.resumed == 8 and len(log_lines(path)) == 9


def test_a_record_cut_off_mid_line_is_run_again(tiny_bench, tmp_path):
    path = tmp_path / "runs.jsonl"
    with pytest.raises(Interrupted):
        run_resumable(tiny_bench.config, path, on_progress=interrupt_after(2))
    text = path.read_text()
    path.write_text(text + text.splitlines()[-1][:40])  # killed while writing a third record
    result = run_resumable(tiny_bench.config, path)
    assert result.resumed == 2
    assert [determined(r) for r in result.records] == [determined(r) for r in tiny_bench.records]
    assert len(log_lines(path)) == 9


@pytest.mark.parametrize(
    ("changes", "field"),
    [({"runs": 3}, "runs"), ({"seed": 6}, "seed"), ({"planners": ("baifr",)}, "planners")],
)
def test_a_file_of_another_benchmark_is_refused(tiny_bench, tmp_path, changes, field):
    path = tmp_path / "runs.jsonl"
    with pytest.raises(Interrupted):
        run_resumable(tiny_bench.config, path, on_progress=interrupt_after(1))
    other = BenchConfig(**{**tiny_bench.config.__dict__, **changes})
    with pytest.raises(InputError, match=f"another benchmark \\({field}[ ,]"):
        run_resumable(other, path)


@pytest.mark.parametrize("text", ["not json\n", '{"format": "x"}\n', "[1, 2]\n"])
def test_a_file_that_is_not_a_resume_file_is_refused(tiny_bench, tmp_path, text):
    path = tmp_path / "runs.jsonl"
    path.write_text(text)
    with pytest.raises(InputError, match="not a bench --resume file"):
        run_resumable(tiny_bench.config, path)
    assert path.read_text() == text  # left as it was


def test_a_world_given_as_data_makes_the_records_of_its_file(tiny_bench, world_b):
    config = BenchConfig(**{**tiny_bench.config.__dict__, "worlds": ("generated B",)})
    result = run_bench(config, worlds={"generated B": load_world(world_b)})
    for ours, theirs in zip(result.records, tiny_bench.records):
        assert ours.world == "generated B" and ours.world_name == "B"
        assert {**determined(ours), "world": theirs.world} == determined(theirs)


def test_cli_resume_twice_runs_nothing_the_second_time(world_b, tmp_path):
    path = tmp_path / "runs.jsonl"
    args = ["bench", world_b, "-p", "baifr", "-r", "2", "-j", "1", "--resume", str(path)]
    first = CliRunner().invoke(make_app(bench_command), args)
    assert first.exit_code == 0, first.output
    assert "2 runs in" in first.stdout and "more from" not in first.stdout
    second = CliRunner().invoke(make_app(bench_command), args)
    assert second.exit_code == 0, second.output
    assert "0 runs in" in second.stdout and f"2 more from {path}" in second.stdout
    assert "Path length" in second.stdout and "2/2 (100%)" in second.stdout  # all the runs
    changed = [*args[:5], "3", *args[6:]]
    refused = CliRunner().invoke(make_app(bench_command), changed)
    assert refused.exit_code == EXIT_BAD_INPUT and "runs differ" in refused.stderr


def test_a_killed_benchmark_process_is_completed_by_its_resume_file(world_b, tmp_path):
    """The real thing: `uavplan bench --resume` killed (SIGKILL) mid-run, then run again."""
    path = tmp_path / "runs.jsonl"
    args = [world_b, "-p", "baifr,bi-rrt-star", "-r", "6", "-n", "200", "-j", "1", "--seed", "2"]
    command = [sys.executable, "-m", "uavplan", "bench", *args, "--resume", str(path)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not (path.exists() and path.read_text().count("\n") >= 4):  # header + 3 records
            assert process.poll() is None and time.monotonic() < deadline, "no records written"
            time.sleep(0.005)
    finally:
        process.kill()
        process.wait()
    kept = log_lines(path)[1:]
    assert 3 <= len(kept) < 12
    out = tmp_path / "all.json"
    again = CliRunner().invoke(
        make_app(bench_command), ["bench", *args, "--resume", str(path), "--json", str(out)]
    )
    assert again.exit_code == 0, again.output
    assert f"{12 - len(kept)} runs in" in again.stdout
    assert f"{len(kept)} more from {path}" in again.stdout
    records = log_lines(path)[1:]
    assert records[: len(kept)] == kept and len(records) == 12
    reference = run_bench(
        BenchConfig(
            worlds=(world_b,),
            planners=("baifr", "bi-rrt-star"),
            budgets=(BenchBudget.of(Budget(200, 30.0, False)),),
            runs=6,
            seed=2,
            workers=1,
        )
    )
    assert [determined(RunRecord.from_dict(r)) for r in json.loads(out.read_text())] == [
        determined(r) for r in reference.records
    ]

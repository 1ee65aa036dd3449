"""bench on a Dask cluster: a real LocalCluster (two worker processes) started once here."""

from __future__ import annotations

import json
import logging
import os
import signal
import sys

import pytest
from support import make_app
from typer.testing import CliRunner

distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")

from uavplan.bench.cluster import LOCAL_CLUSTER_CONFIG, DaskRuns, parse_scheduler  # noqa: E402
from uavplan.bench.runner import BenchBudget, BenchConfig, run_bench  # noqa: E402
from uavplan.commands import bench as bench_command  # noqa: E402
from uavplan.errors import EXIT_BAD_INPUT, InputError  # noqa: E402
from uavplan.planning.problem import Budget  # noqa: E402

# Every field of a record but the times (and the history's times).
TIMES = ("time_s", "first_time_s")


def determined(record):
    data = record if isinstance(record, dict) else record.to_dict()
    kept = {k: v for k, v in data.items() if k not in TIMES and k != "history"}
    kept["history"] = [(h["samples"], h["length_m"]) for h in data["history"]]
    return kept


@pytest.fixture(scope="module")
def client():
    """Two worker processes, made as ``--scheduler local:2`` makes them."""
    with (
        dask.config.set(LOCAL_CLUSTER_CONFIG),
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def test_cluster_records_equal_local_records_but_times(client, tiny_bench):
    seen = []
    result = run_bench(
        tiny_bench.config,
        on_progress=lambda done, total: seen.append((done, total)),
        executor=DaskRuns(client),
    )
    assert [determined(r) for r in result.records] == [determined(r) for r in tiny_bench.records]
    assert all(r.time_s > 0 for r in result.records)
    assert seen[0] == (0, 8) and seen[-1] == (8, 8)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert result.retried == 0


def test_cli_on_a_scheduler_address_writes_the_local_records(client, world_b, tmp_path):
    runner = CliRunner()
    app = make_app(bench_command)
    common = [world_b, "--planners", "baifr,bi-rrt-star", "--runs", "2", "--seed", "1"]
    local, remote = tmp_path / "local.json", tmp_path / "remote.json"
    ran = runner.invoke(app, ["bench", *map(str, common), "--workers", "1", "--json", str(local)])
    assert ran.exit_code == 0, ran.output
    address = client.scheduler.address
    ran = runner.invoke(
        app, ["bench", *map(str, common), "--scheduler", address, "--json", str(remote)]
    )
    assert ran.exit_code == 0, ran.output
    assert "4 runs in" in ran.stdout and f"on the Dask cluster at {address}" in ran.stdout
    assert [determined(r) for r in json.loads(remote.read_text())] == [
        determined(r) for r in json.loads(local.read_text())
    ]


def test_a_worker_killed_mid_benchmark_loses_no_record(client, world_b):
    config = BenchConfig(
        worlds=(world_b,),
        planners=("baifr", "bi-rrt-star"),
        budgets=(BenchBudget.of(Budget(150, 30.0, False)),),
        runs=8,
        seed=11,
        workers=1,
    )
    local = run_bench(config)
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    killed = []

    def kill_one(done, total):
        if done == 3 and not killed:
            os.kill(victim, signal.SIGKILL)  # the worker process dies with its runs in flight
            killed.append(done)

    result = run_bench(config, on_progress=kill_one, executor=DaskRuns(client))
    assert killed
    assert [determined(r) for r in result.records] == [determined(r) for r in local.records]
    assert 1 <= result.retried <= 4  # what the dead worker held: its run and its queued ones
    client.wait_for_workers(2, timeout=60)  # its nanny starts a new one


@pytest.mark.parametrize(
    ("text", "parsed"),
    [("local:3", ("local", 3)), ("tcp://10.0.0.2:8786", ("tcp://10.0.0.2:8786", None))],
)
def test_scheduler_addresses(text, parsed):
    assert parse_scheduler(text) == parsed


@pytest.mark.parametrize("text", ["local:0", "local:x", "local:", "", "tcp://a b"])
def test_bad_scheduler_addresses_are_input_errors(text):
    with pytest.raises(InputError, match="--scheduler"):
        parse_scheduler(text)


def test_without_the_extra_scheduler_says_how_to_install_it(world_b, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if it were not installed
    monkeypatch.delitem(sys.modules, "uavplan.bench.cluster", raising=False)
    ran = CliRunner().invoke(
        make_app(bench_command), ["bench", world_b, "--runs", "1", "--scheduler", "local:1"]
    )
    assert ran.exit_code == EXIT_BAD_INPUT, ran.output
    lines = ran.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install 'uavplan[cluster]'" in lines[0]


def test_workers_and_scheduler_together_are_refused(world_b):
    ran = CliRunner().invoke(
        make_app(bench_command),
        ["bench", world_b, "--workers", "2", "--scheduler", "local:2"],
    )
    assert ran.exit_code == EXIT_BAD_INPUT and "--workers" in ran.stderr

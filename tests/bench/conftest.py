"""Fixtures of the benchmark and plot tests: one tiny real benchmark, run once."""

from __future__ import annotations

from pathlib import Path

import pytest

from uavplan.bench.runner import BenchBudget, BenchConfig, BenchResult, run_bench
from uavplan.planning.problem import Budget

ROOT = Path(__file__).resolve().parents[2]
WORLD_B = str(ROOT / "envs" / "B.yaml")


@pytest.fixture(scope="session")
def world_b() -> str:
    return WORLD_B


@pytest.fixture(scope="session")
def tiny_bench() -> BenchResult:
    """2 planners × 2 runs on B, first solution and 60 iterations, in-process."""
    config = BenchConfig(
        worlds=(WORLD_B,),
        planners=("baifr", "bi-rrt-star"),
        budgets=(
            BenchBudget.of(Budget(20000, 30.0, True)),
            BenchBudget.of(Budget(60, 30.0, False)),
        ),
        runs=2,
        seed=5,
        workers=1,
    )
    return run_bench(config)

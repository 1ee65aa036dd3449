"""The engine choice (uavplan.engines): which engine a run asks for, what "auto" picks, the
benchmark's planner@engine labels, and the fall-back to numpy where the JIT cannot load."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
from support import ROOT

from uavplan.engines import (
    AUTO_MIN_OBSTACLES,
    AUTO_MIN_SAMPLES,
    ENGINE_VARIABLE,
    auto_engine,
    requested_engine,
    split_engine_label,
)
from uavplan.errors import InputError
from uavplan.planning.problem import DEFAULT_BUDGET, Budget
from uavplan.run import RunSettings
from uavplan.settings import RunChoices
from uavplan.world import load_world


def test_the_option_wins_over_the_variable_which_wins_over_auto():
    assert requested_engine("numpy", {ENGINE_VARIABLE: "compiled"}) == "numpy"
    assert requested_engine(None, {ENGINE_VARIABLE: " Compiled "}) == "compiled"
    assert requested_engine(None, {}) == "auto"
    assert requested_engine(None, {ENGINE_VARIABLE: ""}) == "auto"


@pytest.mark.parametrize(
    ("option", "environ", "source"),
    [
        ("fast", {}, "--engine"),
        (None, {ENGINE_VARIABLE: "gpu"}, ENGINE_VARIABLE),
    ],
)
def test_an_unknown_engine_names_its_source(option, environ, source):
    with pytest.raises(ValueError, match=f"^{source}: unknown engine"):
        requested_engine(option, environ)


def test_the_run_api_refuses_an_unknown_engine_in_one_line():
    with pytest.raises(InputError, match="engine: unknown engine 'fast'"):
        RunSettings.resolve(overrides=RunChoices(engine="fast"))
    assert RunSettings.resolve().engine == "auto"


def test_auto_keeps_numpy_for_short_runs_on_small_worlds():
    world = load_world(ROOT / "envs" / "A.yaml")
    assert world.obstacle_count < AUTO_MIN_OBSTACLES and world.terrain is None
    for budget in (
        Budget(first_solution=True, iterations=20000, time_s=30.0),
        DEFAULT_BUDGET,  # refines for 1000 samples at most
        Budget(iterations=AUTO_MIN_SAMPLES - 1),
        Budget(time_s=0.5),
    ):
        assert auto_engine(world, budget) == "numpy", budget


def test_auto_compiles_long_runs_and_large_worlds():
    world = load_world(ROOT / "envs" / "A.yaml")
    assert auto_engine(world, Budget(iterations=AUTO_MIN_SAMPLES)) == "compiled"
    assert auto_engine(world, Budget(time_s=5.0)) == "compiled"
    terrain = load_world(ROOT / "envs" / "jacksboro" / "jacksboro.yaml")
    assert auto_engine(terrain, Budget(first_solution=True, iterations=10)) == "compiled"


def test_an_engine_world_has_the_same_content_and_digest():
    world = load_world(ROOT / "envs" / "A.yaml")
    assert world.with_engine("numpy") is world
    other = world.with_engine("compiled")
    assert other.engine == "compiled" and other.geometry.engine == "compiled"
    assert other.digest == world.digest and other.to_dict() == world.to_dict()


def test_benchmark_labels_name_their_engine():
    assert split_engine_label("baifr") == ("baifr", None)
    assert split_engine_label("baifr@compiled") == ("baifr", "compiled")
    assert split_engine_label("ompl:RRTConnect@numpy") == ("ompl:RRTConnect", "numpy")
    with pytest.raises(ValueError, match="unknown engine 'gpu'"):
        split_engine_label("baifr@gpu")


def test_a_bench_config_checks_its_labels():
    from uavplan.bench.runner import BenchBudget, BenchConfig

    budget = (BenchBudget.of(Budget(iterations=10)),)
    config = BenchConfig(("w",), ("baifr@numpy", "baifr@compiled", "rrt-star"), budget)
    assert config.engines == {
        "baifr@numpy": "numpy",
        "baifr@compiled": "compiled",
        "rrt-star": "numpy",
    }
    with pytest.raises(InputError, match="unknown engine 'gpu'"):
        BenchConfig(("w",), ("baifr@gpu",), budget)
    with pytest.raises(InputError, match="unknown planner"):
        BenchConfig(("w",), ("nope@numpy",), budget)


# A sitecustomize that makes `import numba` fail, as on a machine without it.
NO_NUMBA = textwrap.dedent(
    """
    import sys

    class _NoNumba:
        def find_spec(self, name, path=None, target=None):
            if name == "numba" or name.startswith("numba."):
                raise ImportError("No module named 'numba' (blocked by the test)")
            return None

    sys.meta_path.insert(0, _NoNumba())
    """
)


def test_without_numba_the_compiled_engine_says_so_once_and_plans_with_numpy(tmp_path):
    (tmp_path / "sitecustomize.py").write_text(NO_NUMBA)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "uavplan",
            "plan",
            "envs/A.yaml",
            "--iterations",
            "60",
            "--engine",
            "compiled",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"PYTHONPATH": f"{tmp_path}:{ROOT}", "PATH": "/usr/bin:/bin"},
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    notices = [line for line in done.stderr.splitlines() if "engine" in line]
    assert len(notices) == 1, done.stderr
    assert notices[0].startswith("engine: planning with numpy: the compiled engine needs numba")
    assert "outcome  solved" in done.stdout

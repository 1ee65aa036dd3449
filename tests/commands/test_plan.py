"""`uavplan plan` and `uavplan planners` through typer's CliRunner: outputs and exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support import ROOT, dense_path_clearance
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.planning.presets import PRESETS
from uavplan.world import load_world

runner = CliRunner()
WORLD_A = str(ROOT / "envs" / "A.yaml")
WORLD_BLIND = str(ROOT / "envs" / "paper-like" / "0.yaml")


def strict_json(text):
    def refuse(constant):
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def test_plan_json_path_is_free_and_exact():
    result = runner.invoke(app, ["plan", WORLD_A, "--seed", "1", "--json"])
    assert result.exit_code == 0, result.output
    data = strict_json(result.stdout)
    for key in (
        "world",
        "planner",
        "seed",
        "success",
        "path",
        "length_m",
        "samples",
        "time_s",
        "first_solution",
    ):
        assert key in data
    assert data["success"] is True and data["seed"] == 1 and data["planner"] == "baifr"
    path = np.array(data["path"])
    world = load_world(WORLD_A)
    assert np.array_equal(path[0], world.start) and np.array_equal(path[-1], world.goal)
    assert dense_path_clearance(world, path) >= -1e-9
    assert set(data["first_solution"]) >= {"samples", "time_s", "length_m"}
    assert data["first_solution"]["length_m"] >= data["length_m"] - 1e-9


def test_plan_summary_and_output_file(tmp_path):
    target = tmp_path / "result.json"
    result = runner.invoke(
        app,
        ["plan", WORLD_A, "--planner", "bi-rrt-star", "--first-solution", "--output", str(target)],
    )
    assert result.exit_code == 0, result.output
    assert "outcome  solved" in result.stdout and "bi-rrt-star" in result.stdout
    data = strict_json(target.read_text())
    assert data["planner"] == "bi-rrt-star" and data["samples"] == data["first_solution"]["samples"]
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"]  # no temporary left behind


def test_planners_lists_every_preset():
    result = runner.invoke(app, ["planners"])
    assert result.exit_code == 0
    lines = result.stdout.strip().splitlines()
    assert [line.split()[0] for line in lines] == list(PRESETS)


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--planner", "nope"], "unknown planner 'nope'"),
        (["--iterations", "0"], "--iterations: must be > 0"),
        (["--param", "p1=2"], "--param: p1: must lie in [0, 1]"),
        (["--param", "colour=1"], "colour: unknown planner parameter"),
        (["--param", "p1"], "must be NAME=VALUE"),
        (["--output", "x.txt"], "unknown extension '.txt'"),
        (["--plot", "fig.jpg"], "--plot: fig.jpg: unknown extension '.jpg'"),
        (
            ["--param", "min_step=5", "--param", "max_step=1"],
            "min_step (5) must not exceed max_step (1)",
        ),
        # A's max_step defaults to 0.2 x scale = 2 m: a larger min_step is out of order too.
        (["--param", "min_step=5"], "min_step (5 m) must not exceed max_step (2 m, its default"),
    ],
)
def test_bad_options_exit_2_with_one_line(arguments, message):
    result = runner.invoke(app, ["plan", WORLD_A, *arguments])
    assert result.exit_code == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr


def test_bad_world_exits_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "bounds: {min: [0, 0, 0], max: [10, 10, 10]}\nstart: [0, 0, 2]\ngoal: [10, 10, 5]\n"
        "obstacles:\n  - sphere: {center: [3, 3, 3], radius: -1}\n"
    )
    result = runner.invoke(app, ["plan", str(bad)])
    assert result.exit_code == 2
    assert (
        result.stderr.strip() == f"uavplan: {bad}: obstacles[0].sphere.radius: must be positive, got -1.0"
    )


def test_no_path_exits_1_in_bounded_time(tmp_path):
    sealed = tmp_path / "sealed.yaml"
    sealed.write_text(
        "bounds: {min: [0, 0, 0], max: [10, 10, 10]}\nstart: [0, 0, 2]\ngoal: [9, 9, 5]\nobstacles:\n"
        "  - box: {min: [6.5, 6.5, 3], max: [10, 10, 3.5]}\n  - box: {min: [6.5, 6.5, 6.5], max: [10, 10, 7]}\n"
        "  - box: {min: [6.5, 6.5, 3], max: [7, 10, 7]}\n  - box: {min: [6.5, 6.5, 3], max: [10, 7, 7]}\n"
    )
    result = runner.invoke(app, ["plan", str(sealed), "--iterations", "200", "--json"])
    assert result.exit_code == 1
    assert strict_json(result.stdout)["success"] is False
    assert "no path within the budget" in result.stderr


def test_the_result_records_parameters_and_budget_and_replays(tmp_path):
    # A world where the 150 samples (refining a first path found with none) give another path
    # with other parameters, so that the replay's equality means something (on A they do not).
    saved = tmp_path / "result.json"
    args = ["plan", WORLD_BLIND, "--seed", "0", "-n", "150", "--param", "p2=0.45"]
    result = runner.invoke(app, [*args, "--param", "max_step=1.5", "--output", str(saved)])
    assert result.exit_code == 0, result.output
    data = strict_json(saved.read_text())
    assert data["parameters"]["p2"] == 0.45 and data["parameters"]["max_step"] == 1.5
    assert data["parameters"]["r1"] == pytest.approx(0.2 * load_world(WORLD_BLIND).scale)
    budget = data["budget"]
    assert (budget["iterations"], budget["time_s"], budget["first_solution"]) == (150, 30.0, False)
    assert data["world_digest"] == load_world(WORLD_BLIND).digest
    # The file replays the run: its parameters (all of them, resolved) give the same path.
    replay = runner.invoke(
        app, ["plan", WORLD_BLIND, "--seed", "0", "-n", "150", "--params", str(saved), "--json"]
    )
    assert replay.exit_code == 0, replay.output
    assert strict_json(replay.stdout)["path"] == data["path"]
    other = runner.invoke(app, ["plan", WORLD_BLIND, "--seed", "0", "-n", "150", "--json"])
    assert strict_json(other.stdout)["path"] != data["path"]

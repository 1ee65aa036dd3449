"""`uavplan plan --mission` to .plan / .waypoints, and `uavplan export`: round trips."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from support import ROOT, dense_path_clearance, violating_plan_args
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.mission.files import read_mission
from uavplan.mission.items import e7_to_degrees
from uavplan.mission.serialize import mission_from_dict
from uavplan.world import load_world

runner = CliRunner()
WORLD_A = str(ROOT / "envs" / "A.yaml")
DEMO = str(ROOT / "missions" / "demo.yaml")


@pytest.fixture(scope="module")
def demo_result(tmp_path_factory):
    folder = tmp_path_factory.mktemp("demo")
    outputs = {kind: folder / f"demo.{kind}" for kind in ("json", "plan", "waypoints")}
    for path in outputs.values():
        result = runner.invoke(
            app, ["plan", WORLD_A, "--mission", DEMO, "--iterations", "300", "--output", str(path)]
        )
        assert result.exit_code == 0, result.output
    return outputs


def assert_same_items(a, b, unset=-999.0):
    """Items equal; ``unset`` is what an unset (NaN) param reads back as."""
    assert len(a.items) == len(b.items)
    for x, y in zip(a.items, b.items):
        assert (x.command, x.frame, x.lat_e7, x.lon_e7) == (y.command, y.frame, y.lat_e7, y.lon_e7)
        assert abs(x.alt_m - y.alt_m) < 0.01
        assert np.allclose(
            np.nan_to_num(x.params, nan=unset), np.nan_to_num(y.params, nan=unset), atol=1e-6
        )


def test_plan_and_waypoints_files_round_trip(demo_result):
    data = json.loads(demo_result["json"].read_text())
    sent = mission_from_dict(data["mission"])
    assert_same_items(read_mission(demo_result["plan"]), sent)
    # Mission Planner's format has no NaN: an unset yaw is written as 0.
    assert_same_items(read_mission(demo_result["waypoints"]), sent, unset=0.0)
    assert read_mission(demo_result["plan"]).home == sent.home


def test_waypoints_load_in_pymavlink(demo_result):
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    count = loader.load(str(demo_result["waypoints"]))
    sent = mission_from_dict(json.loads(demo_result["json"].read_text())["mission"])
    assert count == len(sent.items) + 1  # the home line first
    for seq, item in enumerate(sent.items, start=1):
        wp = loader.wp(seq)
        assert wp.command == item.command
        if item.has_position and item.frame != 2:
            assert (
                abs(wp.x - e7_to_degrees(item.lat_e7)) < 1e-7
                and abs(wp.y - e7_to_degrees(item.lon_e7)) < 1e-7
            )


def test_result_json_has_the_mission_fields(demo_result):
    data = json.loads(demo_result["json"].read_text())
    world = load_world(WORLD_A)
    waypoints = np.array(data["waypoints"])
    assert np.array_equal(waypoints[0], world.start) and np.array_equal(waypoints[-1], world.goal)
    assert dense_path_clearance(world, waypoints) >= -1e-9
    assert len(data["waypoints_geo"]) == len(waypoints)
    assert data["constraints"]["violations"] == [] or all(
        "index" in v for v in data["constraints"]["violations"]
    )
    assert "pruned_path" in data and data["length_of"] == "path"


def test_export_converts_a_saved_result(demo_result, tmp_path):
    target = tmp_path / "again.waypoints"
    result = runner.invoke(app, ["export", str(demo_result["json"]), "--output", str(target)])
    assert result.exit_code == 0, result.output
    assert target.read_text() == demo_result["waypoints"].read_text()


def test_export_refuses_a_broken_result(tmp_path):
    broken = tmp_path / "broken.json"
    broken.write_text('{"planner": 1}')
    result = runner.invoke(app, ["export", str(broken), "--output", str(tmp_path / "x.plan")])
    assert result.exit_code == 2 and "mission: missing" in result.stderr


def test_a_violation_is_reported_and_strict_makes_it_exit_1(tmp_path):
    args = violating_plan_args(runner, app)
    violations = json.loads(runner.invoke(app, [*args, "--json"]).stdout)["constraints"][
        "violations"
    ]
    assert violations[0]["angle_deg"] > violations[0]["limit_deg"]
    plan_file = tmp_path / "m.plan"
    strict = runner.invoke(app, [*args, "--strict", "--output", str(plan_file)])
    assert strict.exit_code == 1
    assert "--strict" in strict.stderr and "no mission file was written" in strict.stderr
    assert not plan_file.exists()


def test_a_refused_result_is_neither_exported_nor_uploaded_from_its_file(tmp_path):
    args = violating_plan_args(runner, app)
    saved = tmp_path / "result.json"
    refused = runner.invoke(app, [*args, "--strict", "--output", str(saved)])
    assert refused.exit_code == 1 and saved.exists()  # the JSON result, to inspect
    assert json.loads(saved.read_text())["refusals"][0].startswith("limits: ")
    plan_file = tmp_path / "m.plan"
    exported = runner.invoke(app, ["export", str(saved), "--output", str(plan_file)])
    assert exported.exit_code == 1 and not plan_file.exists()
    assert "must not be flown: limits: " in exported.stderr
    assert "without --strict" in exported.stderr
    uploaded = runner.invoke(app, ["upload", str(saved), "-c", "udpout:127.0.0.1:9"])
    assert uploaded.exit_code == 1 and "nothing was sent" in uploaded.stderr  # no link opened
    # Planned without --strict, the same run exports.
    lenient = runner.invoke(app, [*args, "--output", str(saved)])
    assert lenient.exit_code == 0, lenient.output
    assert runner.invoke(app, ["export", str(saved), "--output", str(plan_file)]).exit_code == 0

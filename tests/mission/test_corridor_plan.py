"""The swept corridor in `uavplan plan` and the mission file's ``autopilot:`` key (issue 25)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from support import ROOT
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.errors import InputError
from uavplan.mission.config import load_mission_config
from uavplan.mission.cornering import PLANE, AutopilotSettings

runner = CliRunner()
WORLD_A = (ROOT / "envs" / "A.yaml").as_posix()


def mission_file(tmp_path: Path, autopilot: str, firmware: str = "ardupilot") -> Path:
    path = tmp_path / "mission.yaml"
    path.write_text(
        f"world: {WORLD_A}\nfirmware: {firmware}\nautopilot: {autopilot}\n", encoding="utf-8"
    )
    return path


def test_the_autopilot_key_sets_the_corner_model(tmp_path):
    config = load_mission_config(
        mission_file(tmp_path, "{WPNAV_RADIUS: 0.5, NAV_ACC_RAD: 2, vehicle: plane, bank: 30}")
    )
    assert config.autopilot == AutopilotSettings(
        WPNAV_RADIUS=0.5, NAV_ACC_RAD=2.0, vehicle=PLANE, bank_deg=30.0
    )
    assert load_mission_config(mission_file(tmp_path, "{}")).autopilot == AutopilotSettings()


@pytest.mark.parametrize(
    "text, problem",
    [
        ("{WPNAV_RADUIS: 2}", "autopilot.WPNAV_RADUIS: unknown key"),
        ("{WPNAV_RADIUS: -1}", "autopilot.WPNAV_RADIUS: must not be negative"),
        ("{vehicle: boat}", "autopilot.vehicle: 'boat' is not one of: copter, plane"),
        ("{bank: 90}", "autopilot.bank: must be below 90 degrees"),
        ("{tolerance: .nan}", "autopilot.tolerance: must be a finite number"),
        ("[1, 2]", "autopilot: must be a mapping"),
    ],
)
def test_a_bad_autopilot_value_is_one_line_naming_file_and_field(tmp_path, text, problem):
    path = mission_file(tmp_path, text)
    with pytest.raises(InputError) as error:
        load_mission_config(path)
    assert str(error.value).startswith(f"{path}: {problem}")
    assert "\n" not in str(error.value)


def test_the_json_result_holds_the_corridor_clearance_per_waypoint(tmp_path):
    result = runner.invoke(
        app,
        ["plan", "--mission", str(mission_file(tmp_path, "{}")), "--iterations", "300", "--json"],
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    corridor = data["corridor"]
    assert len(corridor["clearance_m"]) == len(data["waypoints"])
    assert corridor["safe"] and len(corridor["corners"]) == len(data["waypoints"]) - 2
    # Each repair is named, and the mission carries it: a hold where ArduPilot would cut.
    holds = [item["params"][0] for item in data["mission"]["items"] if item["command"] == 16]
    assert sum(hold > 0 for hold in holds) == len(corridor["repairs"])


def test_strict_refuses_a_corridor_that_cannot_be_made_safe(tmp_path):
    # A plane banking 5° at 5 m/s turns on a 29 m radius: no corner of A fits.
    path = mission_file(tmp_path, "{vehicle: plane, bank: 5}", firmware="px4")
    plan_file = tmp_path / "m.plan"
    args = ["plan", "--mission", str(path), "--iterations", "300", "--output", str(plan_file)]
    refused = runner.invoke(app, args)
    assert refused.exit_code == 1
    assert "swept corridor cannot be made safe" in refused.stderr
    assert "no mission file was written" in refused.stderr
    assert not plan_file.exists()
    allowed = runner.invoke(app, [*args, "--no-strict"])
    assert allowed.exit_code == 0 and plan_file.exists()
    assert "cannot be made safe" in allowed.stderr  # still said


def test_plot_draws_the_corridor_of_a_result(tmp_path):
    from uavplan.plot import PlotData, plot_result
    from uavplan.world import load_world

    result_file = tmp_path / "a.json"
    planned = runner.invoke(
        app,
        ["plan", "--mission", str(mission_file(tmp_path, "{}")), "--iterations", "300"]
        + ["--output", str(result_file)],
    )
    assert planned.exit_code == 0, planned.output
    data = json.loads(result_file.read_text())
    triangles = PlotData.from_result(data).corridor
    assert triangles.shape == (len(data["waypoints"]) - 2, 3, 3)
    figure = tmp_path / "a.png"
    plot_result(load_world(WORLD_A), data, figure, view="top", trees=False, domains=False)
    assert figure.stat().st_size > 0
    data["corridor"]["corners"][0]["entry"] = [1, 2]
    with pytest.raises(InputError, match="corridor.corners"):
        PlotData.from_result(data)


def test_the_library_refuses_to_write_or_fly_a_corridor_strict_refuses(tmp_path):
    # The run API, not the CLI, holds the verdict: a script that plans and then writes or
    # uploads gets the same refusal (nothing written, nothing sent).
    from uavplan.errors import UnsafeMissionError
    from uavplan.run import RunSettings, plan_mission, write_mission_file
    from uavplan.settings import RunChoices
    from uavplan.vehicle import upload
    from uavplan.world import load_world

    path = mission_file(tmp_path, "{vehicle: plane, bank: 5}", firmware="px4")
    settings = RunSettings.resolve(path, RunChoices(iterations=300))
    run = plan_mission(load_world(WORLD_A), settings)
    assert not run.flyable
    assert any(reason.startswith("corridor: ") for reason in run.refusals)
    with pytest.raises(UnsafeMissionError):
        write_mission_file(tmp_path / "m.plan", run.mission)
    assert not (tmp_path / "m.plan").exists()
    with pytest.raises(UnsafeMissionError):  # refused before any link is opened
        upload(run, "udpout:127.0.0.1:9")

"""The run API: settings resolved once (defaults < mission file < overrides) and plan_mission,
the same run the CLI makes."""

from __future__ import annotations

import dataclasses
import json

import pytest
from support import ROOT, strict_violating_run
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.errors import InputError, UnsafeMissionError
from uavplan.mission.config import load_mission_config
from uavplan.run import RunSettings, plan_mission, write_mission_file
from uavplan.settings import RunChoices
from uavplan.world import load_world

WORLD = ROOT / "envs" / "A.yaml"
DEMO = ROOT / "missions" / "demo.yaml"


def test_defaults_without_a_mission_file():
    settings = RunSettings.resolve(world=WORLD)
    assert (settings.planner, settings.seed, settings.strict) == ("baifr", 0, False)
    assert settings.postprocess.prune and settings.postprocess.smooth
    assert settings.world == WORLD


def test_the_mission_file_over_defaults_and_overrides_over_both():
    from_file = RunSettings.resolve(DEMO)
    assert (from_file.seed, from_file.budget.iterations, from_file.strict) == (1, 3000, True)
    assert from_file.postprocess.spacing == 1.0 and from_file.world.resolve() == WORLD
    overridden = RunSettings.resolve(
        load_mission_config(DEMO),
        RunChoices(seed=5, strict=False, spacing=0.5, params={"step": 0.5}),
    )
    assert (overridden.seed, overridden.strict, overridden.postprocess.spacing) == (5, False, 0.5)
    assert overridden.budget == from_file.budget and overridden.parameters.step == 0.5


def test_settings_cannot_be_changed():
    settings = RunSettings.resolve(world=WORLD)
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.seed = 3  # type: ignore[misc]


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (RunChoices(planner="nope"), "--planner: unknown planner 'nope'"),
        (RunChoices(iterations=0), "--iterations: must be > 0"),
        (RunChoices(spacing=-1.0), "--spacing: must be a positive number"),
        (RunChoices(params={"stp": 1.0}), "--param: stp: unknown planner parameter"),
    ],
)
def test_bad_choices_are_one_line_errors(overrides, expected):
    with pytest.raises(InputError, match=expected):
        RunSettings.resolve(overrides=overrides, world=WORLD)


def test_a_world_file_is_optional():
    # A script hands plan_mission the World it built; the result names the world's source.
    settings = RunSettings.resolve(overrides=RunChoices(iterations=200, time_s=60.0))
    assert settings.world is None
    run = plan_mission(load_world(WORLD), settings)
    assert run.to_dict()["world"] == str(WORLD)


def test_plan_mission_is_the_cli_run(tmp_path):
    # The library's result equals `uavplan plan --json` for the same choices, times aside.
    settings = RunSettings.resolve(
        overrides=RunChoices(seed=2, iterations=300, time_s=60.0), world=WORLD
    )
    run = plan_mission(load_world(WORLD), settings)
    assert run.solved and run.mission is not None and run.stages is not None
    assert run.budget == settings.budget and run.parameters.step is not None
    cli = CliRunner().invoke(
        app, ["plan", str(WORLD), "--seed", "2", "-n", "300", "--time", "60", "--json"]
    )
    assert cli.exit_code == 0, cli.output

    def timeless(data):
        if isinstance(data, dict):
            return {k: timeless(v) for k, v in data.items() if "time" not in k and k != "setup_s"}
        if isinstance(data, list):
            return [timeless(v) for v in data]
        return data

    assert timeless(run.to_dict()) == timeless(json.loads(cli.stdout))
    assert run.to_dict()["schema"] == 1
    target = tmp_path / "A.plan"
    write_mission_file(target, run.mission)
    assert json.loads(target.read_text())["fileType"] == "Plan"


# ----------------------------------------------------------------------------------------------
# Whether a run may be flown: the verdict is the run API's, not the CLI's


def test_a_strict_run_outside_the_limits_is_not_flyable(tmp_path):
    run = strict_violating_run()
    assert not run.flyable and len(run.refusals) == 1
    (reason,) = run.refusals
    assert reason.startswith("limits: ") and "the planner's own path breaks them" in reason
    assert run.mission.safety.reasons == run.refusals and run.mission.safety.checks == ("limits", "corridor")
    data = json.loads(json.dumps(run.to_dict(), allow_nan=False))
    assert data["flyable"] is False and data["refusals"] == [reason]
    assert data["raw_constraints"]["ok"] is False  # the planner's path, reported as such
    target = tmp_path / "A.plan"
    with pytest.raises(UnsafeMissionError, match="must not be flown: limits: ") as refused:
        write_mission_file(target, run.mission)
    assert refused.value.exit_code == 1 and not target.exists()
    write_mission_file(target, run.mission, allow_unsafe=True)  # said in so many words
    assert json.loads(target.read_text())["fileType"] == "Plan"


def test_without_strict_the_same_run_is_flyable_and_its_violations_reported():
    run = strict_violating_run(strict=False)
    assert run.flyable and run.refusals == () and run.mission.safety.checks == ("limits", "corridor")
    assert run.to_dict()["constraints"]["violations"]


def test_a_run_without_a_path_is_not_flyable(tmp_path):
    sealed = tmp_path / "sealed.yaml"  # the goal boxed in
    sealed.write_text(
        "bounds: {min: [0, 0, 0], max: [10, 10, 10]}\nstart: [0, 0, 2]\ngoal: [9, 9, 5]\n"
        "obstacles:\n  - box: {min: [6.5, 6.5, 3], max: [10, 10, 3.5]}\n"
        "  - box: {min: [6.5, 6.5, 6.5], max: [10, 10, 7]}\n"
        "  - box: {min: [6.5, 6.5, 3], max: [7, 10, 7]}\n"
        "  - box: {min: [6.5, 6.5, 3], max: [10, 7, 7]}\n"
    )
    settings = RunSettings.resolve(overrides=RunChoices(iterations=200, time_s=60.0))
    run = plan_mission(load_world(sealed), settings)
    assert not run.solved and not run.flyable and run.refusals == ()
    assert run.to_dict()["flyable"] is False

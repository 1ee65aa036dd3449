"""Altitude frames (issue 23): relative (3), amsl (0) and terrain (10), written alike in the
.plan, the .waypoints, the JSON and on the wire, and read back in the frame they were sent in."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from support import CONNECT, FAST, address
from terrain_reference import RIDGE_WORLD, write_ridge_tile
from test_plan_file import assert_qgroundcontrol_would_load
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.errors import InputError
from uavplan.mavlink.transfer import compare_items, upload_mission
from uavplan.mission.altitude import ALTITUDE_FRAMES, in_altitude_frame, world_ground
from uavplan.mission.files import read_mission
from uavplan.mission.items import ARDUPILOT, PX4, Command, Frame
from uavplan.world import load_world

MODES = {"relative": 1, "amsl": 2, "terrain": 4}


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> dict:
    """The ridge world planned once per frame: {frame: (result JSON, .plan, .waypoints)}."""
    folder = tmp_path_factory.mktemp("frames")
    write_ridge_tile(folder / "N36W085.hgt")
    (folder / "ridge.yaml").write_text(RIDGE_WORLD)
    runner = CliRunner()
    out = {"folder": folder}
    for name in ALTITUDE_FRAMES:
        files = [folder / f"{name}.{ext}" for ext in ("json", "plan", "waypoints")]
        for path in files:
            args = ["plan", str(folder / "ridge.yaml"), "-n", "200", "--seed", "3"]
            result = runner.invoke(app, [*args, "--altitude-frame", name, "-o", str(path)])
            assert result.exit_code == 0, result.output
        out[name] = files
    return out


def _positioned(mission):
    return [item for item in mission.items if item.has_position]


def test_each_frame_is_written_alike_in_every_format(planned):
    for name, frame in ALTITUDE_FRAMES.items():
        json_file, plan_file, waypoints_file = planned[name]
        document = json.loads(plan_file.read_text())
        assert_qgroundcontrol_would_load(document)
        assert document["mission"]["globalPlanAltitudeMode"] == MODES[name]
        for item in document["mission"]["items"]:
            if item["frame"] != Frame.MISSION:
                assert item["frame"] == frame and item["AltitudeMode"] == MODES[name]
        missions = [read_mission(path) for path in (json_file, plan_file, waypoints_file)]
        for mission in missions:
            assert {int(i.frame) for i in _positioned(mission)} == {frame}
        assert compare_items(missions[0].items, missions[1].items) == ()
        # .waypoints has no NaN (unset params are 0): positions, frames and altitudes agree.
        for sent, written in zip(missions[0].items, missions[2].items, strict=True):
            assert (sent.frame, sent.lat_e7, sent.lon_e7) == (
                written.frame,
                written.lat_e7,
                written.lon_e7,
            )
            assert written.alt_m == pytest.approx(sent.alt_m, abs=1e-6)


def test_the_frames_say_the_same_altitudes(planned):
    world = load_world(planned["folder"] / "ridge.yaml")
    relative, amsl, terrain = (
        _positioned(read_mission(planned[name][0])) for name in ("relative", "amsl", "terrain")
    )
    home = world.origin.alt_amsl  # the mission's home defaults to the world's origin
    ground = world_ground(world)
    for r, a, t in zip(relative, amsl, terrain):
        assert (r.lat_e7, r.lon_e7) == (a.lat_e7, a.lon_e7) == (t.lat_e7, t.lon_e7)
        if r.command == Command.NAV_LAND:
            assert r.alt_m == t.alt_m == 0.0
            continue
        assert a.alt_m == pytest.approx(r.alt_m + home, abs=1e-9)
        under = ground(np.array([r.lat_e7 / 1e7]), np.array([r.lon_e7 / 1e7]))[0]
        assert t.alt_m == pytest.approx(a.alt_m - under, abs=1e-6)
    # Every waypoint keeps the clearance above the ground: the terrain frame shows it.
    waypoints = [t for t in terrain if t.command == Command.NAV_WAYPOINT]
    assert min(t.alt_m for t in waypoints) >= world.terrain.clearance - 1e-6


def test_export_converts_between_frames(planned, tmp_path):
    folder = planned["folder"]
    target = tmp_path / "again.plan"
    for source, name in (("relative", "terrain"), ("terrain", "amsl"), ("amsl", "relative")):
        result = CliRunner().invoke(
            app,
            ["export", str(planned[source][0]), "-o", str(target), "--altitude-frame", name],
        )
        assert result.exit_code == 0, result.output
        expected = read_mission(planned[name][1])
        got = read_mission(target)
        assert compare_items(expected.items, got.items) == ()
    assert folder.is_dir()


@pytest.mark.parametrize("name", list(ALTITUDE_FRAMES))
def test_an_upload_in_each_frame_reads_back_equal(planned, make_vehicle, name):
    vehicle = make_vehicle(ARDUPILOT)
    mission = read_mission(planned[name][0])
    report = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert report.verify is not None and report.verify.compared == report.wire_items
    held = vehicle.mission[1:]  # ArduPilot's home at seq 0
    assert compare_items(mission.items, held) == ()
    assert {int(i.frame) for i in held if i.has_position} == {ALTITUDE_FRAMES[name]}


def test_the_terrain_frame_is_refused_for_px4_before_anything_is_sent(planned, make_vehicle):
    vehicle = make_vehicle(PX4)
    mission = read_mission(planned["terrain"][0])
    with pytest.raises(InputError, match="MAV_FRAME_GLOBAL_TERRAIN_ALT"):
        upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert vehicle.received == () and vehicle.events_of("upload") == []


def _one_line_exit_2(args: list[str]) -> str:
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.output
    return lines[0]


def test_bad_frame_choices_are_one_line_exit_2(planned, tmp_path):
    folder: Path = planned["folder"]
    world = str(folder / "ridge.yaml")
    assert "must be one of relative, amsl, terrain" in _one_line_exit_2(
        ["plan", world, "-n", "10", "--altitude-frame", "agl"]
    )
    mission = tmp_path / "px4.yaml"
    mission.write_text(f"world: {world}\nfirmware: px4\naltitude_frame: terrain\n")
    line = _one_line_exit_2(["plan", "-m", str(mission), "-n", "10"])
    assert "ArduPilot only" in line
    flat = Path(__file__).resolve().parents[2] / "envs" / "A.yaml"
    line = _one_line_exit_2(["plan", str(flat), "-n", "10", "--altitude-frame", "terrain"])
    assert "needs a world with terrain" in line
    mission.write_text(f"world: {world}\naltitude_frame: sideways\n")
    assert "altitude_frame" in _one_line_exit_2(["plan", "-m", str(mission), "-n", "10"])


def test_a_mission_file_sets_the_frame(planned, tmp_path):
    mission = tmp_path / "amsl.yaml"
    mission.write_text(
        f"world: {planned['folder'] / 'ridge.yaml'}\naltitude_frame: amsl\n"
        "postprocess: {strict: false}\nplanner: {seed: 3, iterations: 200}\n"
    )
    out = tmp_path / "amsl.plan"
    result = CliRunner().invoke(app, ["plan", "-m", str(mission), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text())["mission"]["globalPlanAltitudeMode"] == 2


def test_reading_the_terrain_frame_needs_the_ground(planned):
    mission = read_mission(planned["terrain"][0])
    with pytest.raises(InputError, match="needs the ground"):
        in_altitude_frame(mission, "amsl", None, "x")

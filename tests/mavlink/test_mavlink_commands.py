"""The upload, download, clear and vehicle commands, through Typer, over real UDP sockets."""

from __future__ import annotations

import io
import json
import math
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from support import CONNECT, FAST, VEHICLE_HOME, address, make_mission
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.commands import mavlink_commands
from uavplan.emulator import Faults, Rejection
from uavplan.errors import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_LINK, UavplanError
from uavplan.mavlink.transfer import MAV_MISSION_NO_SPACE, compare_items
from uavplan.mission.files import read_mission, write_mission
from uavplan.mission.items import ARDUPILOT, PX4
from uavplan.mission.serialize import mission_to_dict

FAST_ARGS = ["--timeout", "0.1", "--item-timeout", "0.01", "--heartbeat-timeout", "3"]


def invoke(*args: str):
    return CliRunner().invoke(app, [str(arg) for arg in args])


def write_json_mission(path: Path, count: int, firmware: str = ARDUPILOT):
    mission = make_mission(count, firmware)
    # A plan result, as `uavplan plan --output` writes it: the mission under "mission".
    path.write_text(json.dumps({"seed": 0, "mission": mission_to_dict(mission)}), encoding="utf-8")
    return mission


def test_upload_json_mission_with_json_output(make_vehicle, tmp_path):
    vehicle = make_vehicle(ARDUPILOT)
    mission = write_json_mission(tmp_path / "result.json", 20)
    result = invoke(
        "upload", tmp_path / "result.json", "-c", address(vehicle), *FAST_ARGS, "--json"
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["ok"] and report["command"] == "upload" and report["schema"] == 1
    assert report["vehicle"]["firmware"] == ARDUPILOT and report["home_at_seq0"]
    assert report["wire_items"] == 21 and report["verify"]["compared"] == 21
    assert result.stderr == ""  # no progress under --json
    assert compare_items(mission.items, vehicle.mission[1:]) == ()


def test_upload_plan_file_and_human_summary(make_vehicle, tmp_path):
    vehicle = make_vehicle(PX4)
    mission = make_mission(15, PX4)
    write_mission(tmp_path / "m.plan", mission)
    result = invoke("upload", tmp_path / "m.plan", "-c", address(vehicle), *FAST_ARGS)
    assert result.exit_code == 0, result.output
    assert "uploaded 15 mission items to system 1/1" in result.stdout
    assert "verified: the vehicle holds the same 15 mission items" in result.stdout
    assert compare_items(mission.items, vehicle.mission) == ()


def test_silent_vehicle_exits_3_with_one_line(make_vehicle, tmp_path):
    vehicle = make_vehicle(PX4, Faults(silent=True))
    write_json_mission(tmp_path / "m.json", 5)
    result = invoke(
        "upload", tmp_path / "m.json", "-c", address(vehicle), *FAST_ARGS, "--retries", "1"
    )
    assert result.exit_code == EXIT_LINK
    assert result.stderr.count("\n") == 1 and "no MISSION_REQUEST" in result.stderr


def test_rejection_exits_1_naming_the_result(make_vehicle, tmp_path):
    vehicle = make_vehicle(PX4, Faults(reject=Rejection(MAV_MISSION_NO_SPACE)))
    write_json_mission(tmp_path / "m.json", 5)
    result = invoke("upload", tmp_path / "m.json", "-c", address(vehicle), *FAST_ARGS)
    assert result.exit_code == EXIT_FAILED
    assert "MAV_MISSION_NO_SPACE" in result.stderr


def test_verify_mismatch_exits_1_and_no_verify_skips_it(make_vehicle, tmp_path):
    vehicle = make_vehicle(PX4, Faults(corrupt_seq=3))
    write_json_mission(tmp_path / "m.json", 8)
    result = invoke("upload", tmp_path / "m.json", "-c", address(vehicle), *FAST_ARGS)
    assert result.exit_code == EXIT_FAILED and "seq 3 lat_e7" in result.stderr
    result = invoke(
        "upload", tmp_path / "m.json", "-c", address(vehicle), *FAST_ARGS, "--no-verify"
    )
    assert result.exit_code == 0 and "not verified" in result.stdout


def test_bad_input_exits_2_before_any_connection(tmp_path):
    (tmp_path / "m.txt").write_text("x", encoding="utf-8")
    started = time.monotonic()
    result = invoke("upload", tmp_path / "m.txt", "-c", "udpout:127.0.0.1:9", *FAST_ARGS)
    assert result.exit_code == EXIT_BAD_INPUT and ".plan, .waypoints or .json" in result.stderr
    result = invoke("upload", tmp_path / "missing.json", "-c", "udpout:127.0.0.1:9")
    assert result.exit_code == EXIT_BAD_INPUT
    result = invoke("download", "-c", "udpout:127.0.0.1:9", "--output", tmp_path / "out.csv")
    assert result.exit_code == EXIT_BAD_INPUT
    write_json_mission(tmp_path / "m.json", 3)
    result = invoke("upload", tmp_path / "m.json", "-c", "udpout:127.0.0.1:9", "--retries", "-1")
    assert result.exit_code == EXIT_BAD_INPUT and "--retries" in result.stderr
    result = invoke("upload", tmp_path / "m.json", "-c", tmp_path / "m.json")
    assert result.exit_code == EXIT_BAD_INPUT and "regular file" in result.stderr
    assert time.monotonic() - started < 2.5  # under the 3 s heartbeat wait: never connected


def test_download_to_json_then_upload_that_file(make_vehicle, tmp_path):
    source, target = make_vehicle(ARDUPILOT), make_vehicle(ARDUPILOT)
    mission = make_mission(12)
    source.set_mission((source.mission[0], *mission.items))
    out = tmp_path / "held.json"
    result = invoke("download", "-c", address(source), "--output", out, *FAST_ARGS, "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["mission_items"] == 12 and report["home_source"] == "seq0"
    assert report["schema"] == 1 and report["command"] == "download"
    assert json.loads(out.read_text(encoding="utf-8"))["mission"]["home"]["lat_e7"] == (
        VEHICLE_HOME.lat_e7
    )
    result = invoke("upload", out, "-c", address(target), *FAST_ARGS)
    assert result.exit_code == 0, result.output
    assert compare_items(mission.items, target.mission[1:]) == ()


def test_download_to_waypoints(make_vehicle, tmp_path):
    vehicle = make_vehicle(ARDUPILOT)
    mission = make_mission(9)
    vehicle.set_mission((vehicle.mission[0], *mission.items))
    out = tmp_path / "held.waypoints"
    result = invoke("download", "-c", address(vehicle), "-o", out, *FAST_ARGS)
    assert result.exit_code == 0, result.output
    assert "downloaded 9 mission items" in result.stdout
    differences = compare_items(mission.items, read_mission(out).items)
    # QGC WPL text has no NaN: the unset yaw comes back as 0; everything else is exact.
    assert {(d.field, math.isnan(d.sent)) for d in differences} <= {("param4", True)}


def test_clear_and_log(make_vehicle, tmp_path):
    vehicle = make_vehicle(PX4)
    vehicle.set_mission(make_mission(4).items)
    log = tmp_path / "trace.log"
    result = invoke(
        "clear",
        "-c",
        address(vehicle),
        "--timeout",
        "0.1",
        "--heartbeat-timeout",
        "3",
        "--log",
        log,
    )
    assert result.exit_code == 0, result.output
    assert "cleared the mission" in result.stdout and vehicle.mission == ()
    lines = log.read_text(encoding="utf-8").splitlines()
    assert any(" TX MISSION_CLEAR_ALL " in line for line in lines)
    assert any(" RX MISSION_ACK " in line for line in lines)


def test_progress_line_draws_only_on_a_terminal():
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    progress = mavlink_commands.ProgressLine("upload", terminal)
    progress(0, 4)
    progress(4, 4)
    progress.close()
    assert terminal.getvalue().endswith("\rupload [##############################] 4/4\n")
    piped = io.StringIO()
    quiet = mavlink_commands.ProgressLine("upload", piped)
    quiet(4, 4)
    quiet.close()
    assert piped.getvalue() == ""


def test_parse_result_and_home():
    assert mavlink_commands.parse_result("NO_SPACE") == 4
    assert mavlink_commands.parse_result("mav_mission_denied") == 14
    assert mavlink_commands.parse_result("1") == 1
    with pytest.raises(UavplanError):
        mavlink_commands.parse_result("NOPE")
    assert mavlink_commands.parse_home("-35.1,149.2,584") == (-35.1, 149.2, 584.0)
    with pytest.raises(UavplanError):
        mavlink_commands.parse_home("1,2")


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def test_vehicle_command_serves_an_upload(tmp_path):
    """`uavplan vehicle` in its own process; this process uploads to it over UDP."""
    port = free_udp_port()
    script = (
        "import typer\n"
        "from uavplan.commands.mavlink_commands import register\n"
        "app = typer.Typer(add_completion=False)\n"
        "register(app)\n"
        "app()\n"
    )
    command = [
        sys.executable,
        "-c",
        script,
        "vehicle",
        "--listen",
        f"udpin:127.0.0.1:{port}",
        "--firmware",
        "px4",
        "--reject",
        "NO_SPACE",
        "--reject-on",
        "clear",
        "--duration",
        "3",
        "--json",
    ]
    environment = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    with subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=environment, text=True
    ) as process:
        write_json_mission(tmp_path / "m.json", 6, PX4)
        result = invoke(
            "upload",
            tmp_path / "m.json",
            "-c",
            f"udpout:127.0.0.1:{port}",
            *FAST_ARGS,
            "--heartbeat-timeout",
            "5",
        )
        assert result.exit_code == 0, result.output
        result = invoke("clear", "-c", f"udpout:127.0.0.1:{port}", "--timeout", "0.1")
        assert result.exit_code == EXIT_FAILED and "MAV_MISSION_NO_SPACE" in result.stderr
        stdout, stderr = process.communicate(timeout=20)
    assert process.returncode == 0, stderr
    summary = json.loads(stdout)
    assert summary["schema"] == 1 and summary["command"] == "vehicle"
    kinds = [event["kind"] for event in summary["events"]]
    assert kinds[:3] == ["download", "upload", "download"] and "refused" in kinds  # read first
    assert summary["mission_items"] == 6


def test_upload_from_plan_prints_unless_quiet(make_vehicle, capsys):
    vehicle = make_vehicle(ARDUPILOT)
    mission = make_mission(7)
    report = mavlink_commands.upload_from_plan(
        mission, address(vehicle), connect_options=CONNECT, transfer=FAST
    )
    assert report.verify is not None and "uploaded 7 mission items" in capsys.readouterr().out
    mavlink_commands.upload_from_plan(
        mission, address(vehicle), quiet=True, connect_options=CONNECT, transfer=FAST
    )
    assert capsys.readouterr().out == ""
    assert compare_items(mission.items, vehicle.mission[1:]) == ()


def test_plan_upload_through_the_uavplan_cli(make_vehicle, tmp_path):
    """`uavplan plan WORLD --upload CONN` end to end, as the lead wires it in uavplan.cli."""
    world = Path(__file__).resolve().parents[2] / "envs" / "A.yaml"
    help_text = CliRunner().invoke(app, ["plan", "--help"]).output
    if "--upload" not in help_text or not world.exists():
        pytest.skip("uavplan plan has no --upload (or no envs/A.yaml) in this checkout")
    vehicle = make_vehicle(ARDUPILOT)
    out = tmp_path / "result.json"
    result = CliRunner().invoke(
        app, ["plan", str(world), "--output", str(out), "--upload", address(vehicle)]
    )
    assert result.exit_code == 0, result.output
    assert "verified: the vehicle holds the same" in result.stdout
    saved = json.loads(out.read_text(encoding="utf-8"))["mission"]["items"]
    assert len(vehicle.mission) == len(saved) + 1  # + ArduPilot's home at seq 0


def test_plan_strict_never_uploads_a_violating_mission(make_vehicle, tmp_path):
    """`plan --strict --upload`: a mission outside the limits is refused before the upload."""
    from support import violating_plan_args

    from uavplan.cli import app as cli_app

    args = violating_plan_args(CliRunner(), cli_app)
    vehicle = make_vehicle(ARDUPILOT)
    result = CliRunner().invoke(cli_app, [*args, "--strict", "--upload", address(vehicle)])
    assert result.exit_code == EXIT_FAILED
    assert "--strict" in result.stderr and "nothing was uploaded" in result.stderr
    assert vehicle.events_of("upload") == [] and len(vehicle.mission) <= 1  # ArduPilot's home only
    # Without --strict the same mission is uploaded: the vehicle side of the test can see one.
    uploaded = CliRunner().invoke(cli_app, [*args, "--upload", address(vehicle)])
    assert uploaded.exit_code == 0, uploaded.output
    assert vehicle.events_of("upload") and len(vehicle.mission) > 1


def test_clear_json_is_one_versioned_object(make_vehicle):
    vehicle = make_vehicle(PX4)
    args = ["--timeout", "0.1", "--heartbeat-timeout", "3", "--json", "--types", "mission,rally"]
    result = invoke("clear", "-c", address(vehicle), *args)
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["schema"] == 1 and report["command"] == "clear" and report["ok"]
    assert report["types"] == ["mission", "rally"] and report["vehicle"]["firmware"] == PX4

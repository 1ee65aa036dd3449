"""The run API's vehicle side (uavplan.vehicle): upload, download, clear over real UDP sockets."""

from __future__ import annotations

import json

import pytest
from support import CONNECT, FAST, address, make_mission, strict_violating_run

from uavplan.errors import EXIT_FAILED, InputError, UnsafeMissionError
from uavplan.mavlink.reports import ClearReport, DownloadReport, UploadReport
from uavplan.mavlink.transfer import compare_items
from uavplan.mission.files import write_mission
from uavplan.mission.items import ARDUPILOT, PX4, FencePolygon, GeoFence, RallyPoint
from uavplan.vehicle import clear, download, upload


def fenced(count: int, firmware: str):
    mission = make_mission(count, firmware)
    home = mission.home
    square = tuple(
        (home.lat_e7 + dy, home.lon_e7 + dx)
        for dy, dx in ((-900, -900), (-900, 900), (900, 900), (900, -900))
    )
    return mission.__class__(
        items=mission.items,
        home=home,
        firmware=firmware,
        fence=GeoFence(polygons=(FencePolygon(square, True),)),
        rally=(RallyPoint(home.lat_e7 + 50, home.lon_e7 - 50, 20.0),),
    )


@pytest.mark.parametrize("firmware", [ARDUPILOT, PX4])
def test_upload_download_clear_round_trip(make_vehicle, tmp_path, firmware):
    vehicle = make_vehicle(firmware)
    mission = fenced(9, firmware)
    log = tmp_path / "link.log"
    report = upload(mission, address(vehicle), connect=CONNECT, transfer=FAST, log=log)
    assert isinstance(report, UploadReport)
    assert [part.mission_type for part in report.parts] == ["mission", "fence", "rally"]
    assert report.verify is not None and report.verify.compared == report.wire_items
    assert report.wire_items == 9 + (firmware == ARDUPILOT)  # ArduPilot: home at seq 0
    assert "MISSION_COUNT" in log.read_text(encoding="utf-8")  # the trace went to the file
    with pytest.raises(AttributeError):
        report.firmware = "px4"  # frozen

    down = download(address(vehicle), types="mission,fence,rally", connect=CONNECT, transfer=FAST)
    assert isinstance(down, DownloadReport)
    assert compare_items(mission.items, down.mission.items) == ()
    assert down.mission.fence == mission.fence and down.mission.rally == mission.rally
    as_json = json.loads(json.dumps(down.to_dict()))
    assert as_json["mission_items"] == 9 and as_json["fence_zones"] == 1
    assert as_json["rally_points"] == 1

    cleared = clear(address(vehicle), types=("mission", "rally"), connect=CONNECT, transfer=FAST)
    assert isinstance(cleared, ClearReport)
    assert [part.mission_type for part in cleared.parts] == ["mission", "rally"]
    # ArduPilot keeps its home at seq 0 through a clear
    assert len(vehicle.mission) == (firmware == ARDUPILOT) and len(vehicle.held("rally")) == 0
    assert len(vehicle.held("fence")) > 0  # not asked for: kept


def test_a_mission_file_is_read_by_its_extension(make_vehicle, tmp_path):
    vehicle = make_vehicle(PX4)
    mission = fenced(6, PX4)
    write_mission(tmp_path / "m.plan", mission)
    report = upload(tmp_path / "m.plan", address(vehicle), connect=CONNECT, transfer=FAST)
    assert [part.mission_type for part in report.parts] == ["mission", "fence", "rally"]
    assert compare_items(mission.items, vehicle.mission) == ()
    with pytest.raises(InputError, match="unknown extension"):
        upload(tmp_path / "m.txt", address(vehicle), connect=CONNECT, transfer=FAST)


def test_default_types_are_what_the_mission_holds_and_the_mission(make_vehicle):
    vehicle = make_vehicle(PX4)
    report = upload(make_mission(5, PX4), address(vehicle), connect=CONNECT, transfer=FAST)
    assert [part.mission_type for part in report.parts] == ["mission"]
    assert (
        upload(
            fenced(5, PX4), address(vehicle), connect=CONNECT, transfer=FAST, verify=False
        ).verify
        is None
    )
    assert [
        p.mission_type for p in download(address(vehicle), connect=CONNECT, transfer=FAST).parts
    ] == ["mission"]


def test_bad_types_and_log_are_input_errors_before_any_link(tmp_path):
    nowhere = "udpout:127.0.0.1:9"  # nothing answers: an error here would be a LinkError
    with pytest.raises(InputError, match="--types"):
        upload(make_mission(3), nowhere, types="mission,geofence")
    with pytest.raises(InputError, match="--log"):
        clear(nowhere, log=tmp_path / "no" / "such" / "dir.log")


def test_a_script_cannot_fly_what_strict_refuses(make_vehicle):
    """plan_mission + upload, as a script does: a --strict refusal sends nothing; the explicit
    override sends it."""
    run = strict_violating_run()
    assert not run.flyable
    vehicle = make_vehicle(ARDUPILOT)
    for what in (run, run.mission):
        with pytest.raises(UnsafeMissionError, match="nothing was sent.*limits: ") as refused:
            upload(what, address(vehicle), connect=CONNECT, transfer=FAST)
        assert refused.value.exit_code == EXIT_FAILED
    assert vehicle.events_of("upload") == [] and len(vehicle.mission) <= 1  # ArduPilot's home
    report = upload(run, address(vehicle), connect=CONNECT, transfer=FAST, allow_unsafe=True)
    assert report.verify is not None and report.verify.compared == len(run.mission.items) + 1
    assert compare_items(run.mission.items, vehicle.mission[1:]) == ()


def test_a_run_without_strict_flies(make_vehicle):
    run = strict_violating_run(strict=False)
    vehicle = make_vehicle(PX4)
    upload(run, address(vehicle), connect=CONNECT, transfer=FAST)
    assert compare_items(run.mission.items, vehicle.mission) == ()

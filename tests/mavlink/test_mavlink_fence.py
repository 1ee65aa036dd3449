"""Geofence and rally points over real UDP: upload, download, clear and verify of all three
mission types against the emulated vehicle (ArduPilot and PX4), a vehicle that refuses a
fence, and the commands' --types."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from support import CONNECT, FAST, address, make_mission
from test_mavlink_commands import FAST_ARGS, invoke

from uavplan.emulator import Faults, Rejection
from uavplan.errors import EXIT_FAILED
from uavplan.mavlink.transfer import (
    HOLDS_NEW,
    HOLDS_OTHER,
    MAV_MISSION_DENIED,
    UploadIncompleteError,
    clear_mission,
    compare_items,
    download_mission,
    types_held,
    upload_mission,
)
from uavplan.mission.fence import fence_items, rally_items
from uavplan.mission.files import read_mission, write_mission
from uavplan.mission.items import (
    ARDUPILOT,
    PX4,
    FenceCircle,
    FencePolygon,
    GeoFence,
    RallyPoint,
)

FIRMWARES = (ARDUPILOT, PX4)


def fenced_mission(firmware: str = PX4):
    mission = make_mission(10, firmware)
    lat, lon = mission.home.lat_e7, mission.home.lon_e7
    fence = GeoFence(
        polygons=(
            FencePolygon(
                (
                    (lat - 900, lon - 900),
                    (lat - 900, lon + 9000),
                    (lat + 9000, lon + 9000),
                    (lat + 9000, lon - 900),
                ),
                inclusion=True,
            ),
            FencePolygon(
                ((lat + 300, lon + 300), (lat + 300, lon + 500), (lat + 500, lon + 400)),
                inclusion=False,
            ),
        ),
        circles=(FenceCircle((lat + 2000, lon + 2000), 1.5, inclusion=False),),
    )
    rally = (RallyPoint(lat + 10, lon + 20, 12.5), RallyPoint(lat - 30, lon + 40, 8.0))
    return replace(mission, fence=fence, rally=rally)


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_mission_fence_and_rally_round_trip(make_vehicle, firmware):
    vehicle = make_vehicle(firmware)
    mission = fenced_mission(firmware)
    assert types_held(mission) == ("mission", "fence", "rally")
    report = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert [p.mission_type for p in report.parts] == ["mission", "fence", "rally"]
    fence_part, rally_part = report.part("fence"), report.part("rally")
    # ArduPilot's home at seq 0 is the mission type's only.
    assert report.home_at_seq0 == (firmware == ARDUPILOT)
    assert not fence_part.home_at_seq0 and not rally_part.home_at_seq0
    assert fence_part.wire_items == 8 and rally_part.wire_items == 2
    assert fence_part.verify.compared == 8 and not fence_part.verify.skipped_seq0
    assert vehicle.held("fence") == fence_items(mission.fence)
    assert vehicle.held("rally") == rally_items(mission.rally)

    down = download_mission(
        address(vehicle),
        types=("mission", "fence", "rally"),
        connect_options=CONNECT,
        transfer=FAST,
    )
    assert down.mission.fence == mission.fence and down.mission.rally == mission.rally
    assert compare_items(mission.items, down.mission.items) == ()

    clear_mission(address(vehicle), types=("fence",), connect_options=CONNECT, transfer=FAST)
    assert vehicle.held("fence") == () and vehicle.held("rally") == rally_items(mission.rally)
    assert (
        compare_items(
            mission.items, vehicle.mission[1:] if firmware == ARDUPILOT else vehicle.mission
        )
        == ()
    )


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_a_vehicle_that_refuses_a_fence(make_vehicle, firmware):
    faults = Faults(reject=Rejection(MAV_MISSION_DENIED, on="count", mission_type="fence"))
    vehicle = make_vehicle(firmware, faults)
    mission = fenced_mission(firmware)
    with pytest.raises(UploadIncompleteError) as caught:
        upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)
    message = str(caught.value)
    assert "refused the fence upload: MAV_MISSION_DENIED" in message
    assert "the vehicle now holds: mission the new one" in message
    assert caught.value.exit_code == EXIT_FAILED
    # The mission went first and is held; the fence is not; the rally was never tried.
    assert len(vehicle.held("mission")) == len(mission.items) + (firmware == ARDUPILOT)
    assert vehicle.held("fence") == ()
    report = caught.value.report
    assert [(h.mission_type, h.state) for h in report.holdings] == [
        ("mission", HOLDS_NEW),
        ("fence", HOLDS_OTHER),
        ("rally", HOLDS_OTHER),
    ]
    assert not report.complete and report.holdings[1].items == 0


def test_a_failed_upload_resumes_where_the_vehicle_says(make_vehicle, open_session):
    """Rerunning the upload skips the types the vehicle holds already, by a read-back."""
    vehicle = make_vehicle(PX4)
    mission = fenced_mission()
    vehicle.set_mission(mission.items)  # as a first run that failed after the mission
    session = open_session(vehicle)
    report = upload_mission(mission, session, transfer=FAST)
    assert [part.already_held for part in report.parts] == [True, False, False]
    assert report.complete and report.parts[0].verify is not None
    assert [event.kind for event in vehicle.events][:1] == ["download"]
    assert len(vehicle.events_of("upload")) == 2  # the fence and the rally, not the mission
    assert vehicle.held("fence") == fence_items(mission.fence)


def test_types_choose_what_goes_up(make_vehicle):
    vehicle = make_vehicle(PX4)
    mission = fenced_mission()
    report = upload_mission(
        mission, address(vehicle), types=("rally",), connect_options=CONNECT, transfer=FAST
    )
    assert [p.mission_type for p in report.parts] == ["rally"]
    assert vehicle.held("mission") == () and vehicle.held("fence") == ()


def test_upload_and_download_commands_with_types(make_vehicle, tmp_path):
    vehicle = make_vehicle(ARDUPILOT)
    mission = fenced_mission(ARDUPILOT)
    write_mission(tmp_path / "m.plan", mission)
    result = invoke("upload", tmp_path / "m.plan", "-c", address(vehicle), *FAST_ARGS)
    assert result.exit_code == 0, result.output
    assert "uploaded 8 fence items" in result.stdout and "uploaded 2 rally items" in result.stdout
    assert "verified: the vehicle holds the same 8 fence items" in result.stdout

    result = invoke(
        "download",
        "-c",
        address(vehicle),
        "-o",
        tmp_path / "back.plan",
        *FAST_ARGS,
        "--types",
        "mission,fence,rally",
        "--json",
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["types"] == ["mission", "fence", "rally"]
    assert report["fence_zones"] == 3 and report["rally_points"] == 2
    back = read_mission(tmp_path / "back.plan")
    assert back.fence == mission.fence and back.rally == mission.rally

    result = invoke(
        "clear",
        "-c",
        address(vehicle),
        "--timeout",
        "0.1",
        "--heartbeat-timeout",
        "3",
        "--types",
        "fence,rally",
    )
    assert result.exit_code == 0, result.output
    assert "cleared the fence, rally" in result.stdout
    assert vehicle.held("fence") == () and vehicle.held("rally") == ()

    result = invoke(
        "upload",
        tmp_path / "m.plan",
        "-c",
        address(vehicle),
        *FAST_ARGS,
        "--types",
        "mission,geofence",
    )
    assert result.exit_code == 2 and "--types" in result.output


def test_upload_json_says_how_the_final_ack_went(make_vehicle, tmp_path):
    vehicle = make_vehicle(ARDUPILOT, Faults(drop_final_acks=1))
    write_mission(tmp_path / "m.plan", fenced_mission(ARDUPILOT))
    result = invoke("upload", tmp_path / "m.plan", "-c", address(vehicle), *FAST_ARGS, "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["final_ack"] == "lost" and report["parts"]["mission"]["final_ack"] == "lost"
    assert report["parts"]["fence"]["final_ack"] == "received"
    assert report["parts"]["fence"]["verify"]["compared"] == 8


def test_a_waypoints_file_says_it_holds_the_mission_only(tmp_path):
    warnings: list[str] = []
    write_mission(tmp_path / "m.waypoints", fenced_mission(), on_warning=warnings.append)
    assert warnings == [
        f"{tmp_path / 'm.waypoints'}: a .waypoints file holds the mission only: the geofence "
        "(3 zones) and 2 rally points not written (a .plan keeps them)"
    ]
    assert read_mission(tmp_path / "m.waypoints").fence.empty


def test_an_upload_failing_at_the_fence_reports_each_type_then_resumes(make_vehicle, tmp_path):
    refusing = make_vehicle(PX4, Faults(reject=Rejection(MAV_MISSION_DENIED, mission_type="fence")))
    mission = fenced_mission(PX4)
    write_mission(tmp_path / "m.plan", mission)
    result = invoke("upload", tmp_path / "m.plan", "-c", address(refusing), *FAST_ARGS, "--json")
    assert result.exit_code == EXIT_FAILED
    report = json.loads(result.stdout)
    assert report["ok"] is False and "MAV_MISSION_DENIED" in report["error"]
    assert {name: held["state"] for name, held in report["holds"].items()} == {
        "mission": "new",
        "fence": "other",
        "rally": "other",
    }
    assert result.stderr.count("\n") == 1 and "the vehicle now holds" in result.stderr
    # The same command on a vehicle holding the mission already: only fence and rally go up.
    vehicle = make_vehicle(PX4)
    vehicle.set_mission(mission.items)
    result = invoke("upload", tmp_path / "m.plan", "-c", address(vehicle), *FAST_ARGS, "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["parts"]["mission"]["final_ack"] == "not uploaded"
    assert report["parts"]["fence"]["final_ack"] == "received"
    assert set(report["restarts"]) == {"mission", "fence", "rally"}
    assert [e.kind for e in vehicle.events_of("upload")] == ["upload", "upload"]

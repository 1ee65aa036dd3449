"""Against an independent vehicle side: MAVSDK's MissionRawServer (C++), not our emulator.

MAVSDK (the ``mavsdk`` wheel bundles the C++ library) runs as an autopilot (system 1,
component 1) on ``udpin://127.0.0.1:PORT``; uavplan uploads, verifies, downloads and clears
over UDP with the spec's default timeouts. The items MAVSDK hands its application must be
exactly the ones sent, numbered 0..n-1, with MISSION_ITEM_INT's integer positions and the
plain global frames (common.xml supersedes the _INT ones), and MAVSDK must log no protocol
complaint.
"""

from __future__ import annotations

import math
import queue
import socket
import struct
from dataclasses import dataclass, field, replace

import pytest
from support import MISSION_HOME, make_mission

mavsdk = pytest.importorskip(
    "mavsdk",
    reason="the independent vehicle side (MAVSDK MissionRawServer) needs `pip install mavsdk`",
)
from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk  # noqa: E402
from mavsdk.plugins.mission_raw_server import (  # noqa: E402
    MissionRawServer,
    MissionRawServerResult,
)

from uavplan.mavlink.link import ConnectOptions, Session, connect  # noqa: E402
from uavplan.mavlink.transfer import (  # noqa: E402
    clear_mission,
    compare_items,
    download_mission,
    upload_mission,
    wire_frame,
)
from uavplan.mission.items import ARDUPILOT, PX4, Frame, Mission  # noqa: E402

MAV_FRAME_GLOBAL = int(Frame.GLOBAL)


@dataclass
class MavsdkVehicle:
    port: int
    incoming: queue.Queue = field(default_factory=queue.Queue)
    clears: queue.Queue = field(default_factory=queue.Queue)
    complaints: list = field(default_factory=list)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.fixture
def mavsdk_vehicle():
    vehicle = MavsdkVehicle(port=0)

    def on_log(level, message, file, line):
        if level >= mavsdk.LogLevel.WARN:
            vehicle.complaints.append(f"{level.name}: {message} ({file}:{line})")
        return True  # keep MAVSDK's own console output out of the test log

    mavsdk.log_subscribe(on_log)
    instance = None
    for _ in range(5):  # the port is free when probed; retry in the rare race
        vehicle.port = _free_udp_port()
        instance = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
        if instance.add_any_connection(f"udpin://127.0.0.1:{vehicle.port}") == (
            ConnectionResult.SUCCESS
        ):
            break
        instance.destroy()
        instance = None
    assert instance is not None, "MAVSDK could not bind a UDP port"
    server = MissionRawServer(instance.server_component())
    server.subscribe_incoming_mission(lambda r, plan, _: vehicle.incoming.put((r, plan)))
    server.subscribe_clear_all(lambda mission_type, _: vehicle.clears.put(mission_type))
    try:
        yield vehicle
    finally:
        instance.destroy()
        mavsdk.log_unsubscribe()


@pytest.fixture
def session(mavsdk_vehicle):
    # MAVSDK beats once a second: allow a few.
    opened = connect(f"udpout:127.0.0.1:{mavsdk_vehicle.port}", ConnectOptions(heartbeat_timeout=5))
    yield opened
    opened.close()


def _f32(value: float) -> float:
    return struct.unpack("<f", struct.pack("<f", value))[0]


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or _f32(a) == _f32(b)


def received_items(vehicle: MavsdkVehicle) -> list:
    result, plan = vehicle.incoming.get(timeout=5)
    assert result == MissionRawServerResult.SUCCESS
    return plan.mission_items


def assert_mavsdk_holds(raw: list, sent: tuple, first_seq: int = 0) -> None:
    """MAVSDK's items are exactly ``sent``, in order, as MISSION_ITEM_INT carries them."""
    assert [item.seq for item in raw] == list(range(first_seq, first_seq + len(sent)))
    for got, want in zip(raw, sent, strict=True):
        assert (got.command, got.frame, got.mission_type) == (
            want.command,
            wire_frame(want.frame),
            0,
        )
        assert (got.x, got.y) == (want.lat_e7, want.lon_e7)
        assert _same(got.z, want.alt_m) and bool(got.autocontinue) == want.autocontinue
        params = (got.param1, got.param2, got.param3, got.param4)
        assert all(_same(a, b) for a, b in zip(params, want.params, strict=True))
        assert got.current == (1 if got.seq == 0 else 0)


def test_upload_verify_download_clear_against_mavsdk(mavsdk_vehicle, session):
    assert session.vehicle.firmware == PX4 and session.vehicle.detected_firmware is None
    mission = make_mission(40)
    report = upload_mission(mission, session)  # the spec's default timeouts and retries
    assert report.verify is not None and report.verify.compared == 40
    assert not report.home_at_seq0  # MAV_AUTOPILOT_GENERIC: the plain spec, no home item
    assert_mavsdk_holds(received_items(mavsdk_vehicle), mission.items)

    downloaded = download_mission(session)
    assert compare_items(mission.items, downloaded.mission.items) == ()

    clear_mission(session)
    assert mavsdk_vehicle.clears.get(timeout=5) == 0
    assert download_mission(session).mission.items == ()
    assert mavsdk_vehicle.complaints == []


def test_ardupilot_policy_against_mavsdk(mavsdk_vehicle, session):
    as_ardupilot = Session(
        session.link, replace(session.vehicle, firmware=ARDUPILOT, firmware_overridden=True)
    )
    mission = make_mission(12, ARDUPILOT)
    report = upload_mission(mission, as_ardupilot)
    assert report.home_at_seq0 and report.verify is not None
    raw = received_items(mavsdk_vehicle)
    assert len(raw) == 13 and raw[0].frame == MAV_FRAME_GLOBAL
    assert (raw[0].x, raw[0].y, _f32(raw[0].z)) == (
        MISSION_HOME.lat_e7,
        MISSION_HOME.lon_e7,
        _f32(MISSION_HOME.alt_amsl_m),
    )
    assert raw[0].seq == 0 and raw[0].current == 1
    assert_mavsdk_holds(raw[1:], mission.items, first_seq=1)
    assert mavsdk_vehicle.complaints == []


def test_an_empty_mission_against_mavsdk(mavsdk_vehicle, session):
    # Verify on, the vehicle is read first: it holds no items, so nothing would be uploaded.
    assert upload_mission(Mission(items=()), session).main.already_held
    report = upload_mission(Mission(items=()), session, verify=False)
    assert report.wire_items == 0
    result, plan = mavsdk_vehicle.incoming.get(timeout=5)
    assert result == MissionRawServerResult.SUCCESS and plan.mission_items == []
    assert mavsdk_vehicle.complaints == []


@pytest.mark.parametrize("firmware", (PX4, ARDUPILOT))
def test_fence_and_rally_round_trip_against_mavsdk(mavsdk_vehicle, session, firmware):
    from test_mavlink_fence import fenced_mission

    from uavplan.mission.fence import fence_items, rally_items

    policy = Session(
        session.link,
        replace(session.vehicle, firmware=firmware, firmware_overridden=firmware != PX4),
    )
    mission = fenced_mission(firmware)
    report = upload_mission(mission, policy)  # mission, fence, rally; the spec's timeouts
    assert [part.mission_type for part in report.parts] == ["mission", "fence", "rally"]
    assert all(part.verify is not None for part in report.parts)
    # MAVSDK hands each type to its application, numbered from 0, with its mission_type;
    # only the mission type carries ArduPilot's home at seq 0.
    received = [mavsdk_vehicle.incoming.get(timeout=5) for _ in range(3)]
    assert all(result == MissionRawServerResult.SUCCESS for result, _ in received)
    mission_raw, fence_raw, rally_raw = (plan.mission_items for _, plan in received)
    assert len(mission_raw) == len(mission.items) + (firmware == ARDUPILOT)
    for raw, sent, kind in (
        (fence_raw, fence_items(mission.fence), 1),
        (rally_raw, rally_items(mission.rally), 2),
    ):
        assert [item.seq for item in raw] == list(range(len(sent)))
        assert all(item.mission_type == kind for item in raw)
        assert [(i.command, i.frame, i.x, i.y) for i in raw] == [
            (s.command, s.frame, s.lat_e7, s.lon_e7) for s in sent
        ]
        assert [_f32(i.param1) for i in raw] == [_f32(s.params[0]) for s in sent]

    downloaded = download_mission(policy, types=("mission", "fence", "rally"))
    assert downloaded.mission.fence == mission.fence
    assert downloaded.mission.rally == mission.rally
    assert compare_items(mission.items, downloaded.mission.items) == ()

    clear_mission(policy, types=("fence", "rally"))
    assert {mavsdk_vehicle.clears.get(timeout=5) for _ in range(2)} == {1, 2}
    assert mavsdk_vehicle.complaints == []


@pytest.mark.parametrize(
    "frame", [Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL, Frame.GLOBAL_TERRAIN_ALT]
)
def test_each_altitude_frame_against_mavsdk(mavsdk_vehicle, session, frame):
    # Issue 23: an upload in each altitude frame is taken as sent and reads back equal. Frame
    # 10 is ArduPilot's only, so the session behaves as ArduPilot for all three.
    as_ardupilot = Session(
        session.link, replace(session.vehicle, firmware=ARDUPILOT, firmware_overridden=True)
    )
    base = make_mission(10, ARDUPILOT)
    items = tuple(replace(i, frame=int(frame)) if i.has_position else i for i in base.items)
    mission = replace(base, items=items)
    report = upload_mission(mission, as_ardupilot)
    assert report.verify is not None and report.verify.compared == len(items) + 1
    raw = received_items(mavsdk_vehicle)
    assert_mavsdk_holds(raw[1:], mission.items, first_seq=1)
    assert {item.frame for item in raw[1:]} >= {int(frame)}
    assert mavsdk_vehicle.complaints == []

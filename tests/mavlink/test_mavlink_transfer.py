"""Upload, download, verify and clear over real UDP sockets against the emulated vehicle."""

from __future__ import annotations

import time

import pytest
from support import (
    CONNECT,
    FAST,
    MISSION_HOME,
    PATIENT,
    VEHICLE_HOME,
    address,
    make_mission,
    vehicle_options,
)

from uavplan.emulator import EmulatedVehicle, Faults, Rejection
from uavplan.errors import EXIT_FAILED, EXIT_LINK, LinkError, VehicleRefusedError
from uavplan.mavlink.link import ConnectOptions, Link, Session
from uavplan.mavlink.transfer import (
    MAV_MISSION_DENIED,
    MAV_MISSION_INVALID_PARAM1,
    MAV_MISSION_INVALID_SEQUENCE,
    MAV_MISSION_NO_SPACE,
    MAV_MISSION_UNSUPPORTED_FRAME,
    TransferOptions,
    VerifyError,
    clear_mission,
    compare_items,
    download_mission,
    home_item,
    upload_mission,
)
from uavplan.mission.items import ARDUPILOT, PX4, Mission

FIRMWARES = (ARDUPILOT, PX4)


def held_mission_items(vehicle: EmulatedVehicle, firmware: str) -> tuple:
    """What the vehicle holds, without ArduPilot's home at seq 0."""
    held = vehicle.mission
    return held[1:] if firmware == ARDUPILOT else held


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_upload_and_verify_on_a_clean_link(make_vehicle, firmware):
    vehicle = make_vehicle(firmware)
    mission = make_mission(40)
    report = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)

    assert report.vehicle.firmware == firmware and not report.vehicle.firmware_overridden
    assert report.verify is not None and report.verify.compared == report.wire_items
    # The test vehicle re-requests after 10 ms, in a thread of this process: on a loaded
    # machine one of its timers may fire before the answer; nothing more.
    assert report.stats.resends + report.stats.repeated_requests <= 3
    assert report.main.restarts == 0 and report.verify.stats.restarts == 0
    assert compare_items(mission.items, held_mission_items(vehicle, firmware)) == ()
    assert len(vehicle.events_of("upload")) == 1


def test_ardupilot_gets_the_mission_home_at_seq0_and_px4_does_not(make_vehicle):
    mission = make_mission(10)
    ardupilot, px4 = make_vehicle(ARDUPILOT), make_vehicle(PX4)

    report = upload_mission(mission, address(ardupilot), connect_options=CONNECT, transfer=FAST)
    assert report.home_at_seq0 and report.wire_items == len(mission.items) + 1
    received = ardupilot.received
    assert compare_items((home_item(MISSION_HOME), *mission.items), received) == ()
    # The vehicle keeps its own home at seq 0; verify passes because it skips seq 0.
    assert ardupilot.mission[0] == home_item(VEHICLE_HOME)
    assert report.verify is not None and report.verify.skipped_seq0

    report = upload_mission(mission, address(px4), connect_options=CONNECT, transfer=FAST)
    assert not report.home_at_seq0 and report.wire_items == len(mission.items)
    assert compare_items(mission.items, px4.received) == ()
    assert report.verify is not None and not report.verify.skipped_seq0


def test_firmware_can_be_overridden(make_vehicle):
    vehicle = make_vehicle(PX4)
    mission = make_mission(5)
    options = ConnectOptions(heartbeat_timeout=3.0, firmware=ARDUPILOT)
    report = upload_mission(mission, address(vehicle), connect_options=options, transfer=FAST)
    assert report.vehicle.firmware_overridden and report.firmware == ARDUPILOT
    assert len(vehicle.received) == len(mission.items) + 1  # a home item went to seq 0


def test_300_items_upload_and_verify_with_20_percent_loss_each_way(make_vehicle):
    faults = Faults(loss_to_vehicle=0.2, loss_to_gcs=0.2, seed=3)
    vehicle = make_vehicle(PX4, faults)
    mission = make_mission(300)
    report = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=PATIENT)

    assert report.verify is not None and report.verify.compared == 300
    assert compare_items(mission.items, vehicle.mission) == ()
    # The faults really happened, and were recovered from.
    assert vehicle.counts["dropped_in"] > 60 and vehicle.counts["dropped_out"] > 60
    assert report.verify.stats.resends > 0 and report.stats.repeated_requests > 0


@pytest.mark.parametrize("seed", range(4))
def test_lossy_ardupilot_upload_is_verified(make_vehicle, seed):
    """ArduPilot does not answer a repeated last item: a lost final ACK is resolved by the
    read-back, so every lossy upload ends verified."""
    faults = Faults(loss_to_vehicle=0.2, loss_to_gcs=0.2, seed=11 + seed)
    vehicle = make_vehicle(ARDUPILOT, faults)
    mission = make_mission(40)
    patient = TransferOptions(timeout=0.05, item_timeout=0.01, retries=25)
    report = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=patient)
    assert report.verify is not None
    assert compare_items(mission.items, vehicle.mission[1:]) == ()


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_duplicates_and_delays_do_no_harm(make_vehicle, firmware):
    """PX4 drops a download when a late duplicate asks out of order: the read-back asks for
    the list again; ArduPilot serves any item at any time."""
    faults = Faults(duplicate=0.1, delay=0.05, delay_s=(0.001, 0.02), seed=5)
    vehicle = make_vehicle(firmware, faults)
    mission = make_mission(40)
    report = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)

    assert vehicle.counts["duplicated"] > 5 and vehicle.counts["delayed"] > 5
    assert report.stats.repeated_requests > 0  # duplicated requests were answered again
    assert report.verify is not None
    if firmware == ARDUPILOT:
        assert report.verify.stats.restarts == 0
    else:
        dropped = vehicle.events_of("download-failed")
        assert report.verify.stats.restarts >= len(dropped) - 1  # the pre-check read too
    assert compare_items(mission.items, held_mission_items(vehicle, firmware)) == ()
    assert len(vehicle.events_of("upload")) == 1


def test_a_silent_vehicle_times_out_within_the_configured_bound(make_vehicle):
    vehicle = make_vehicle(PX4, Faults(silent=True))
    transfer = TransferOptions(timeout=0.1, item_timeout=0.01, retries=3)
    bound = transfer.attempts * transfer.timeout
    started = time.monotonic()
    with pytest.raises(LinkError) as caught:
        upload_mission(
            make_mission(5), address(vehicle), connect_options=CONNECT, transfer=transfer
        )
    elapsed = time.monotonic() - started
    assert "no MISSION_REQUEST" in str(caught.value) and "4 tries" in str(caught.value)
    assert caught.value.exit_code == EXIT_LINK
    assert bound <= elapsed < bound + 1.5  # (connecting takes a few heartbeats, 20 ms apart)


def test_no_heartbeat_times_out_within_the_configured_bound(make_vehicle):
    vehicle = make_vehicle(PX4, Faults(no_heartbeat=True))
    started = time.monotonic()
    with pytest.raises(LinkError, match="no vehicle heartbeat") as caught:
        upload_mission(
            make_mission(5), address(vehicle), connect_options=ConnectOptions(heartbeat_timeout=0.3)
        )
    assert 0.3 <= time.monotonic() - started < 1.3
    assert caught.value.exit_code == EXIT_LINK


@pytest.mark.parametrize(
    ("firmware", "rejection", "name"),
    [
        (PX4, Rejection(MAV_MISSION_NO_SPACE, on="count"), "MAV_MISSION_NO_SPACE"),
        (ARDUPILOT, Rejection(MAV_MISSION_DENIED, on="count"), "MAV_MISSION_DENIED"),
        (
            PX4,
            Rejection(MAV_MISSION_INVALID_PARAM1, on="item", seq=4),
            "MAV_MISSION_INVALID_PARAM1",
        ),
        (
            ARDUPILOT,
            Rejection(MAV_MISSION_UNSUPPORTED_FRAME, on="item", seq=2),
            "UNSUPPORTED_FRAME",
        ),
        # ArduPilot's INVALID_SEQUENCE does not end a transfer by itself; once the vehicle
        # stops asking, the refusal is still reported by name (exit 1, not a timeout).
        (ARDUPILOT, Rejection(MAV_MISSION_INVALID_SEQUENCE, on="item", seq=3), "INVALID_SEQUENCE"),
    ],
)
def test_a_rejection_is_reported_by_name(make_vehicle, firmware, rejection, name):
    vehicle = make_vehicle(firmware, Faults(reject=rejection))
    before = vehicle.mission
    with pytest.raises(VehicleRefusedError, match=name) as caught:
        upload_mission(make_mission(10), address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert caught.value.exit_code == EXIT_FAILED
    assert vehicle.mission == before  # nothing stored
    assert vehicle.events_of("refused")


def test_a_mission_too_large_for_the_vehicle_is_no_space(make_vehicle):
    vehicle = make_vehicle(PX4, max_items=15)
    with pytest.raises(VehicleRefusedError, match="MAV_MISSION_NO_SPACE"):
        upload_mission(make_mission(16), address(vehicle), connect_options=CONNECT, transfer=FAST)


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_a_vehicle_rebooting_mid_upload_is_recovered_by_a_new_count(make_vehicle, firmware):
    """The vehicle forgets the transfer: PX4 answers the next item with MAV_MISSION_ERROR,
    ArduPilot ignores it and neither asks again. The upload begins anew and ends verified."""
    vehicle = make_vehicle(firmware, Faults(restart_after_items=30, restart_downtime_s=0.05))
    mission = make_mission(60)
    report = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert vehicle.events_of("restart") and len(vehicle.events_of("upload")) == 1
    assert report.main.restarts >= 1 and report.to_dict()["restarts"]["mission"] >= 1
    held = vehicle.mission[1:] if firmware == ARDUPILOT else vehicle.mission
    assert compare_items(mission.items, held) == ()


def test_verify_catches_a_vehicle_that_stores_one_item_wrongly(make_vehicle):
    vehicle = make_vehicle(PX4, Faults(corrupt_seq=17))
    mission = make_mission(30)
    with pytest.raises(VerifyError) as caught:
        upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)
    (difference,) = caught.value.differences
    assert difference.seq == 17 and difference.field == "lat_e7 (x)"
    assert difference.held == difference.sent + 1  # one 1e-7 degree
    assert caught.value.exit_code == EXIT_FAILED

    # Without the read-back the same upload "succeeds": the verify step is what caught it.
    report = upload_mission(
        mission, address(vehicle), connect_options=CONNECT, transfer=FAST, verify=False
    )
    assert report.verify is None


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_legacy_mission_request_is_answered_with_mission_item_int(make_vehicle, firmware):
    vehicle = make_vehicle(firmware, legacy_requests=True)
    lines: list[str] = []
    mission = make_mission(8)
    report = upload_mission(
        mission, address(vehicle), connect_options=CONNECT, transfer=FAST, trace=lines.append
    )
    received = [line for line in lines if " RX MISSION_REQUEST " in line]
    sent_items = [line for line in lines if " TX MISSION_ITEM_INT " in line]
    assert len(received) >= len(vehicle.received)
    # One item each request, and the early resends (a request slow to come, on a loaded
    # machine) on top.
    assert len(received) <= len(sent_items) <= len(received) + report.stats.resends
    assert not any(" TX MISSION_ITEM " in line for line in lines)
    assert compare_items(mission.items, held_mission_items(vehicle, firmware)) == ()


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_download_gives_back_the_mission_and_its_home(make_vehicle, open_session, firmware):
    vehicle = make_vehicle(firmware)
    mission = make_mission(25)
    session = open_session(vehicle)
    upload_mission(mission, session, transfer=FAST, verify=False)
    report = download_mission(session, transfer=FAST)

    assert compare_items(mission.items, report.mission.items) == ()
    assert report.mission.firmware == firmware
    # ArduPilot: the vehicle's home from seq 0; PX4: from HOME_POSITION.
    assert report.mission.home == VEHICLE_HOME
    assert report.home_source == ("seq0" if firmware == ARDUPILOT else "HOME_POSITION")


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_clear(make_vehicle, open_session, firmware):
    vehicle = make_vehicle(firmware)
    session = open_session(vehicle)
    upload_mission(make_mission(12), session, transfer=FAST)
    clear_mission(session, transfer=FAST)
    assert len(vehicle.events_of("clear")) == 1
    assert download_mission(session, transfer=FAST).mission.items == ()
    assert vehicle.mission == ((home_item(VEHICLE_HOME),) if firmware == ARDUPILOT else ())


def test_a_refused_clear_is_reported_by_name(make_vehicle):
    vehicle = make_vehicle(PX4, Faults(reject=Rejection(MAV_MISSION_DENIED, on="clear")))
    with pytest.raises(VehicleRefusedError, match="MAV_MISSION_DENIED"):
        clear_mission(address(vehicle), connect_options=CONNECT, transfer=FAST)


def test_a_refused_download_is_reported_by_name(make_vehicle):
    vehicle = make_vehicle(PX4, Faults(reject=Rejection(MAV_MISSION_DENIED, on="download")))
    with pytest.raises(VehicleRefusedError, match="refused the download: MAV_MISSION_DENIED"):
        download_mission(address(vehicle), connect_options=CONNECT, transfer=FAST)


def test_an_empty_mission_uploads_as_a_count_of_zero(make_vehicle):
    vehicle = make_vehicle(PX4)
    vehicle.set_mission(make_mission(5).items)
    report = upload_mission(
        Mission(items=()), address(vehicle), connect_options=CONNECT, transfer=FAST
    )
    assert report.wire_items == 0 and vehicle.mission == ()


def test_target_system_picks_one_vehicle_among_several():
    """Two vehicles talk to one ground station listening on udpin; only system 2 is used."""
    link = Link("udpin:127.0.0.1:0")
    vehicles = [
        EmulatedVehicle(
            f"udpout:127.0.0.1:{link.port}", vehicle_options(PX4, system=system)
        ).start()
        for system in (1, 2)
    ]
    try:
        vehicle = link.wait_vehicle(ConnectOptions(heartbeat_timeout=3.0, target_system=2))
        assert vehicle.system == 2
        mission = make_mission(10)
        upload_mission(mission, Session(link, vehicle), transfer=FAST)
        assert vehicles[0].mission == ()
        assert compare_items(mission.items, vehicles[1].mission) == ()
    finally:
        for emulated in vehicles:
            emulated.stop()
        link.close()


def test_a_missing_target_system_is_a_link_error(make_vehicle):
    vehicle = make_vehicle(PX4)
    options = ConnectOptions(heartbeat_timeout=0.3, target_system=9)
    with pytest.raises(LinkError, match="from system 9") as caught:
        upload_mission(make_mission(4), address(vehicle), connect_options=options)
    assert "1/1" in str(caught.value)  # says which autopilots it did hear


def test_tcp_link():
    with EmulatedVehicle("tcpin:127.0.0.1:0", vehicle_options(ARDUPILOT)) as vehicle:
        mission = make_mission(20)
        report = upload_mission(
            mission, f"tcp:127.0.0.1:{vehicle.port}", connect_options=CONNECT, transfer=FAST
        )
        assert report.verify is not None
        assert compare_items(mission.items, vehicle.mission[1:]) == ()


def test_a_connection_that_cannot_open_is_a_link_error():
    with Link("udpin:127.0.0.1:0") as taken:
        with pytest.raises(LinkError, match="cannot open"):
            upload_mission(make_mission(3), f"tcp:127.0.0.1:{taken.port}", transfer=FAST)

"""A lost final MISSION_ACK is resolved by reading the mission back, never by a shrug.

Over real UDP against the emulated vehicle (which can leave out the final ACK of its first
uploads), and against the machines alone for the vehicle that is still receiving.
"""

from __future__ import annotations

import pytest
from support import CONNECT, FAST, address, make_mission
from test_mavlink_machines import DIALECT, OPTIONS, PEER, ack, request, wire

from uavplan.emulator import Faults, Rejection
from uavplan.errors import EXIT_FAILED, EXIT_LINK, LinkError, UavplanError
from uavplan.mavlink.machines import DownloadMachine, Step, UploadMachine
from uavplan.mavlink.protocol import MAV_MISSION_ACCEPTED, MAV_MISSION_DENIED
from uavplan.mavlink.transfer import (
    FINAL_ACK_LOST,
    FINAL_ACK_RECEIVED,
    VerifyError,
    compare_items,
    upload_mission,
)
from uavplan.mission.items import ARDUPILOT, PX4

FIRMWARES = (ARDUPILOT, PX4)


def held(vehicle, firmware):
    return vehicle.mission[1:] if firmware == ARDUPILOT else vehicle.mission


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_a_lost_final_ack_ends_verified_when_the_vehicle_holds_the_mission(make_vehicle, firmware):
    vehicle = make_vehicle(firmware, Faults(drop_final_acks=1))
    mission = make_mission(19)
    report = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert vehicle.events_of("ack-dropped")  # the fault happened
    part = report.part("mission")
    assert part is not None
    if firmware == ARDUPILOT:
        # ArduPilot does not answer the repeated last item: the read-back decides, after
        # one timeout rather than all the retries.
        assert part.final_ack == FINAL_ACK_LOST and part.ack_lost
        assert report.stats.elapsed_s < 2 * FAST.timeout
    else:
        # PX4 answers the repeated last item with its ACK again.
        assert part.final_ack == FINAL_ACK_RECEIVED and report.stats.resends >= 1
    assert report.verify is not None and report.verify.compared == report.wire_items
    assert compare_items(mission.items, held(vehicle, firmware)) == ()

    again = upload_mission(mission, address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert again.main.already_held  # read back equal: not uploaded again
    other = make_mission(18)
    again = upload_mission(other, address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert again.main.final_ack == FINAL_ACK_RECEIVED  # only the first ACK was dropped


@pytest.mark.parametrize("firmware", FIRMWARES)
def test_a_lost_final_ack_and_a_different_mission_is_a_failure(make_vehicle, firmware):
    vehicle = make_vehicle(firmware, Faults(drop_final_acks=1, corrupt_seq=5))
    with pytest.raises(VerifyError) as caught:
        upload_mission(make_mission(12), address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert caught.value.exit_code == EXIT_FAILED
    if firmware == ARDUPILOT:
        # The read-back after the lost ACK differed: the vehicle evidently did not take the
        # upload, so it went again; its ACK came, and the verify that followed differed too.
        assert len(vehicle.events_of("upload")) == 2
    assert "the vehicle holds a different mission" in str(caught.value)
    (difference,) = caught.value.differences
    assert difference.seq == 5 and difference.field == "lat_e7 (x)"


def test_a_lost_final_ack_and_a_failed_read_back_is_a_link_failure(make_vehicle):
    faults = Faults(drop_final_acks=1, reject=Rejection(MAV_MISSION_DENIED, on="download"))
    vehicle = make_vehicle(ARDUPILOT, faults)
    with pytest.raises(UavplanError) as caught:
        upload_mission(make_mission(8), address(vehicle), connect_options=CONNECT, transfer=FAST)
    assert isinstance(caught.value, LinkError) and caught.value.exit_code == EXIT_LINK
    message = str(caught.value)
    assert "read-back failed too" in message and "may or may not hold" in message


def test_without_verify_a_lost_final_ack_is_the_old_link_error_on_ardupilot(make_vehicle):
    vehicle = make_vehicle(ARDUPILOT, Faults(drop_final_acks=1))
    with pytest.raises(LinkError, match="no MISSION_ACK after the last one"):
        upload_mission(
            make_mission(6),
            address(vehicle),
            connect_options=CONNECT,
            transfer=FAST,
            verify=False,
        )


def test_without_verify_px4_answers_the_repeated_last_item(make_vehicle):
    vehicle = make_vehicle(PX4, Faults(drop_final_acks=1))
    report = upload_mission(
        make_mission(6), address(vehicle), connect_options=CONNECT, transfer=FAST, verify=False
    )
    assert report.verify is None and report.main.final_ack == FINAL_ACK_RECEIVED
    assert report.stats.resends >= 1  # the last item, again


def test_upload_machine_stops_at_the_first_silent_timeout_after_every_item():
    items = make_mission(3).items
    machine = UploadMachine(items, PEER, OPTIONS, DIALECT, resolve_lost_ack=True)
    machine.start(0.0)
    for seq in range(3):
        machine.on_message(request(seq), 0.1 * (seq + 1))  # round trips of 0.1 s
    machine.on_tick(1.2)  # may resend the last item (PX4 answers that), but not done yet
    assert not machine.done
    assert machine.on_tick(1.31) == [] and machine.done and machine.ack_lost
    assert machine.error is None


def test_the_wait_for_a_lost_final_ack_follows_the_round_trips():
    """A read-back follows the final ACK anyway: with 10 ms round trips it starts after
    8 x 3 x 10 ms, not after the spec's timeout."""
    machine = UploadMachine(make_mission(3).items, PEER, OPTIONS, DIALECT, resolve_lost_ack=True)
    machine.start(0.0)
    for seq in range(3):
        machine.on_message(request(seq), 0.01 * (seq + 1))
    assert machine.wake_at <= 0.03 + 8 * 0.03 + 1e-9
    machine.on_tick(0.03 + 8 * 0.03)
    assert machine.done and machine.ack_lost


def test_upload_machine_with_a_held_refusal_does_not_resolve_by_read_back():
    items = make_mission(3).items
    machine = UploadMachine(items, PEER, OPTIONS, DIALECT, resolve_lost_ack=True)
    machine.start(0.0)
    for seq in range(3):
        machine.on_message(request(seq), 0.1)
    machine.on_message(ack(MAV_MISSION_DENIED), 0.2)
    machine.on_tick(1.3)
    assert machine.step is Step.FAILED and not machine.ack_lost


def test_read_back_serves_a_vehicle_still_asking_for_the_last_item():
    items = make_mission(4).items
    machine = DownloadMachine(PEER, OPTIONS, DIALECT, serving=items)
    (listing,) = machine.start(0.0)
    assert listing.get_type() == "MISSION_REQUEST_LIST"
    machine.on_message(ack(MAV_MISSION_DENIED), 0.01)  # busy receiving
    (served,) = machine.on_message(request(3), 0.02)
    served = wire(served)
    assert served.get_type() == "MISSION_ITEM_INT" and served.seq == 3
    assert (served.x, served.y) == (items[3].lat_e7, items[3].lon_e7)
    assert machine.refusal is None and machine.served_requests == 1
    machine.on_message(ack(MAV_MISSION_ACCEPTED), 0.03)  # the upload's ACK: not ours
    (again,) = machine.on_tick(1.03)  # the list again, after timeout
    assert again.get_type() == "MISSION_REQUEST_LIST" and machine.error is None
    count = wire(DIALECT.MAVLink_mission_count_message(255, 190, 4, 0))
    (first,) = machine.on_message(count, 1.04)
    assert first.get_type() == "MISSION_REQUEST_INT" and first.seq == 0


def test_a_download_without_serving_ignores_upload_requests():
    machine = DownloadMachine(PEER, OPTIONS, DIALECT)
    machine.start(0.0)
    assert machine.on_message(request(0), 0.01) == []

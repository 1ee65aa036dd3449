"""The state machines alone, fed real pymavlink messages (packed and parsed, as on a wire)
with a clock the test controls: the cases a live vehicle rarely produces on demand."""

from __future__ import annotations

import math

import pytest
from support import make_mission

from uavplan.errors import InputError, LinkError, VehicleRefusedError
from uavplan.mavlink.link import mavlink_dialect
from uavplan.mavlink.transfer import (
    MAV_MISSION_ACCEPTED,
    MAV_MISSION_ERROR,
    MAV_MISSION_INVALID_SEQUENCE,
    MAV_MISSION_NO_SPACE,
    MAV_MISSION_OPERATION_CANCELLED,
    ClearMachine,
    DownloadMachine,
    Peer,
    RoundTrips,
    Step,
    TransferOptions,
    UploadMachine,
    check_items,
    compare_items,
    item_message,
    mission_result_name,
    normalise_frame,
    wire_frame,
)
from uavplan.mission.items import Command, Frame, MissionItem

DIALECT = mavlink_dialect()
PEER = Peer(system=255, component=190, target_system=1, target_component=1)
TO_GCS = Peer(system=1, component=1, target_system=255, target_component=190)  # the way back
OPTIONS = TransferOptions(timeout=1.0, item_timeout=0.2, retries=2)


def wire(msg, system: int = 1, component: int = 1):
    """``msg`` as it arrives from ``system``/``component``: packed, then parsed."""
    sender = DIALECT.MAVLink(None, srcSystem=system, srcComponent=component)
    data = msg.pack(sender)
    return DIALECT.MAVLink(None).decode(bytearray(data))


def request(seq: int, **source):
    return wire(DIALECT.MAVLink_mission_request_int_message(255, 190, seq, 0), **source)


def ack(code: int, **source):
    return wire(DIALECT.MAVLink_mission_ack_message(255, 190, code, 0), **source)


def upload_machine(count: int = 3) -> UploadMachine:
    return UploadMachine(make_mission(count).items, PEER, OPTIONS, DIALECT)


def serve_all(machine: UploadMachine, now: float = 0.0) -> None:
    for seq in range(len(machine.items)):
        (reply,) = machine.on_message(request(seq), now)
        assert reply.get_type() == "MISSION_ITEM_INT" and reply.seq == seq


def test_upload_succeeds_only_on_accepted_after_every_item():
    machine = upload_machine(3)
    (count,) = machine.start(0.0)
    assert count.get_type() == "MISSION_COUNT" and count.count == 3
    machine.on_message(request(0), 0.1)
    machine.on_message(request(1), 0.2)
    machine.on_message(ack(MAV_MISSION_ACCEPTED), 0.3)  # early: item 2 was never asked for
    assert not machine.done and machine.early_accepts == 1
    machine.on_message(request(2), 0.4)
    machine.on_message(ack(MAV_MISSION_ACCEPTED), 0.5)
    assert machine.step is Step.DONE and machine.error is None


def test_requests_are_answered_in_any_order_and_as_often_as_asked():
    machine = upload_machine(4)
    machine.start(0.0)
    for seq in (0, 2, 1, 1, 3, 0):
        (reply,) = machine.on_message(request(seq), 0.1)
        assert reply.seq == seq
    assert machine.counters.repeated_requests == 2
    legacy = wire(DIALECT.MAVLink_mission_request_message(255, 190, 3, 0))
    (reply,) = machine.on_message(legacy, 0.2)
    assert reply.get_type() == "MISSION_ITEM_INT" and reply.seq == 3


def test_messages_from_another_system_or_for_another_gcs_are_ignored():
    machine = upload_machine(3)
    machine.start(0.0)
    assert machine.on_message(request(0, system=7), 0.1) == []
    other_gcs = wire(DIALECT.MAVLink_mission_request_int_message(254, 190, 0, 0))
    assert machine.on_message(other_gcs, 0.1) == []
    fence = wire(DIALECT.MAVLink_mission_request_int_message(255, 190, 0, 1))
    assert machine.on_message(fence, 0.1) == []
    beyond = request(5)
    assert machine.on_message(beyond, 0.1) == []
    assert machine.counters.ignored == 4 and machine.step is Step.SEND_COUNT


def test_count_is_resent_on_timeout_then_the_upload_times_out():
    machine = upload_machine(3)
    machine.start(0.0)
    assert machine.on_tick(0.5) == []
    (again,) = machine.on_tick(1.0)
    assert again.get_type() == "MISSION_COUNT"
    (again,) = machine.on_tick(2.0)
    assert machine.on_tick(3.0) == [] and machine.step is Step.FAILED
    assert isinstance(machine.error, LinkError) and "3 tries" in str(machine.error)


def test_silence_mid_upload_restarts_it_with_a_new_count_and_no_item_resent():
    """Resending an item the vehicle did not ask for restarts MAVSDK's re-request timer; a
    vehicle that stops asking has given up: begin again (``retries`` times at most)."""
    machine = UploadMachine(make_mission(3).items, PEER, OPTIONS, DIALECT, silence=0.5)
    machine.start(0.0)
    machine.on_message(request(0), 0.0)
    machine.on_message(request(1), 0.1)
    assert machine.on_tick(0.59) == [] and machine.wake_at == pytest.approx(0.6)
    cancel, again = machine.on_tick(0.6)
    assert cancel.get_type() == "MISSION_ACK" and cancel.type == MAV_MISSION_OPERATION_CANCELLED
    assert again.get_type() == "MISSION_COUNT" and again.count == 3
    assert machine.restarts == 1 and machine.step is Step.SEND_COUNT
    serve_all(machine, 0.7)
    machine.on_message(ack(MAV_MISSION_ACCEPTED), 0.8)
    assert machine.step is Step.DONE and machine.stats().restarts == 1


def test_restarts_are_bounded_by_the_retries():
    machine = UploadMachine(make_mission(3).items, PEER, OPTIONS, DIALECT, silence=0.5)
    machine.start(0.0)
    now = 0.0
    for _ in range(OPTIONS.retries + 1):
        machine.on_message(request(0), now)
        now = machine.wake_at
        machine.on_tick(now)
    assert machine.step is Step.FAILED and machine.restarts == OPTIONS.retries
    assert isinstance(machine.error, LinkError) and "no restart helped" in str(machine.error)


def test_an_operation_cancelled_restarts_at_once_an_error_once_held():
    machine = upload_machine(3)
    machine.start(0.0)
    machine.on_message(request(0), 0.0)
    _, count = machine.on_message(ack(MAV_MISSION_OPERATION_CANCELLED), 0.1)  # ArduPilot gave up
    assert count.get_type() == "MISSION_COUNT" and machine.restarts == 1
    machine.on_message(request(0), 0.2)
    machine.on_message(ack(MAV_MISSION_ERROR), 0.3)  # PX4: "no transfer"
    assert machine.on_tick(1.2) == [] and machine.restarts == 1  # held for timeout first
    _, count = machine.on_tick(1.3)
    assert count.get_type() == "MISSION_COUNT" and machine.restarts == 2


def test_an_error_to_the_count_is_not_final_while_the_count_is_resent():
    """PX4 answers MISSION_COUNT with MAV_MISSION_ERROR while it still serves a download."""
    machine = upload_machine(3)
    machine.start(0.0)
    machine.on_message(ack(MAV_MISSION_ERROR), 0.1)
    sent = [machine.on_tick(t) for t in (1.0, 2.0)]
    assert all(out and out[0].get_type() == "MISSION_COUNT" for out in sent)
    serve_all(machine, 2.1)
    machine.on_message(ack(MAV_MISSION_ACCEPTED), 2.2)
    assert machine.step is Step.DONE and machine.restarts == 0


def test_a_lost_final_ack_is_a_link_error_saying_so():
    machine = upload_machine(3)
    machine.start(0.0)
    serve_all(machine)
    for now in (1.0, 2.0):
        (again,) = machine.on_tick(now)
        assert again.seq == 2  # the last item, asked for last, again
    machine.on_tick(3.0)
    assert isinstance(machine.error, LinkError)
    assert "no MISSION_ACK after the last one" in str(machine.error)


def test_a_refusal_is_final_once_the_vehicle_stops():
    machine = upload_machine(3)
    machine.start(0.0)
    machine.on_message(ack(MAV_MISSION_NO_SPACE), 0.1)
    assert not machine.done
    machine.on_tick(1.2)
    assert isinstance(machine.error, VehicleRefusedError)
    assert "MAV_MISSION_NO_SPACE" in str(machine.error)


def test_a_refusal_followed_by_more_requests_was_not_final():
    """ArduPilot's INVALID_SEQUENCE for a duplicated item, PX4's ERROR for a repeated count."""
    machine = upload_machine(3)
    machine.start(0.0)
    machine.on_message(request(0), 0.0)
    machine.on_message(ack(MAV_MISSION_INVALID_SEQUENCE), 0.1)
    machine.on_message(request(1), 0.2)
    machine.on_message(request(2), 0.3)
    machine.on_tick(1.5)
    machine.on_message(ack(MAV_MISSION_ACCEPTED), 1.6)
    assert machine.step is Step.DONE and machine.refusals_dropped == 1


def test_download_asks_in_order_and_drops_duplicates():
    machine = DownloadMachine(PEER, OPTIONS, DIALECT)
    (listing,) = machine.start(0.0)
    assert listing.get_type() == "MISSION_REQUEST_LIST"
    (ask,) = machine.on_message(wire(DIALECT.MAVLink_mission_count_message(255, 190, 2, 0)), 0.1)
    assert ask.seq == 0
    items = make_mission(3).items
    (ask,) = machine.on_message(wire(item_message(DIALECT, TO_GCS, 0, items[0])), 0.2)
    assert ask.seq == 1
    assert machine.on_message(wire(item_message(DIALECT, TO_GCS, 0, items[0])), 0.25) == []
    done, again = machine.on_message(wire(item_message(DIALECT, TO_GCS, 1, items[1])), 0.3)
    assert done.get_type() == "MISSION_ACK" and done.type == MAV_MISSION_ACCEPTED
    assert again.get_type() == "MISSION_ACK" and again.type == MAV_MISSION_ACCEPTED  # twice
    assert compare_items(items[:2], machine.items) == ()


def test_download_re_requests_then_asks_for_the_list_again_then_gives_up():
    machine = DownloadMachine(PEER, OPTIONS, DIALECT)
    machine.start(0.0)
    count = wire(DIALECT.MAVLink_mission_count_message(255, 190, 2, 0))
    # The count comes after 0.1 s: a round trip of 0.1 s, 3 x that is above item_timeout.
    machine.on_message(count, 0.1)
    (again,) = machine.on_tick(0.31)
    assert again.get_type() == "MISSION_REQUEST_INT" and again.seq == 0
    for restart in range(1, machine.restart_limit + 1):
        # 2 x attempts requests for seq 0 unanswered: the vehicle dropped the download.
        sent = []
        while not sent or sent[-1].get_type() == "MISSION_REQUEST_INT":
            sent += machine.on_tick(machine.wake_at)
        # 2 x attempts requests in all (the first with the count), then a cancel; the list
        # after a pause (late requests of the old round must not reach the new one).
        assert len(sent) == (2 * OPTIONS.attempts - (2 if restart == 1 else 1)) + 1
        assert sent[-1].get_type() == "MISSION_ACK"
        assert sent[-1].type == MAV_MISSION_OPERATION_CANCELLED
        cancelled = machine.wake_at
        (listing,) = machine.on_tick(cancelled)
        assert listing.get_type() == "MISSION_REQUEST_LIST" and machine.restarts == restart
        assert machine.items == [] and machine.step is Step.REQUEST_LIST
        (first,) = machine.on_message(count, cancelled + 0.001)
        assert first.seq == 0
    while machine.error is None:
        machine.on_tick(machine.wake_at)
    assert isinstance(machine.error, LinkError) and "seq 0 of 2" in str(machine.error)
    assert f"{machine.restart_limit} restarts" in str(machine.error)


def test_download_re_requests_sooner_once_round_trips_are_measured():
    machine = DownloadMachine(PEER, OPTIONS, DIALECT)
    machine.start(0.0)
    machine.on_message(wire(DIALECT.MAVLink_mission_count_message(255, 190, 2, 0)), 0.01)
    # 2 x the largest round trip, 10 ms: 20 ms, not the 0.2 s item_timeout; then doubled.
    assert machine.wake_at == pytest.approx(0.03)
    machine.on_tick(0.03)
    assert machine.wake_at == pytest.approx(0.07)


def test_download_re_requests_wait_out_the_slowest_recent_round_trip():
    """MAVSDK counts every request for an item it served: a slow answer must not be asked
    for again and again (the median would say 30 ms here, the slowest took 150 ms)."""
    machine = DownloadMachine(PEER, OPTIONS, DIALECT, round_trips=RoundTrips([0.01, 0.15, 0.01]))
    machine.start(0.0)
    machine.on_message(wire(DIALECT.MAVLink_mission_count_message(255, 190, 2, 0)), 0.01)
    assert machine.wake_at == pytest.approx(0.01 + 0.2)  # 2 x 0.15 s, bounded by item_timeout


def test_a_stale_error_during_a_download_does_not_end_it():
    """PX4 answers a late duplicate of an upload's item with MAV_MISSION_ERROR."""
    machine = DownloadMachine(PEER, OPTIONS, DIALECT)
    machine.start(0.0)
    machine.on_message(ack(MAV_MISSION_ERROR), 0.01)
    machine.on_message(wire(DIALECT.MAVLink_mission_count_message(255, 190, 0, 0)), 0.02)
    assert machine.step is Step.DONE


def test_clear_refused_and_clear_timed_out():
    machine = ClearMachine(PEER, OPTIONS, DIALECT)
    machine.start(0.0)
    machine.on_message(ack(MAV_MISSION_ERROR), 0.1)
    machine.on_tick(1.2)
    assert isinstance(machine.error, VehicleRefusedError) and "MAV_MISSION_ERROR" in str(
        machine.error
    )
    machine = ClearMachine(PEER, OPTIONS, DIALECT)
    machine.start(0.0)
    for now in (1.0, 2.0, 3.0):
        machine.on_tick(now)
    assert isinstance(machine.error, LinkError)


def test_items_go_out_as_mission_item_int_with_plain_frames():
    item = MissionItem(
        Command.NAV_WAYPOINT, Frame.GLOBAL_RELATIVE_ALT, (1, 2, 3, math.nan), 5, 6, 7.5
    )
    msg = wire(item_message(DIALECT, TO_GCS, 0, item))
    assert msg.get_type() == "MISSION_ITEM_INT" and (msg.x, msg.y) == (5, 6)
    # common.xml: the _INT frames are superseded; QGroundControl sends the plain ones.
    assert msg.frame == wire_frame(Frame.GLOBAL_RELATIVE_ALT) == 3
    assert wire_frame(6) == 3 and wire_frame(5) == 0 and wire_frame(11) == 10
    assert normalise_frame(msg.frame) == Frame.GLOBAL_RELATIVE_ALT
    assert msg.current == 1  # seq 0 is the current item
    speed = MissionItem(Command.DO_CHANGE_SPEED, Frame.MISSION, (1, 5, -1, 0))
    assert wire(item_message(DIALECT, TO_GCS, 3, speed)).frame == Frame.MISSION


def test_compare_items_tolerances():
    base = MissionItem(16, 3, (0.0, 0.1, 0.0, math.nan), 100, 200, 10.0)
    same = MissionItem(16, 6, (0.0, 0.10000000149, 0.0, math.nan), 100, 200, 10.009)
    assert compare_items([base], [same]) == ()  # _INT twin, float32 param, NaN, < 1 cm
    other = MissionItem(16, 3, (0.0, 0.2, 0.0, 0.0), 101, 200, 10.02)
    fields = {difference.field for difference in compare_items([base], [other])}
    assert fields == {"param2", "param4", "lat_e7 (x)", "alt_m (z)"}
    (count,) = compare_items([base, base], [base])
    assert count.field == "count"
    vehicle_home = MissionItem(16, 0, (0.0, 0.0, 0.0, 0.0), 1, 2, 3.0)
    assert compare_items([base, base], [vehicle_home, base], skip_seq0=True) == ()


def test_items_that_mission_item_int_cannot_carry_are_refused_before_sending():
    with pytest.raises(InputError, match="latitude"):
        check_items([MissionItem(16, 3, lat_e7=900_000_001)])
    with pytest.raises(InputError, match="finite"):
        check_items([MissionItem(16, 3, alt_m=math.nan)])


def test_result_names():
    assert mission_result_name(4) == "MAV_MISSION_NO_SPACE"
    assert mission_result_name(200) == "MAV_MISSION_RESULT 200"


@pytest.mark.parametrize(
    "changes", [{"timeout": 0}, {"item_timeout": -1}, {"retries": -1}, {"timeout": math.inf}]
)
def test_transfer_options_are_checked(changes):
    with pytest.raises(InputError):
        TransferOptions(**changes)


def test_few_resends_while_a_refusal_is_held():
    fast = RoundTrips([0.001])  # a round trip of 1 ms: resends of the count would come fast
    machine = UploadMachine(make_mission(3).items, PEER, OPTIONS, DIALECT, round_trips=fast)
    machine.start(0.0)
    machine.on_message(ack(MAV_MISSION_NO_SPACE), 0.002)
    sent = sum(len(machine.on_tick(t / 100)) for t in range(1, 101))
    assert sent == 3 and machine.error is None  # three, not one every RTO
    machine.on_tick(1.01)
    assert isinstance(machine.error, VehicleRefusedError) and "NO_SPACE" in str(machine.error)

"""The emulated vehicle gives up on transfers as ArduPilot and PX4 do, on a clock the test
drives (real UDP sockets, no waiting), and a client that never restarts loses transfers
against it while uavplan's recovers."""

from __future__ import annotations

import pytest
from support import FAST, VEHICLE_HOME, address, make_mission, vehicle_options

from uavplan.emulator import ARDUPILOT_BEHAVIOUR, PX4_BEHAVIOUR, EmulatedVehicle, Faults
from uavplan.errors import UavplanError
from uavplan.mavlink.link import Link
from uavplan.mavlink.machines import DownloadMachine, UploadMachine, run_machine
from uavplan.mavlink.protocol import (
    MAV_MISSION_ACCEPTED,
    MAV_MISSION_ERROR,
    MAV_MISSION_OPERATION_CANCELLED,
    Peer,
    item_message,
)
from uavplan.mavlink.transfer import compare_items, download_items, policy_for, upload_part
from uavplan.mission.items import ARDUPILOT, PX4

GCS = Peer(system=255, component=190, target_system=1, target_component=1)


class Bench:
    """A vehicle driven by hand on a test clock, and a ground station socket facing it."""

    def __init__(self, firmware: str) -> None:
        self.now = 0.0
        self.vehicle = EmulatedVehicle(
            "udpin:127.0.0.1:0",
            # Heartbeats seldom: hundreds unread in the socket would crowd out the answers.
            vehicle_options(
                firmware, item_timeout=None, transfer_timeout=None, heartbeat_interval=30.0
            ),
            clock=lambda: self.now,
        )
        self.gcs = Link(
            address(self.vehicle), source_system=255, source_component=190, heartbeat_interval=None
        )
        self.dialect = self.gcs.dialect

    def send(self, msg) -> None:
        """``msg`` from the ground station, handled by the vehicle at the current time."""
        self.gcs.send(msg)
        got = self.vehicle.link.recv(2.0)
        assert got is not None
        self.vehicle.receive(got, self.now)

    def advance(self, seconds: float) -> None:
        end = self.now + seconds
        while self.now < end:
            self.now = min(end, max(self.vehicle.tick(self.now), self.now + 1e-4))

    def answers(self) -> list:
        """The mission messages the vehicle sent so far, heartbeats left out."""
        out = []
        while (msg := self.gcs.recv(0.05)) is not None:
            if msg.get_type().startswith("MISSION_"):
                out.append(msg)
        return out

    def close(self) -> None:
        self.gcs.close()
        self.vehicle.link.close()


@pytest.fixture
def bench_of():
    made: list[Bench] = []

    def factory(firmware: str) -> Bench:
        made.append(Bench(firmware))
        return made[-1]

    yield factory
    for bench in made:
        bench.close()


def start_upload(bench: Bench, items, received: int) -> None:
    """A MISSION_COUNT for ``items``, then the first ``received`` items as asked."""
    bench.send(bench.dialect.MAVLink_mission_count_message(1, 1, len(items), 0))
    for seq in range(received):
        bench.send(item_message(bench.dialect, GCS, seq, items[seq], 0))
    bench.answers()


def test_ardupilot_cancels_an_upload_8_s_after_the_last_item_then_ignores_it(bench_of):
    bench = bench_of(ARDUPILOT)
    items = (*make_mission(5).items,)
    start_upload(bench, items, 2)
    bench.advance(ARDUPILOT_BEHAVIOUR.give_up_s - 0.1)
    requests = bench.answers()  # re-asked for item 2 once a second, the legacy way
    assert [m.get_type() for m in requests] == ["MISSION_REQUEST"] * 7
    assert {m.seq for m in requests} == {2}
    bench.advance(0.2)
    (cancel,) = bench.answers()
    assert cancel.get_type() == "MISSION_ACK" and cancel.type == MAV_MISSION_OPERATION_CANCELLED
    bench.send(item_message(bench.dialect, GCS, 2, items[2], 0))
    bench.advance(2.0)
    assert bench.answers() == []  # the transfer is gone: its item is ignored
    assert bench.vehicle.events_of("upload-failed")


def test_px4_drops_an_upload_silently_5_s_after_anything_arrived(bench_of):
    bench = bench_of(PX4)
    items = make_mission(5).items
    start_upload(bench, items, 3)
    bench.advance(2.0)
    bench.send(item_message(bench.dialect, GCS, 1, items[1], 0))  # unexpected: keeps it alive
    bench.advance(PX4_BEHAVIOUR.give_up_s - 0.1)
    asked = bench.answers()
    assert asked and all(m.get_type() == "MISSION_REQUEST_INT" and m.seq == 3 for m in asked)
    assert not bench.vehicle.events_of("upload-failed")
    bench.advance(0.2)
    assert bench.answers() == []  # no MISSION_ACK: only a STATUSTEXT on the real one
    assert bench.vehicle.events_of("upload-failed")
    # Idle, the item below the ones it got reads as the repeat of a completed upload's last.
    bench.send(item_message(bench.dialect, GCS, 2, items[2], 0))
    bench.send(item_message(bench.dialect, GCS, 3, items[3], 0))
    assert [m.type for m in bench.answers()] == [MAV_MISSION_ACCEPTED, MAV_MISSION_ERROR]
    assert bench.vehicle.mission == ()  # nothing stored


def test_px4_ends_a_download_asked_out_of_order_then_ignores_its_requests(bench_of):
    bench = bench_of(PX4)
    items = make_mission(4).items
    bench.vehicle.set_mission(items)
    bench.send(bench.dialect.MAVLink_mission_request_list_message(1, 1, 0))
    ask = bench.dialect.MAVLink_mission_request_int_message
    for seq in (0, 1, 1, 2):  # the one before the expected is served again
        bench.send(ask(1, 1, seq, 0))
    bench.send(ask(1, 1, 0, 0))  # a late duplicate: two behind
    answers = bench.answers()
    assert [m.get_type() for m in answers][:5] == ["MISSION_COUNT"] + ["MISSION_ITEM_INT"] * 4
    assert answers[-1].get_type() == "MISSION_ACK" and answers[-1].type == MAV_MISSION_ERROR
    bench.send(ask(1, 1, 3, 0))
    assert bench.answers() == []  # idle: silently ignored
    bench.send(bench.dialect.MAVLink_mission_request_list_message(1, 1, 0))
    assert [m.get_type() for m in bench.answers()] == ["MISSION_COUNT"]  # a restart works


def naive_upload(session, wire) -> None:
    """A client that never restarts: uavplan's machine with no restart allowed."""
    machine = UploadMachine(
        wire, Peer.of(session), FAST, session.link.dialect, resolve_lost_ack=False
    )
    machine.restart_limit = 0
    run_machine(session.link, machine)


SEEDS = range(10)


def test_a_client_that_never_restarts_loses_uploads_that_uavplans_recovers(
    make_vehicle, open_session
):
    """ArduPilot gives up on an upload (here after 60 ms without an item, its 8 s scaled to
    the test's 10 ms re-requests) and says OPERATION_CANCELLED; the naive client fails on
    that, uavplan's begins again and ends verified."""
    mission = make_mission(10, ARDUPILOT)
    faults = dict(loss_to_vehicle=0.2, loss_to_gcs=0.2)
    naive_lost = 0
    transfer = FAST.__class__(timeout=FAST.timeout, item_timeout=FAST.item_timeout, retries=8)
    for seed in SEEDS:
        vehicle = make_vehicle(ARDUPILOT, Faults(seed=seed, **faults), transfer_timeout=0.06)
        session = open_session(vehicle)
        wire = policy_for(session.vehicle.firmware).wire_items(mission)
        try:
            naive_upload(session, wire)
        except UavplanError:
            naive_lost += 1
    assert naive_lost >= 1
    for seed in SEEDS:
        vehicle = make_vehicle(ARDUPILOT, Faults(seed=seed, **faults), transfer_timeout=0.06)
        session = open_session(vehicle)
        wire = policy_for(session.vehicle.firmware).wire_items(mission)
        part = upload_part(session, wire, 0, transfer)
        assert part.verify is not None
        assert compare_items(mission.items, vehicle.mission[1:]) == ()
    assert vehicle.events_of("upload-failed") or part.restarts == 0


def test_a_client_that_never_restarts_loses_px4_downloads_that_uavplans_recovers(
    make_vehicle, open_session
):
    """PX4 ends a download when a late duplicate request arrives out of order, and then
    ignores the requests; uavplan's client asks for the list again."""
    items = make_mission(30).items
    faults = dict(duplicate=0.05, delay=0.05, delay_s=(0.005, 0.03))
    naive_lost = restarts = 0
    for seed in range(15):
        vehicle = make_vehicle(PX4, Faults(seed=seed, **faults))
        vehicle.set_mission(items)
        session = open_session(vehicle)
        machine = DownloadMachine(Peer.of(session), FAST, session.link.dialect)
        machine.restart_limit = 0
        try:
            run_machine(session.link, machine)
            naive_lost += compare_items(items, machine.items) != ()
        except UavplanError:
            naive_lost += 1
        held, stats = download_items(session, FAST)
        assert compare_items(items, held) == ()
        restarts += stats.restarts
    assert naive_lost >= 1 and restarts >= 1


def test_the_vehicle_home_is_seq0_of_ardupilots_mission_only(bench_of):
    bench = bench_of(ARDUPILOT)
    (home,) = bench.vehicle.mission
    assert (home.lat_e7, home.lon_e7) == (VEHICLE_HOME.lat_e7, VEHICLE_HOME.lon_e7)
    assert bench.vehicle.held("fence") == ()

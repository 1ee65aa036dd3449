"""An emulated vehicle: the vehicle side of the MAVLink mission protocol, with faults.

It speaks over any pymavlink connection (tests use ``udpin:127.0.0.1:0``, a free port) and
answers as ArduPilot or PX4 do where they differ: each difference is a field of its
:class:`~.behaviour.VehicleBehaviour`, with the source lines it follows, among them how each
gives up on a transfer and what it does with the messages of a transfer it gave up on.

Both keep the three mission types apart (mission, fence, rally: one transfer at a time; only
the mission type has ArduPilot's home at seq 0), store one only once every item has arrived
(an upload that fails leaves the old one; real ArduPilot is not that careful, see the spec).

Faults (:class:`~.faults.Faults`) act on mission-protocol messages only, so that finding the
vehicle stays deterministic: loss in each direction, duplicates, delays (which reorder), a
refusal with a chosen MAV_MISSION_RESULT (of one mission type or any), silence, no heartbeat
at all, one restart after the N-th item received, one item stored wrongly, and the final ACK
of the first N uploads left out. Every random choice comes from one ``random.Random(seed)``.

The clock is injected (``clock``): ``start()`` serves from a thread on it, and a test can
instead call :meth:`EmulatedVehicle.receive` and :meth:`EmulatedVehicle.tick` with times of
its own, so a 5 s give-up takes no 5 s.
"""

from __future__ import annotations

import heapq
import itertools
import math
import random
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from types import TracebackType
from typing import Any

from uavplan.emulator.behaviour import BEHAVIOURS, VehicleBehaviour
from uavplan.emulator.faults import Faults, Rejection
from uavplan.errors import InputError
from uavplan.mavlink.link import MAV_COMP_ID_MISSIONPLANNER, Link, Trace
from uavplan.mavlink.policy import home_item
from uavplan.mavlink.protocol import (
    MAV_CMD_REQUEST_MESSAGE,
    MAV_MISSION_ACCEPTED,
    MAV_MISSION_ERROR,
    MAV_MISSION_NO_SPACE,
    MAV_MISSION_OPERATION_CANCELLED,
    MAV_MISSION_TYPE_MISSION,
    MAVLINK_MSG_ID_HOME_POSITION,
    MISSION_TYPE_NAMES,
    MISSION_TYPES,
    int_frame,
    item_from_message,
    normalise_frame,
)
from uavplan.mission.items import (
    ARDUPILOT,
    DEFAULT_HOME,
    FIRMWARES,
    MAV_TYPE_QUADROTOR,
    Home,
    MissionItem,
)

__all__ = ["EmulatedVehicle", "Faults", "Rejection", "VehicleEvent", "VehicleOptions"]

MAV_STATE_STANDBY = 3
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_RESULT_ACCEPTED = 0


@dataclass(frozen=True)
class VehicleOptions:
    """The emulated vehicle. ``None`` timings take the firmware's own (its behaviour's:
    ArduPilot re-asks for an item every 1 s and gives up after 8 s; PX4 every 0.25 s and after
    5 s); ``transfer_timeout`` shortens a download's give-up too (PX4's, 5 s)."""

    firmware: str = ARDUPILOT
    system: int = 1
    component: int = 1
    home: Home = DEFAULT_HOME
    max_items: int = 1000
    item_timeout: float | None = None
    transfer_timeout: float | None = None
    legacy_requests: bool | None = None
    heartbeat_interval: float = 1.0
    faults: Faults = field(default_factory=Faults)

    def __post_init__(self) -> None:
        if self.firmware not in FIRMWARES:
            raise InputError(
                f"--firmware must be one of {', '.join(FIRMWARES)}, not {self.firmware!r}"
            )
        if not 1 <= self.system <= 255 or not 1 <= self.component <= 255:
            raise InputError("vehicle system and component ids must be 1..255")
        if self.max_items < 0:
            raise InputError("max_items must be >= 0")
        for name in ("item_timeout", "transfer_timeout"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise InputError(f"{name} must be positive")
        if not self.heartbeat_interval > 0:
            raise InputError("heartbeat_interval must be positive")

    @property
    def behaviour(self) -> VehicleBehaviour:
        return BEHAVIOURS[self.firmware]

    @property
    def request_interval(self) -> float:
        return self.item_timeout if self.item_timeout is not None else self.behaviour.rerequest_s

    @property
    def give_up_after(self) -> float:
        if self.transfer_timeout is not None:
            return self.transfer_timeout
        return self.behaviour.give_up_s

    @property
    def download_give_up_after(self) -> float:
        if self.transfer_timeout is not None:
            return self.transfer_timeout
        return self.behaviour.download_give_up_s

    @property
    def uses_legacy_requests(self) -> bool:
        if self.legacy_requests is None:
            return self.behaviour.legacy_requests
        return self.legacy_requests


@dataclass(frozen=True)
class VehicleEvent:
    """Something the vehicle did, for a log line or a test."""

    time_s: float
    kind: str  # upload, upload-failed, download, clear, refused, restart
    detail: str


@dataclass
class _Receive:
    """An upload the vehicle is receiving."""

    partner: tuple[int, int]
    mission_type: int
    count: int
    buffer: list[MissionItem]
    last_request: float
    last_item: float  # the give-up clock: the last accepted item, or any (PX4)

    @property
    def expected(self) -> int:
        return len(self.buffer)


@dataclass
class _Send:
    """A download the vehicle is serving, where it keeps one (PX4)."""

    partner: tuple[int, int]
    mission_type: int
    count: int
    seq: int  # the request it expects next
    last_request: float


class EmulatedVehicle:
    """The vehicle side of the mission protocol on ``connection``.

    ``start()`` runs it in a background thread (``with EmulatedVehicle(...) as v:`` does too);
    ``run()`` runs it in the calling thread; ``receive(msg, now)`` and ``tick(now)`` drive it by
    hand on a clock of the caller's. ``mission`` is what it holds, as a ground station would
    download it (for ArduPilot, seq 0 is its home).
    """

    def __init__(
        self,
        connection: str,
        options: VehicleOptions | None = None,
        *,
        on_event: Callable[[VehicleEvent], None] | None = None,
        trace: Trace | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.options = options or VehicleOptions()
        self.behaviour = self.options.behaviour
        self.faults = self.options.faults
        self._clock = clock
        self._rng = random.Random(self.faults.seed)
        self._on_event = on_event
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._t0 = clock()
        self.link = Link(
            connection,
            source_system=self.options.system,
            source_component=self.options.component,
            heartbeat_interval=None,
            trace=trace,
        )
        self._stored: dict[int, list[MissionItem]] = {
            mission_type: self._empty(mission_type) for mission_type in MISSION_TYPE_NAMES
        }
        self._rx: _Receive | None = None
        self._tx: _Send | None = None
        # (partner, mission type, items received) of the last upload, completed or dropped:
        # PX4 answers the repeat of its last item with MAV_MISSION_ACCEPTED.
        self._last_transfer: tuple[tuple[int, int], int, int] | None = None
        self._items_received = 0
        self._final_acks_dropped = 0
        self._restarted = False
        self._down_until = -math.inf
        self._next_heartbeat = -math.inf
        self._delayed: list[tuple[float, int, str, Any]] = []
        self._order = itertools.count()
        self._received: tuple[MissionItem, ...] = ()
        self.events: list[VehicleEvent] = []
        self.counts = {"dropped_in": 0, "dropped_out": 0, "duplicated": 0, "delayed": 0}

    # -- what tests look at ---------------------------------------------------------------

    @property
    def port(self) -> int | None:
        return self.link.port

    @property
    def mission(self) -> tuple[MissionItem, ...]:
        return self.held("mission")

    def held(self, mission_type: str) -> tuple[MissionItem, ...]:
        """The items of ``mission_type`` ("mission", "fence", "rally") the vehicle holds."""
        with self._lock:
            return tuple(self._stored[MISSION_TYPES[mission_type]])

    @property
    def received(self) -> tuple[MissionItem, ...]:
        """The items of the last completed upload as they arrived (before seq 0 was set to
        the vehicle's home, and before any ``corrupt_seq`` fault)."""
        with self._lock:
            return self._received

    def set_mission(self, items: tuple[MissionItem, ...], mission_type: str = "mission") -> None:
        """Replace what the vehicle holds (ArduPilot's mission seq 0 is set to its home)."""
        number = MISSION_TYPES[mission_type]
        with self._lock:
            stored = list(items)
            if self._has_home(number):
                home = home_item(self.options.home)
                stored = [home, *stored[1:]] if stored else self._empty(number)
            self._stored[number] = stored

    def events_of(self, kind: str) -> list[VehicleEvent]:
        with self._lock:
            return [event for event in self.events if event.kind == kind]

    # -- running ----------------------------------------------------------------------------

    def start(self) -> EmulatedVehicle:
        if self._thread is None:
            self._thread = threading.Thread(target=self._loop, name="uavplan-vehicle", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self.link.close()

    def run(self, duration: float | None = None) -> None:
        """Serve in this thread until ``stop()`` is called or ``duration`` seconds pass."""
        self._loop(duration)
        self.link.close()

    def __enter__(self) -> EmulatedVehicle:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    def _loop(self, duration: float | None = None) -> None:
        end = math.inf if duration is None else self._clock() + duration
        while not self._stop.is_set():
            now = self._clock()
            if now >= end:
                break
            wake = self.tick(now)
            msg = self.link.recv(max(0.0, min(wake, end) - self._clock()))
            if msg is not None:
                self.receive(msg, self._clock())

    def receive(self, msg: Any, now: float) -> None:
        """A message from the link at ``now``: through the faults, then the protocol."""
        with self._lock:
            self._inbound(msg, now)

    def tick(self, now: float) -> float:
        """Heartbeat, delayed packets, re-requests and give-ups due at ``now``; returns when
        to look again."""
        with self._lock:
            return self._tick(now)

    # -- time ---------------------------------------------------------------------------------

    def _event(self, kind: str, detail: str, now: float) -> None:
        event = VehicleEvent(now - self._t0, kind, detail)
        self.events.append(event)
        if self._on_event is not None:
            self._on_event(event)

    def _down(self, now: float) -> bool:
        return now < self._down_until

    def _tick(self, now: float) -> float:
        wake = now + 0.05
        while self._delayed and self._delayed[0][0] <= now:
            _, _, direction, msg = heapq.heappop(self._delayed)
            if self._down(now):
                continue
            if direction == "in":
                self._handle(msg, now)
            else:
                self.link.send(msg)
        if self._delayed:
            wake = min(wake, self._delayed[0][0])
        if not self._down(now) and not self.faults.no_heartbeat:
            if now >= self._next_heartbeat:
                self._send_heartbeat()
                self._next_heartbeat = now + self.options.heartbeat_interval
            wake = min(wake, self._next_heartbeat)
        if self._down(now):
            return min(wake, self._down_until)
        rx = self._rx
        if rx is not None:
            if now - rx.last_item >= self.options.give_up_after:
                self._give_up(rx, now)
            elif now - rx.last_request >= self.options.request_interval:
                self._request(rx, now)
            if self._rx is not None:
                wake = min(
                    wake,
                    self._rx.last_request + self.options.request_interval,
                    self._rx.last_item + self.options.give_up_after,
                )
        tx = self._tx
        if tx is not None:
            if now - tx.last_request >= self.options.download_give_up_after:
                self._tx = None
                self._event("download-failed", "gave up: no request came", now)
            else:
                wake = min(wake, tx.last_request + self.options.download_give_up_after)
        return wake

    def _give_up(self, rx: _Receive, now: float) -> None:
        """Drop the upload, as the autopilot does at its timeout."""
        self._rx = None
        self._last_transfer = (rx.partner, rx.mission_type, rx.expected)
        self._event("upload-failed", f"gave up waiting for item {rx.expected} of {rx.count}", now)
        if self.behaviour.give_up_code is not None:
            self._ack(rx.partner, self.behaviour.give_up_code, now, rx.mission_type)

    def _send_heartbeat(self) -> None:
        self.link.send(
            self.link.dialect.MAVLink_heartbeat_message(
                MAV_TYPE_QUADROTOR,
                self.behaviour.autopilot,
                MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                0,
                MAV_STATE_STANDBY,
                3,
            )
        )

    def _restart(self, now: float) -> None:
        self._restarted = True
        self._down_until = now + self.faults.restart_downtime_s
        self._rx = None
        self._tx = None
        self._last_transfer = None
        self._delayed.clear()
        self._event("restart", f"restarted after item {self._items_received}", now)

    # -- faults -------------------------------------------------------------------------------

    def _inbound(self, msg: Any, now: float) -> None:
        if self._down(now):
            return
        if not msg.get_type().startswith("MISSION_"):
            self._handle_other(msg, now)
            return
        self._through_faults(msg, now, "in", lambda: self._handle(msg, now))

    def _emit(self, msg: Any, now: float) -> None:
        if self._down(now):
            return
        self._through_faults(msg, now, "out", lambda: self.link.send(msg))

    def _through_faults(self, msg: Any, now: float, direction: str, deliver) -> None:
        """Loss, duplication and delay for one message going ``direction`` ("in" to the
        vehicle, "out" to the ground station); ``deliver()`` passes it on at once."""
        loss = self.faults.loss_to_vehicle if direction == "in" else self.faults.loss_to_gcs
        if self._rng.random() < loss:
            self.counts["dropped_in" if direction == "in" else "dropped_out"] += 1
            return
        copies = 1
        if self._rng.random() < self.faults.duplicate:
            copies = 2
            self.counts["duplicated"] += 1
        for _ in range(copies):
            if self._rng.random() < self.faults.delay:
                self.counts["delayed"] += 1
                self._schedule(now, direction, msg)
            else:
                deliver()

    def _schedule(self, now: float, direction: str, msg: Any) -> None:
        low, high = self.faults.delay_s
        due = now + self._rng.uniform(low, high)
        heapq.heappush(self._delayed, (due, next(self._order), direction, msg))

    # -- the protocol ---------------------------------------------------------------------------

    def _for_us(self, msg: Any) -> bool:
        if getattr(msg, "target_system", self.options.system) != self.options.system:
            return False
        component = getattr(msg, "target_component", self.options.component)
        return component in (0, self.options.component, MAV_COMP_ID_MISSIONPLANNER)

    def _ack(
        self, partner: tuple[int, int], code: int | None, now: float, mission_type: int
    ) -> None:
        if code is None:
            return  # this autopilot answers nothing here
        self._emit(
            self.link.dialect.MAVLink_mission_ack_message(
                partner[0], partner[1], code, mission_type
            ),
            now,
        )

    def _refuse(
        self, partner: tuple[int, int], code: int, now: float, what: str, mission_type: int
    ) -> None:
        name = MISSION_TYPE_NAMES[mission_type]
        self._event("refused", f"{name} {what}: answered MAV_MISSION_RESULT {code}", now)
        self._ack(partner, code, now, mission_type)

    def _request(self, rx: _Receive, now: float) -> None:
        dialect = self.link.dialect
        make = (
            dialect.MAVLink_mission_request_message
            if self.options.uses_legacy_requests
            else dialect.MAVLink_mission_request_int_message
        )
        rx.last_request = now
        self._emit(make(rx.partner[0], rx.partner[1], rx.expected, rx.mission_type), now)

    def _has_home(self, mission_type: int) -> bool:
        return self.behaviour.home_at_seq0 and mission_type == MAV_MISSION_TYPE_MISSION

    def _empty(self, mission_type: int) -> list[MissionItem]:
        return [home_item(self.options.home)] if self._has_home(mission_type) else []

    def _handle(self, msg: Any, now: float) -> None:
        if self.faults.silent or not self._for_us(msg):
            return
        mission_type = int(getattr(msg, "mission_type", MAV_MISSION_TYPE_MISSION))
        if mission_type not in MISSION_TYPE_NAMES:
            return
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = msg.get_type()
        if kind == "MISSION_COUNT":
            self._on_count(int(msg.count), partner, now, mission_type)
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._on_item(msg, partner, now, mission_type)
        elif kind == "MISSION_REQUEST_LIST":
            self._on_request_list(partner, now, mission_type)
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._on_request(int(msg.seq), partner, now, mission_type)
        elif kind == "MISSION_CLEAR_ALL":
            self._on_clear(partner, now, mission_type)
        elif kind == "MISSION_ACK":
            self._on_ack(int(msg.type), partner, now, mission_type)

    def _rejects(self, on: str, mission_type: int, seq: int = 0) -> int | None:
        reject = self.faults.reject
        if reject is not None and reject.applies(on, mission_type, seq):
            return reject.result
        return None

    def _on_ack(self, code: int, partner: tuple[int, int], now: float, kind: int) -> None:
        """PX4 ends the download it serves on the partner's MISSION_ACK, whatever the result,
        and the upload it receives on MAV_MISSION_OPERATION_CANCELLED (``handle_mission_ack``);
        ArduPilot keeps no download to end and does not read a ground station's ACK."""
        if not self.behaviour.sequential_download:
            return
        tx, rx = self._tx, self._rx
        if tx is not None and tx.partner == partner and tx.mission_type == kind:
            self._tx = None
        if rx is not None and rx.partner == partner and code == MAV_MISSION_OPERATION_CANCELLED:
            self._rx = None
            self._last_transfer = (rx.partner, rx.mission_type, rx.expected)
            self._event("upload-failed", "cancelled by the ground station", now)

    def _on_count(self, count: int, partner: tuple[int, int], now: float, kind: int) -> None:
        refusal = self._rejects("count", kind)
        if refusal is not None:
            self._refuse(partner, refusal, now, "MISSION_COUNT", kind)
            return
        b = self.behaviour
        if self._tx is not None:
            self._ack(partner, MAV_MISSION_ERROR, now, kind)  # PX4: "IGN MISSION_COUNT: Busy"
            return
        rx = self._rx
        if rx is not None:
            if rx.partner != partner or rx.mission_type != kind:
                self._ack(partner, b.count_other_code, now, kind)
                return
            if not b.count_restarts:
                if b.give_up_on_any_item:
                    rx.last_item = now
                if rx.expected == 0:
                    self._request(rx, now)  # PX4: our request was lost, ask again
                else:
                    self._ack(partner, b.count_busy_code, now, kind)  # PX4: busy, goes on
                return
            # ArduPilot: the same ground station may start over.
        if count > self.options.max_items:
            self._rx = None
            self._refuse(partner, MAV_MISSION_NO_SPACE, now, f"MISSION_COUNT {count}", kind)
            return
        if count == 0:
            self._rx = None
            self._stored[kind] = self._empty(kind)
            self._last_transfer = (partner, kind, 0)
            self._event("upload", f"0 {MISSION_TYPE_NAMES[kind]} items (cleared)", now)
            self._ack(partner, MAV_MISSION_ACCEPTED, now, kind)
            return
        self._rx = _Receive(partner, kind, count, [], now, now)
        self._request(self._rx, now)

    def _on_item(self, msg: Any, partner: tuple[int, int], now: float, kind: int) -> None:
        seq = int(msg.seq)
        b = self.behaviour
        rx = self._rx
        if rx is None:
            if b.idle_item_answers:
                if self._last_transfer == (partner, kind, seq + 1):
                    self._ack(partner, MAV_MISSION_ACCEPTED, now, kind)  # "a duplicate"
                else:
                    self._ack(partner, MAV_MISSION_ERROR, now, kind)  # "No transfer"
            return  # ArduPilot ignores items outside an upload
        if partner != rx.partner or kind != rx.mission_type:
            self._ack(partner, b.other_partner_item_code, now, kind)
            return
        if b.give_up_on_any_item:
            rx.last_item = now  # PX4: any item of the transfer keeps it alive
        if seq != rx.expected:
            self._ack(partner, b.unexpected_item_code, now, kind)
            return  # PX4 drops it and asks again on its timer
        refusal = self._rejects("item", kind, seq)
        if refusal is not None:
            self._rx = None
            self._refuse(partner, refusal, now, f"item {seq}", kind)
            return
        rx.buffer.append(item_from_message(msg))
        rx.last_item = now
        self._items_received += 1
        restart_at = self.faults.restart_after_items
        if restart_at is not None and not self._restarted and self._items_received >= restart_at:
            self._restart(now)
            return
        if rx.expected < rx.count:
            self._request(rx, now)
            return
        self._commit(rx, now)
        self._rx = None
        self._last_transfer = (partner, kind, rx.count)
        if self._final_acks_dropped < self.faults.drop_final_acks:
            self._final_acks_dropped += 1
            name = MISSION_TYPE_NAMES[kind]
            self._event("ack-dropped", f"the final MISSION_ACK of a {name} upload", now)
            return
        self._ack(partner, MAV_MISSION_ACCEPTED, now, kind)

    def _commit(self, rx: _Receive, now: float) -> None:
        kind = rx.mission_type
        if kind == MAV_MISSION_TYPE_MISSION:
            self._received = tuple(rx.buffer)
        stored = list(rx.buffer)
        if self._has_home(kind):
            stored[0] = home_item(self.options.home)  # seq 0 stays the vehicle's own home
        bad = self.faults.corrupt_seq
        if bad is not None and 0 <= bad < len(stored):
            stored[bad] = replace(stored[bad], lat_e7=stored[bad].lat_e7 + 1)
        self._stored[kind] = stored
        self._event("upload", f"{rx.count} {MISSION_TYPE_NAMES[kind]} items accepted", now)

    def _on_request_list(self, partner: tuple[int, int], now: float, kind: int) -> None:
        refusal = self._rejects("download", kind)
        if refusal is not None:
            self._refuse(partner, refusal, now, "MISSION_REQUEST_LIST", kind)
            return
        if self._rx is not None:
            self._ack(partner, self.behaviour.list_while_receiving_code, now, kind)
            return
        tx = self._tx
        if tx is not None and tx.seq >= tx.count:
            self._tx = tx = None  # PX4: every item went out; the ACK may have been lost
        if tx is not None and (tx.partner != partner or tx.mission_type != kind):
            return  # PX4: "Mission download request ignored, already active"
        stored = self._stored[kind]
        if self.behaviour.sequential_download:
            self._tx = _Send(partner, kind, len(stored), 0, now)
        self._event("download", f"{len(stored)} {MISSION_TYPE_NAMES[kind]} items", now)
        self._emit(
            self.link.dialect.MAVLink_mission_count_message(
                partner[0], partner[1], len(stored), kind
            ),
            now,
        )

    def _on_request(self, seq: int, partner: tuple[int, int], now: float, kind: int) -> None:
        b = self.behaviour
        if self._rx is not None:
            self._ack(partner, b.request_while_receiving_code, now, kind)
            return
        stored = self._stored[kind]
        if b.sequential_download:
            tx = self._tx
            if tx is None or tx.partner != partner:
                return  # PX4 idle: "Silently ignore this"
            if tx.mission_type != kind:
                return  # PX4: "Unexpected mission type", ignored
            tx.last_request = now
            if seq == tx.seq and tx.seq < tx.count:
                tx.seq += 1
            elif seq != tx.seq - 1:
                # "Req. WP was unexpected": the download ends with an error.
                self._tx = None
                self._event("download-failed", f"request for seq {seq} out of order", now)
                self._ack(partner, MAV_MISSION_ERROR, now, kind)
                return
        if seq >= len(stored):
            self._tx = None
            self._ack(partner, b.request_out_of_range_code, now, kind)
            return
        item = stored[seq]
        # ArduPilot reports the plain global frames; PX4 (in INT mode) the superseded _INT
        # ones, which readers must still accept.
        frame = normalise_frame(item.frame) if b.plain_frames else int_frame(item.frame)
        self._emit(
            self.link.dialect.MAVLink_mission_item_int_message(
                partner[0],
                partner[1],
                seq,
                frame,
                int(item.command),
                0,
                1 if item.autocontinue else 0,
                *item.params,
                item.lat_e7,
                item.lon_e7,
                item.alt_m,
                kind,
            ),
            now,
        )

    def _on_clear(self, partner: tuple[int, int], now: float, kind: int) -> None:
        refusal = self._rejects("clear", kind)
        if refusal is not None:
            self._refuse(partner, refusal, now, "MISSION_CLEAR_ALL", kind)
            return
        if self._rx is not None or self._tx is not None:
            self._ack(partner, self.behaviour.clear_while_busy_code, now, kind)
            return  # PX4 ignores a clear while busy
        self._stored[kind] = self._empty(kind)
        self._event("clear", f"{MISSION_TYPE_NAMES[kind]} cleared", now)
        self._ack(partner, MAV_MISSION_ACCEPTED, now, kind)

    def _handle_other(self, msg: Any, now: float) -> None:
        """MAV_CMD_REQUEST_MESSAGE(HOME_POSITION): answer it, outside the fault model."""
        if msg.get_type() != "COMMAND_LONG" or not self._for_us(msg):
            return
        if int(msg.command) != MAV_CMD_REQUEST_MESSAGE:
            return
        if int(round(msg.param1)) != MAVLINK_MSG_ID_HOME_POSITION:
            return
        dialect = self.link.dialect
        self.link.send(
            dialect.MAVLink_command_ack_message(MAV_CMD_REQUEST_MESSAGE, MAV_RESULT_ACCEPTED)
        )
        home = self.options.home
        self.link.send(
            dialect.MAVLink_home_position_message(
                home.lat_e7,
                home.lon_e7,
                int(round(home.alt_amsl_m * 1000)),
                0.0,
                0.0,
                0.0,
                [1.0, 0.0, 0.0, 0.0],
                0.0,
                0.0,
                0.0,
            )
        )

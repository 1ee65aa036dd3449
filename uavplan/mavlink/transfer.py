"""Mission upload, download and clear: explicit state machines over a :class:`~.link.Link`.

The protocol is the MAVLink mission protocol (mavlink-devguide, services/mission.md):

* upload: MISSION_COUNT -> the vehicle asks MISSION_REQUEST_INT(seq) (or the legacy
  MISSION_REQUEST) -> we answer MISSION_ITEM_INT(seq), for whatever seq it asks, as often
  as it asks -> MISSION_ACK. Success is only a MISSION_ACK with MAV_MISSION_ACCEPTED after
  every item has been served; any other result ends the upload and is reported by name
  (once the vehicle has stopped carrying on: see :class:`Machine`).
* download: MISSION_REQUEST_LIST -> MISSION_COUNT -> we ask MISSION_REQUEST_INT(0..n-1), one
  at a time and in order (PX4 aborts a download asked out of order) -> we send MISSION_ACK.
* clear: MISSION_CLEAR_ALL -> MISSION_ACK.

Every message that expects an answer has a timeout and is resent a bounded number of times.
The defaults are the spec's: 1.5 s (``timeout``, for MISSION_COUNT, MISSION_REQUEST_LIST,
MISSION_CLEAR_ALL and the vehicle's next request or ACK after an item), 0.25 s
(``item_timeout``, waiting for an item we asked for) and 5 retries.

While uploading, it is the vehicle that re-requests a lost item; we never send an item it
did not ask for except the one it asked for last, again, after ``timeout`` of silence (the
spec's "resend on timeout"; PX4 answers a repeated last item with its ACK again, which is how
a lost final ACK is recovered).

The machines are transport-agnostic: ``start(now)``, ``on_message(msg, now)`` and
``on_tick(now)`` return the messages to send; :func:`run_machine` drives one over a link.

Firmware policy is one object per autopilot (:data:`ARDUPILOT_POLICY`, :data:`PX4_POLICY`):
ArduPilot keeps the home position at seq 0, so the uploader writes a home item there and the
verify step does not compare it (the vehicle keeps its own home). PX4, and any autopilot
that is neither, gets the plain spec.
"""

from __future__ import annotations

import math
import struct
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from uavplan.errors import InputError, LinkError, UavplanError, VehicleRefusedError
from uavplan.mavlink.link import (
    ConnectOptions,
    Link,
    Session,
    Trace,
    VehicleInfo,
    connect,
    mavlink_dialect,
)
from uavplan.mission.items import (
    ARDUPILOT,
    DEFAULT_HOME,
    PX4,
    Command,
    Frame,
    Home,
    Mission,
    MissionItem,
)

# MAV_MISSION_RESULT values (common.xml).
MAV_MISSION_ACCEPTED = 0
MAV_MISSION_ERROR = 1
MAV_MISSION_UNSUPPORTED_FRAME = 2
MAV_MISSION_NO_SPACE = 4
MAV_MISSION_INVALID_PARAM1 = 6
MAV_MISSION_INVALID_SEQUENCE = 13
MAV_MISSION_DENIED = 14
MAV_MISSION_OPERATION_CANCELLED = 15
MAV_MISSION_TYPE_MISSION = 0
MAV_CMD_REQUEST_MESSAGE = 512
MAVLINK_MSG_ID_HOME_POSITION = 242

# Global frames and their _INT twins. The spec asks for the _INT variants in
# MISSION_ITEM_INT; files and uavplan's Frame use the plain ones. Both mean the same.
MAV_FRAME_GLOBAL_INT = 5
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10
MAV_FRAME_GLOBAL_TERRAIN_ALT_INT = 11
_TO_INT_FRAME = {
    Frame.GLOBAL: MAV_FRAME_GLOBAL_INT,
    Frame.GLOBAL_RELATIVE_ALT: MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT: MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}
_FROM_INT_FRAME = {wire: int(plain) for plain, wire in _TO_INT_FRAME.items()}
_GLOBAL_FRAMES = frozenset(_TO_INT_FRAME) | frozenset(_FROM_INT_FRAME)

Progress = Callable[[int, int], None]


def mission_result_name(code: int) -> str:
    """``MAV_MISSION_NO_SPACE`` for 4, and so on (from pymavlink's copy of common.xml)."""
    entry = mavlink_dialect().enums["MAV_MISSION_RESULT"].get(code)
    if entry is None or entry.name.endswith("ENUM_END"):
        return f"MAV_MISSION_RESULT {code}"
    return str(entry.name)


def mission_result_text(code: int) -> str:
    """The name and the spec's one-line description: 'MAV_MISSION_DENIED (Not accepting ...)'."""
    entry = mavlink_dialect().enums["MAV_MISSION_RESULT"].get(code)
    name = mission_result_name(code)
    description = (entry.description or "").strip().rstrip(".") if entry is not None else ""
    return f"{name} ({description})" if description else name


def normalise_frame(frame: int) -> int:
    """MAV_FRAME_GLOBAL_RELATIVE_ALT_INT -> MAV_FRAME_GLOBAL_RELATIVE_ALT, and so on."""
    return _FROM_INT_FRAME.get(int(frame), int(frame))


def wire_frame(frame: int) -> int:
    """The frame MISSION_ITEM_INT carries: the _INT variant of a global frame."""
    return _TO_INT_FRAME.get(int(frame), int(frame))


# -- options, policies, reports --------------------------------------------------------------


@dataclass(frozen=True)
class TransferOptions:
    """Timeouts (seconds) and retries; the defaults are the mission protocol spec's."""

    timeout: float = 1.5
    item_timeout: float = 0.25
    retries: int = 5

    def __post_init__(self) -> None:
        for name in ("timeout", "item_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"--{name.replace('_', '-')} must be a positive number of seconds")
        if not isinstance(self.retries, int) or self.retries < 0:
            raise InputError(f"--retries must be a whole number >= 0, not {self.retries!r}")

    @property
    def attempts(self) -> int:
        """How often one message is sent at most: the first time plus the retries."""
        return self.retries + 1


def home_item(home: Home) -> MissionItem:
    """The item ArduPilot keeps at seq 0: a waypoint at home, altitude AMSL."""
    return MissionItem(
        command=Command.NAV_WAYPOINT,
        frame=Frame.GLOBAL,
        params=(0.0, 0.0, 0.0, 0.0),
        lat_e7=home.lat_e7,
        lon_e7=home.lon_e7,
        alt_m=float(home.alt_amsl_m),
        autocontinue=True,
    )


@dataclass(frozen=True)
class FirmwarePolicy:
    """What one autopilot does differently from the plain spec."""

    name: str
    home_at_seq0: bool

    def wire_items(self, mission: Mission) -> tuple[MissionItem, ...]:
        """The items as uploaded: ArduPilot gets the mission's home at seq 0, PX4 does not."""
        if self.home_at_seq0:
            return (home_item(mission.home), *mission.items)
        return tuple(mission.items)

    def split_home(
        self, wire: Sequence[MissionItem]
    ) -> tuple[tuple[MissionItem, ...], Home | None]:
        """The mission items and, for ArduPilot, the home the vehicle holds at seq 0."""
        if not self.home_at_seq0 or not wire:
            return tuple(wire), None
        first = wire[0]
        home = None
        if (first.lat_e7, first.lon_e7) != (0, 0) and normalise_frame(first.frame) == Frame.GLOBAL:
            home = Home(first.lat_e7, first.lon_e7, float(first.alt_m))
        return tuple(wire[1:]), home


ARDUPILOT_POLICY = FirmwarePolicy(ARDUPILOT, home_at_seq0=True)
PX4_POLICY = FirmwarePolicy(PX4, home_at_seq0=False)


def policy_for(firmware: str) -> FirmwarePolicy:
    if firmware == ARDUPILOT:
        return ARDUPILOT_POLICY
    if firmware == PX4:
        return PX4_POLICY
    raise InputError(f"unknown firmware {firmware!r}; use ardupilot or px4")


@dataclass(frozen=True)
class TransferStats:
    """What one transfer cost on the link."""

    sent: int
    received: int
    resends: int
    repeated_requests: int
    ignored: int
    elapsed_s: float


@dataclass(frozen=True)
class ItemDifference:
    """One field where the vehicle holds something other than what was sent."""

    seq: int
    field: str
    sent: Any
    held: Any

    def __str__(self) -> str:
        return f"seq {self.seq} {self.field}: sent {self.sent!r}, vehicle holds {self.held!r}"


class VerifyError(VehicleRefusedError):
    """The read-back differs from what was sent (exit 1, like a refusal)."""

    def __init__(self, message: str, differences: tuple[ItemDifference, ...]) -> None:
        super().__init__(message)
        self.differences = differences


@dataclass(frozen=True)
class VerifyReport:
    compared: int
    skipped_seq0: bool
    stats: TransferStats


@dataclass(frozen=True)
class UploadReport:
    vehicle: VehicleInfo
    firmware: str
    mission_items: int
    wire_items: int
    home_at_seq0: bool
    stats: TransferStats
    verify: VerifyReport | None


@dataclass(frozen=True)
class DownloadReport:
    vehicle: VehicleInfo
    firmware: str
    mission: Mission
    wire_items: tuple[MissionItem, ...]
    home_source: str  # 'seq0', 'HOME_POSITION' or 'default'
    stats: TransferStats


@dataclass(frozen=True)
class ClearReport:
    vehicle: VehicleInfo
    stats: TransferStats


# -- messages --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Peer:
    """Our ids and the vehicle's, for addressing and for filtering what we hear."""

    system: int
    component: int
    target_system: int
    target_component: int

    @classmethod
    def of(cls, session: Session) -> Peer:
        link, vehicle = session.link, session.vehicle
        return cls(link.source_system, link.source_component, vehicle.system, vehicle.component)

    def accepts(self, msg: Any) -> bool:
        """From our vehicle, addressed to us (or to all), about the flight-plan mission."""
        if msg.get_srcSystem() != self.target_system:
            return False
        if msg.get_srcComponent() != self.target_component:
            return False
        if getattr(msg, "target_system", 0) not in (0, self.system):
            return False
        if getattr(msg, "target_component", 0) not in (0, self.component):
            return False
        return getattr(msg, "mission_type", MAV_MISSION_TYPE_MISSION) == MAV_MISSION_TYPE_MISSION


def item_message(dialect: Any, peer: Peer, seq: int, item: MissionItem) -> Any:
    return dialect.MAVLink_mission_item_int_message(
        peer.target_system,
        peer.target_component,
        seq,
        wire_frame(item.frame),
        int(item.command),
        1 if seq == 0 else 0,
        1 if item.autocontinue else 0,
        *(float(p) for p in item.params),
        int(item.lat_e7),
        int(item.lon_e7),
        float(item.alt_m),
        MAV_MISSION_TYPE_MISSION,
    )


def item_from_message(msg: Any) -> MissionItem:
    """A MissionItem from MISSION_ITEM_INT (or the legacy float MISSION_ITEM)."""
    frame = int(msg.frame)
    if msg.get_type() == "MISSION_ITEM":
        if frame in _GLOBAL_FRAMES:
            x, y = int(round(msg.x * 1e7)), int(round(msg.y * 1e7))
        else:
            x, y = int(msg.x), int(msg.y)
    else:
        x, y = int(msg.x), int(msg.y)
    return MissionItem(
        command=int(msg.command),
        frame=normalise_frame(frame),
        params=(float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4)),
        lat_e7=x,
        lon_e7=y,
        alt_m=float(msg.z),
        autocontinue=bool(msg.autocontinue),
    )


def check_items(items: Sequence[MissionItem]) -> None:
    """Refuse locally what MISSION_ITEM_INT cannot carry, before anything is sent."""
    if len(items) > 0xFFFF:
        raise InputError(f"a mission holds at most 65535 items, this one {len(items)}")
    for seq, item in enumerate(items):
        where = f"mission item {seq}"
        if not 0 <= int(item.command) <= 0xFFFF:
            raise InputError(f"{where}: command {item.command} is not a MAV_CMD (0..65535)")
        if not 0 <= int(item.frame) <= 0xFF:
            raise InputError(f"{where}: frame {item.frame} is not a MAV_FRAME (0..255)")
        for name in ("lat_e7", "lon_e7"):
            if not -(2**31) <= int(getattr(item, name)) < 2**31:
                raise InputError(f"{where}: {name} does not fit in int32")
        if item.has_position and int(item.frame) in _GLOBAL_FRAMES:
            if not -900_000_000 <= item.lat_e7 <= 900_000_000:
                raise InputError(f"{where}: latitude {item.lat_e7 / 1e7} is outside -90..90")
            if not -1_800_000_000 <= item.lon_e7 <= 1_800_000_000:
                raise InputError(f"{where}: longitude {item.lon_e7 / 1e7} is outside -180..180")
        if not math.isfinite(item.alt_m):
            raise InputError(f"{where}: altitude must be a finite number, not {item.alt_m}")


# -- the state machines ----------------------------------------------------------------------


class Step(Enum):
    SEND_COUNT = "send count"
    SEND_ITEMS = "send items"
    REQUEST_LIST = "request list"
    REQUEST_ITEMS = "request items"
    CLEAR = "clear"
    DONE = "done"
    FAILED = "failed"


@dataclass
class _Counters:
    sent: int = 0
    received: int = 0
    resends: int = 0
    repeated_requests: int = 0
    ignored: int = 0


class Machine:
    """Shared plumbing: a deadline, a try counter, a held refusal, counters, the outcome.

    A MISSION_ACK with an error does not end the operation at once. MISSION_ACK names no
    operation, so an error ACK may be stale (PX4 answers a late duplicate of an upload's
    item with MAV_MISSION_ERROR after the upload ended) or not final (ArduPilot answers an
    unexpected item with MAV_MISSION_INVALID_SEQUENCE and goes on; PX4 answers a repeated
    MISSION_COUNT with MAV_MISSION_ERROR and goes on). The refusal is held for ``timeout``:
    if the vehicle carries on with the operation it is dropped, otherwise it is what the
    operation fails with, by name.
    """

    what = "operation"

    def __init__(self, peer: Peer, options: TransferOptions, dialect: Any) -> None:
        self.peer = peer
        self.options = options
        self.dialect = dialect
        self.step = Step.DONE
        self.deadline = math.inf
        self.tries = 0
        self.error: UavplanError | None = None
        self.counters = _Counters()
        self.started = 0.0
        self.finished = 0.0
        self.refusal: int | None = None
        self.refusal_at = math.inf
        self.refusals_dropped = 0

    @property
    def done(self) -> bool:
        return self.step in (Step.DONE, Step.FAILED)

    @property
    def wake_at(self) -> float:
        """When on_tick next has something to do."""
        held = self.refusal_at + self.options.timeout if self.refusal is not None else math.inf
        return min(self.deadline, held)

    def _finish(self, now: float) -> None:
        self.step = Step.DONE
        self.finished = now
        self.deadline = math.inf
        self.refusal = None

    def _fail(self, now: float, error: UavplanError) -> None:
        self.step = Step.FAILED
        self.error = error
        self.finished = now
        self.deadline = math.inf

    def _arm(self, now: float, timeout: float, *, first: bool) -> None:
        self.tries = 1 if first else self.tries + 1
        self.deadline = now + timeout

    def _hold_refusal(self, code: int, now: float) -> None:
        if self.refusal is None:
            self.refusal_at = now
        # PX4 answers a late duplicate of a refused item with the generic MAV_MISSION_ERROR:
        # it must not hide the specific reason already held.
        elif code == MAV_MISSION_ERROR and self.refusal != MAV_MISSION_ERROR:
            return
        self.refusal = code

    def _carried_on(self) -> None:
        """The vehicle answered as the operation expects: a held refusal was not final."""
        if self.refusal is not None:
            self.refusal = None
            self.refusals_dropped += 1

    def _refused(self) -> VehicleRefusedError:
        assert self.refusal is not None
        return VehicleRefusedError(
            f"vehicle refused the {self.what}: {mission_result_text(self.refusal)}"
        )

    def on_tick(self, now: float) -> list[Any]:
        if self.done:
            return []
        if self.refusal is not None and now >= self.refusal_at + self.options.timeout:
            self._fail(now, self._refused())
            return []
        if now < self.deadline:
            return []
        if self.tries >= self.options.attempts:
            self._fail(now, self._refused() if self.refusal is not None else self._timed_out())
            return []
        self.counters.resends += 1
        return self._out(*self._resend(now))

    def _resend(self, now: float) -> list[Any]:
        raise NotImplementedError

    def _timed_out(self) -> UavplanError:
        raise NotImplementedError

    def stats(self) -> TransferStats:
        c = self.counters
        return TransferStats(
            sent=c.sent,
            received=c.received,
            resends=c.resends,
            repeated_requests=c.repeated_requests,
            ignored=c.ignored,
            elapsed_s=max(0.0, self.finished - self.started),
        )

    def _ack(self, code: int) -> Any:
        return self.dialect.MAVLink_mission_ack_message(
            self.peer.target_system, self.peer.target_component, code, MAV_MISSION_TYPE_MISSION
        )

    def _out(self, *msgs: Any) -> list[Any]:
        self.counters.sent += len(msgs)
        return list(msgs)

    def _relevant(self, msg: Any, types: frozenset[str]) -> bool:
        if msg.get_type() not in types:
            return False
        if not self.peer.accepts(msg):
            self.counters.ignored += 1
            return False
        self.counters.received += 1
        return True

    def start(self, now: float) -> list[Any]:
        raise NotImplementedError

    def on_message(self, msg: Any, now: float) -> list[Any]:
        raise NotImplementedError


class UploadMachine(Machine):
    """The ground side of a mission upload (SEND_COUNT -> SEND_ITEMS -> DONE)."""

    TYPES = frozenset({"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"})
    what = "upload"

    def __init__(
        self,
        items: Sequence[MissionItem],
        peer: Peer,
        options: TransferOptions,
        dialect: Any,
        on_progress: Progress | None = None,
    ) -> None:
        super().__init__(peer, options, dialect)
        self.items = tuple(items)
        self.on_progress = on_progress
        self.served: set[int] = set()
        self.last_seq: int | None = None
        self.last_progress = 0.0
        self.early_accepts = 0

    def _count(self) -> Any:
        return self.dialect.MAVLink_mission_count_message(
            self.peer.target_system,
            self.peer.target_component,
            len(self.items),
            MAV_MISSION_TYPE_MISSION,
        )

    def _item(self, seq: int) -> Any:
        return item_message(self.dialect, self.peer, seq, self.items[seq])

    def start(self, now: float) -> list[Any]:
        self.started = self.last_progress = now
        self.step = Step.SEND_COUNT
        self._arm(now, self.options.timeout, first=True)
        if self.on_progress is not None:
            self.on_progress(0, len(self.items))
        return self._out(self._count())

    def _resend(self, now: float) -> list[Any]:
        self._arm(now, self.options.timeout, first=False)
        if self.step is Step.SEND_COUNT:
            return [self._count()]
        assert self.last_seq is not None
        return [self._item(self.last_seq)]  # the item asked for last, asked for again

    def _timed_out(self) -> UavplanError:
        n = len(self.items)
        spacing = f"{self.tries} tries {self.options.timeout:g} s apart"
        if self.step is Step.SEND_COUNT:
            return LinkError(
                f"upload timed out: no MISSION_REQUEST from the vehicle after MISSION_COUNT "
                f"({spacing})"
            )
        if len(self.served) == n:
            return LinkError(
                f"upload timed out: every item was sent but the vehicle sent no MISSION_ACK "
                f"after the last one ({spacing}); it may or may not hold the new mission "
                f"(uavplan download shows what it holds)"
            )
        return LinkError(
            f"upload timed out: the vehicle stopped requesting items after seq {self.last_seq} "
            f"({len(self.served)}/{n} served; {spacing})"
        )

    def on_message(self, msg: Any, now: float) -> list[Any]:
        if self.done or not self._relevant(msg, self.TYPES):
            return []
        if msg.get_type() == "MISSION_ACK":
            return self._on_ack(int(msg.type), now)
        seq = int(msg.seq)
        n = len(self.items)
        if seq >= n:
            self.counters.ignored += 1  # a request beyond the count we sent: not ours
            return []
        self._carried_on()
        self.step = Step.SEND_ITEMS
        if seq in self.served:
            self.counters.repeated_requests += 1
            stalled = now - self.last_progress
            if stalled > self.options.attempts * self.options.timeout:
                self._fail(
                    now,
                    LinkError(
                        f"upload stalled: the vehicle kept re-requesting seq {seq} for "
                        f"{stalled:.1f} s without accepting it"
                    ),
                )
                return []
        else:
            self.served.add(seq)
            self.last_progress = now
            if self.on_progress is not None:
                self.on_progress(len(self.served), n)
        self.last_seq = seq
        self._arm(now, self.options.timeout, first=True)
        return self._out(self._item(seq))

    def _on_ack(self, code: int, now: float) -> list[Any]:
        if code != MAV_MISSION_ACCEPTED:
            self._hold_refusal(code, now)
        elif len(self.served) == len(self.items):
            self._finish(now)
        else:
            # Accepted before every item was asked for: a stale ACK from an earlier
            # operation, or a vehicle that lost track. Never a success.
            self.early_accepts += 1
            self.counters.ignored += 1
        return []


class DownloadMachine(Machine):
    """The ground side of a mission download (REQUEST_LIST -> REQUEST_ITEMS -> DONE)."""

    TYPES = frozenset({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"})
    what = "download"

    def __init__(
        self,
        peer: Peer,
        options: TransferOptions,
        dialect: Any,
        on_progress: Progress | None = None,
    ) -> None:
        super().__init__(peer, options, dialect)
        self.on_progress = on_progress
        self.count = 0
        self.items: list[MissionItem] = []
        self.legacy_items = 0

    def _list(self) -> Any:
        return self.dialect.MAVLink_mission_request_list_message(
            self.peer.target_system, self.peer.target_component, MAV_MISSION_TYPE_MISSION
        )

    def _request(self) -> Any:
        return self.dialect.MAVLink_mission_request_int_message(
            self.peer.target_system,
            self.peer.target_component,
            len(self.items),
            MAV_MISSION_TYPE_MISSION,
        )

    def start(self, now: float) -> list[Any]:
        self.started = now
        self.step = Step.REQUEST_LIST
        self._arm(now, self.options.timeout, first=True)
        return self._out(self._list())

    def _resend(self, now: float) -> list[Any]:
        if self.step is Step.REQUEST_LIST:
            self._arm(now, self.options.timeout, first=False)
            return [self._list()]
        self._arm(now, self.options.item_timeout, first=False)
        return [self._request()]

    def _timed_out(self) -> UavplanError:
        if self.step is Step.REQUEST_LIST:
            what = "no MISSION_COUNT after MISSION_REQUEST_LIST"
            spacing = self.options.timeout
        else:
            what = f"no MISSION_ITEM_INT for seq {len(self.items)} of {self.count}"
            spacing = self.options.item_timeout
        return LinkError(f"download timed out: {what} ({self.tries} tries {spacing:g} s apart)")

    def on_message(self, msg: Any, now: float) -> list[Any]:
        if self.done or not self._relevant(msg, self.TYPES):
            return []
        kind = msg.get_type()
        if kind == "MISSION_ACK":
            if int(msg.type) == MAV_MISSION_ACCEPTED:
                self.counters.ignored += 1  # stale, from an earlier operation
            else:
                self._hold_refusal(int(msg.type), now)
            return []
        if kind == "MISSION_COUNT":
            if self.step is not Step.REQUEST_LIST:
                self.counters.ignored += 1
                return []
            self._carried_on()
            self.count = int(msg.count)
            if self.on_progress is not None:
                self.on_progress(0, self.count)
            if self.count == 0:
                self._finish(now)
                return self._out(self._ack(MAV_MISSION_ACCEPTED))
            self.step = Step.REQUEST_ITEMS
            self._arm(now, self.options.item_timeout, first=True)
            return self._out(self._request())
        # MISSION_ITEM_INT / MISSION_ITEM
        if self.step is not Step.REQUEST_ITEMS:
            self.counters.ignored += 1
            return []
        seq, expected = int(msg.seq), len(self.items)
        if seq != expected:
            self.counters.ignored += 1
            if seq > expected:  # the spec: re-request the expected item
                return self._out(self._request())
            return []  # a duplicate of one we have
        self._carried_on()
        if kind == "MISSION_ITEM":
            self.legacy_items += 1
        self.items.append(item_from_message(msg))
        if self.on_progress is not None:
            self.on_progress(len(self.items), self.count)
        if len(self.items) == self.count:
            self._finish(now)
            return self._out(self._ack(MAV_MISSION_ACCEPTED))
        self._arm(now, self.options.item_timeout, first=True)
        return self._out(self._request())


class ClearMachine(Machine):
    """MISSION_CLEAR_ALL -> MISSION_ACK."""

    TYPES = frozenset({"MISSION_ACK"})
    what = "clear"

    def _clear(self) -> Any:
        return self.dialect.MAVLink_mission_clear_all_message(
            self.peer.target_system, self.peer.target_component, MAV_MISSION_TYPE_MISSION
        )

    def start(self, now: float) -> list[Any]:
        self.started = now
        self.step = Step.CLEAR
        self._arm(now, self.options.timeout, first=True)
        return self._out(self._clear())

    def _resend(self, now: float) -> list[Any]:
        self._arm(now, self.options.timeout, first=False)
        return [self._clear()]

    def _timed_out(self) -> UavplanError:
        return LinkError(
            f"clear timed out: no MISSION_ACK after MISSION_CLEAR_ALL "
            f"({self.tries} tries {self.options.timeout:g} s apart)"
        )

    def on_message(self, msg: Any, now: float) -> list[Any]:
        if self.done or not self._relevant(msg, self.TYPES):
            return []
        if int(msg.type) == MAV_MISSION_ACCEPTED:
            self._finish(now)
        else:
            self._hold_refusal(int(msg.type), now)
        return []


def run_machine(link: Link, machine: Machine) -> TransferStats:
    """Drive ``machine`` over ``link`` until it is done; raise its error if it failed."""
    for msg in machine.start(time.monotonic()):
        link.send(msg)
    while not machine.done:
        msg = link.recv(max(0.0, machine.wake_at - time.monotonic()))
        now = time.monotonic()
        out = machine.on_message(msg, now) if msg is not None else []
        out += machine.on_tick(now)
        for reply in out:
            link.send(reply)
    if machine.error is not None:
        raise machine.error
    return machine.stats()


# -- comparing -------------------------------------------------------------------------------


def _float32(value: float) -> float:
    try:
        return float(struct.unpack("<f", struct.pack("<f", value))[0])
    except OverflowError:
        return math.copysign(math.inf, value)


def _same_float32(sent: float, held: float) -> bool:
    a, b = _float32(sent), _float32(held)
    return (math.isnan(a) and math.isnan(b)) or a == b


ALTITUDE_TOLERANCE_M = 0.01


def compare_items(
    sent: Sequence[MissionItem], held: Sequence[MissionItem], *, skip_seq0: bool = False
) -> tuple[ItemDifference, ...]:
    """Every difference between what was sent and what the vehicle holds.

    command, autocontinue and x/y (1e-7 degree) must be equal; the frame equal up to the
    _INT twin; param1..4 equal as float32 (the wire's precision; NaN equals NaN); the
    altitude within 1 cm. With ``skip_seq0`` (ArduPilot) seq 0, the vehicle's own home, is
    not compared.
    """
    differences: list[ItemDifference] = []
    if len(sent) != len(held):
        differences.append(ItemDifference(-1, "count", len(sent), len(held)))
    for seq, (a, b) in enumerate(zip(sent, held, strict=False)):
        if skip_seq0 and seq == 0:
            continue
        if int(a.command) != int(b.command):
            differences.append(ItemDifference(seq, "command", int(a.command), int(b.command)))
        if normalise_frame(a.frame) != normalise_frame(b.frame):
            differences.append(ItemDifference(seq, "frame", int(a.frame), int(b.frame)))
        for index, (pa, pb) in enumerate(zip(a.params, b.params, strict=True), start=1):
            if not _same_float32(pa, pb):
                differences.append(ItemDifference(seq, f"param{index}", pa, pb))
        if int(a.lat_e7) != int(b.lat_e7):
            differences.append(ItemDifference(seq, "lat_e7 (x)", int(a.lat_e7), int(b.lat_e7)))
        if int(a.lon_e7) != int(b.lon_e7):
            differences.append(ItemDifference(seq, "lon_e7 (y)", int(a.lon_e7), int(b.lon_e7)))
        if not abs(float(a.alt_m) - float(b.alt_m)) <= ALTITUDE_TOLERANCE_M:
            differences.append(ItemDifference(seq, "alt_m (z)", a.alt_m, b.alt_m))
        if bool(a.autocontinue) != bool(b.autocontinue):
            differences.append(ItemDifference(seq, "autocontinue", a.autocontinue, b.autocontinue))
    return tuple(differences)


# -- operations on a session -----------------------------------------------------------------


@dataclass
class _Opened:
    """A session we opened (and close) or one the caller passed in (and closes)."""

    session: Session
    owned: bool = field(default=False)

    def close(self) -> None:
        if self.owned:
            self.session.close()


def _open(
    connection: str | Session, options: ConnectOptions | None, trace: Trace | None
) -> _Opened:
    if isinstance(connection, Session):
        return _Opened(connection, owned=False)
    return _Opened(connect(connection, options, trace=trace), owned=True)


def upload_items(
    session: Session,
    items: Sequence[MissionItem],
    options: TransferOptions | None = None,
    *,
    on_progress: Progress | None = None,
) -> TransferStats:
    """Upload ``items`` exactly as given (seq 0 first; no firmware policy applied)."""
    check_items(items)
    machine = UploadMachine(
        items, Peer.of(session), options or TransferOptions(), session.link.dialect, on_progress
    )
    return run_machine(session.link, machine)


def download_items(
    session: Session,
    options: TransferOptions | None = None,
    *,
    on_progress: Progress | None = None,
) -> tuple[tuple[MissionItem, ...], TransferStats]:
    """Every item the vehicle holds, seq 0 first, as it sends them."""
    machine = DownloadMachine(
        Peer.of(session), options or TransferOptions(), session.link.dialect, on_progress
    )
    stats = run_machine(session.link, machine)
    return tuple(machine.items), stats


def clear_items(session: Session, options: TransferOptions | None = None) -> TransferStats:
    machine = ClearMachine(Peer.of(session), options or TransferOptions(), session.link.dialect)
    return run_machine(session.link, machine)


def verify_items(
    session: Session,
    sent: Sequence[MissionItem],
    options: TransferOptions | None = None,
) -> VerifyReport:
    """Download the mission back and compare it item by item; raise VerifyError on a difference."""
    policy = policy_for(session.vehicle.firmware)
    held, stats = download_items(session, options)
    differences = compare_items(sent, held, skip_seq0=policy.home_at_seq0)
    if differences:
        shown = "; ".join(str(d) for d in differences[:3])
        more = f" (and {len(differences) - 3} more)" if len(differences) > 3 else ""
        raise VerifyError(
            f"verify failed: the vehicle holds a different mission: {shown}{more}", differences
        )
    return VerifyReport(compared=len(sent), skipped_seq0=policy.home_at_seq0, stats=stats)


def upload_mission(
    mission: Mission,
    connection: str | Session,
    *,
    connect_options: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    verify: bool = True,
    on_progress: Progress | None = None,
    trace: Trace | None = None,
) -> UploadReport:
    """Upload ``mission`` to the vehicle on ``connection`` (and read it back unless told not to).

    The firmware policy follows the vehicle's heartbeat (or ``connect_options.firmware``),
    not ``mission.firmware``: an ArduPilot vehicle gets ``mission.home`` at seq 0.
    Raises LinkError (exit 3) on a timeout, VehicleRefusedError (exit 1) on a refusal or a
    read-back that differs, InputError (exit 2) on items MISSION_ITEM_INT cannot carry.
    """
    transfer = transfer or TransferOptions()
    opened = _open(connection, connect_options, trace)
    try:
        session = opened.session
        policy = policy_for(session.vehicle.firmware)
        wire = policy.wire_items(mission)
        stats = upload_items(session, wire, transfer, on_progress=on_progress)
        verify_report = verify_items(session, wire, transfer) if verify else None
        return UploadReport(
            vehicle=session.vehicle,
            firmware=policy.name,
            mission_items=len(mission.items),
            wire_items=len(wire),
            home_at_seq0=policy.home_at_seq0,
            stats=stats,
            verify=verify_report,
        )
    finally:
        opened.close()


def _request_home(session: Session) -> None:
    """Ask for HOME_POSITION (MAV_CMD_REQUEST_MESSAGE); the answer is caught on the way."""
    link = session.link
    link.send(
        link.dialect.MAVLink_command_long_message(
            session.vehicle.system,
            session.vehicle.component,
            MAV_CMD_REQUEST_MESSAGE,
            0,
            float(MAVLINK_MSG_ID_HOME_POSITION),
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        )
    )


def download_mission(
    connection: str | Session,
    *,
    connect_options: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    on_progress: Progress | None = None,
    trace: Trace | None = None,
) -> DownloadReport:
    """Download the vehicle's mission as a :class:`Mission` (ArduPilot's seq 0 becomes its home).

    Without a seq 0 home (PX4), the home is the vehicle's HOME_POSITION if it sends one, else
    uavplan's default home; ``home_source`` says which.
    """
    transfer = transfer or TransferOptions()
    opened = _open(connection, connect_options, trace)
    try:
        session = opened.session
        policy = policy_for(session.vehicle.firmware)
        if not policy.home_at_seq0 and session.link.home_position is None:
            _request_home(session)
        wire, stats = download_items(session, transfer, on_progress=on_progress)
        items, home = policy.split_home(wire)
        source = "seq0"
        if home is None:
            position = session.link.home_position
            if position is not None and position.get_srcSystem() == session.vehicle.system:
                home = Home(
                    int(position.latitude), int(position.longitude), position.altitude / 1000.0
                )
                source = "HOME_POSITION"
            else:
                home, source = DEFAULT_HOME, "default"
        mission = Mission(
            items=items,
            home=home,
            firmware=policy.name,
            vehicle_type=session.vehicle.vehicle_type,
        )
        return DownloadReport(
            vehicle=session.vehicle,
            firmware=policy.name,
            mission=mission,
            wire_items=wire,
            home_source=source,
            stats=stats,
        )
    finally:
        opened.close()


def clear_mission(
    connection: str | Session,
    *,
    connect_options: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    trace: Trace | None = None,
) -> ClearReport:
    """Clear the vehicle's mission (MISSION_CLEAR_ALL)."""
    opened = _open(connection, connect_options, trace)
    try:
        stats = clear_items(opened.session, transfer)
        return ClearReport(vehicle=opened.session.vehicle, stats=stats)
    finally:
        opened.close()

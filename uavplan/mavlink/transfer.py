"""Mission upload, download and clear on a vehicle: the public calls.

Each call works on the mission types it is given (``types``: "mission", "fence", "rally";
:func:`types_held` is what a Mission holds), one after the other, each with its own state
machine (:mod:`.machines`). The vocabulary is in :mod:`.protocol`, the firmware policy
(ArduPilot's home at seq 0 of the mission type) in :mod:`.policy`, the reports in
:mod:`.reports` and the item comparison in :mod:`.compare`; the names most callers need are
re-exported here.

A lost final ACK: when every item was served and the final MISSION_ACK does not come within
``timeout``, an upload with verify on reads the type back at once (serving any item the
vehicle still asks for, see :class:`~.machines.DownloadMachine`). It succeeds only if the
vehicle holds exactly what was sent (``final_ack`` "lost" in the report); a different
read-back is a VerifyError (exit 1); a read-back that fails too is a LinkError (exit 3).
With verify off, the machine resends the last item as before and a missing ACK is a
LinkError.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace

from uavplan.errors import InputError, LinkError, UavplanError
from uavplan.mavlink.compare import ALTITUDE_TOLERANCE_M, ItemDifference, VerifyError, compare_items
from uavplan.mavlink.link import ConnectOptions, Session, Trace, connect
from uavplan.mavlink.machines import (
    ClearMachine,
    DownloadMachine,
    Machine,
    Progress,
    RoundTrips,
    Step,
    TransferOptions,
    TransferStats,
    UploadMachine,
    run_machine,
)
from uavplan.mavlink.policy import (
    ARDUPILOT_POLICY,
    PX4_POLICY,
    FirmwarePolicy,
    home_item,
    policy_for,
)
from uavplan.mavlink.protocol import (
    MAV_CMD_REQUEST_MESSAGE,
    MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    MAV_MISSION_ACCEPTED,
    MAV_MISSION_DENIED,
    MAV_MISSION_ERROR,
    MAV_MISSION_INVALID_PARAM1,
    MAV_MISSION_INVALID_SEQUENCE,
    MAV_MISSION_NO_SPACE,
    MAV_MISSION_OPERATION_CANCELLED,
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION,
    MAV_MISSION_TYPE_RALLY,
    MAV_MISSION_UNSUPPORTED_FRAME,
    MAVLINK_MSG_ID_HOME_POSITION,
    MISSION_TYPE_NAMES,
    MISSION_TYPES,
    Peer,
    check_items,
    int_frame,
    item_from_message,
    item_message,
    mission_result_name,
    mission_result_text,
    normalise_frame,
    wire_frame,
)
from uavplan.mavlink.reports import (
    FINAL_ACK_LOST,
    FINAL_ACK_NONE,
    FINAL_ACK_RECEIVED,
    HOLDS_NEW,
    HOLDS_OTHER,
    HOLDS_UNKNOWN,
    ClearReport,
    DownloadReport,
    Holding,
    PartTransfer,
    PartUpload,
    UploadReport,
    VerifyReport,
)
from uavplan.mission.fence import fence_from_items, rally_from_items
from uavplan.mission.items import DEFAULT_HOME, Home, Mission, MissionItem

__all__ = [
    "ALTITUDE_TOLERANCE_M",
    "ARDUPILOT_POLICY",
    "FINAL_ACK_LOST",
    "FINAL_ACK_NONE",
    "FINAL_ACK_RECEIVED",
    "HOLDS_NEW",
    "HOLDS_OTHER",
    "HOLDS_UNKNOWN",
    "MAVLINK_MSG_ID_HOME_POSITION",
    "MAV_CMD_REQUEST_MESSAGE",
    "MAV_FRAME_GLOBAL_INT",
    "MAV_FRAME_GLOBAL_RELATIVE_ALT_INT",
    "MAV_FRAME_GLOBAL_TERRAIN_ALT",
    "MAV_FRAME_GLOBAL_TERRAIN_ALT_INT",
    "MAV_MISSION_ACCEPTED",
    "MAV_MISSION_DENIED",
    "MAV_MISSION_ERROR",
    "MAV_MISSION_INVALID_PARAM1",
    "MAV_MISSION_INVALID_SEQUENCE",
    "MAV_MISSION_NO_SPACE",
    "MAV_MISSION_OPERATION_CANCELLED",
    "MAV_MISSION_TYPE_FENCE",
    "MAV_MISSION_TYPE_MISSION",
    "MAV_MISSION_TYPE_RALLY",
    "MAV_MISSION_UNSUPPORTED_FRAME",
    "MISSION_TYPES",
    "MISSION_TYPE_NAMES",
    "PX4_POLICY",
    "ClearMachine",
    "ClearReport",
    "DownloadMachine",
    "DownloadReport",
    "FirmwarePolicy",
    "Holding",
    "ItemDifference",
    "Machine",
    "PartTransfer",
    "PartUpload",
    "Peer",
    "Progress",
    "RoundTrips",
    "Step",
    "TransferOptions",
    "TransferStats",
    "UploadIncompleteError",
    "UploadMachine",
    "UploadReport",
    "VerifyError",
    "VerifyReport",
    "check_items",
    "clear_items",
    "clear_mission",
    "compare_items",
    "download_items",
    "download_mission",
    "held_equal",
    "home_item",
    "int_frame",
    "item_from_message",
    "item_message",
    "mission_result_name",
    "mission_result_text",
    "normalise_frame",
    "parse_types",
    "policy_for",
    "run_machine",
    "types_held",
    "upload_items",
    "upload_mission",
    "verify_items",
    "wire_frame",
]

TYPE_ORDER = ("mission", "fence", "rally")


def parse_types(text: str | Iterable[str]) -> tuple[str, ...]:
    """'mission,fence' -> ('mission', 'fence'), in protocol order; InputError on others."""
    names = [n.strip().lower() for n in (text.split(",") if isinstance(text, str) else text)]
    names = [n for n in names if n]
    unknown = [n for n in names if n not in MISSION_TYPES]
    if unknown or not names:
        raise InputError(
            f"--types {','.join(names) or repr(text)}: use one or more of "
            f"{', '.join(TYPE_ORDER)} (comma-separated)"
        )
    return tuple(n for n in TYPE_ORDER if n in names)


def types_held(mission: Mission) -> tuple[str, ...]:
    """The types a Mission holds: the mission always, the fence and rally when not empty."""
    held = ["mission"]
    if not mission.fence.empty:
        held.append("fence")
    if mission.rally:
        held.append("rally")
    return tuple(held)


def _what(mission_type: int) -> str:
    return (
        "mission" if mission_type == MAV_MISSION_TYPE_MISSION else MISSION_TYPE_NAMES[mission_type]
    )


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
    mission_type: int = MAV_MISSION_TYPE_MISSION,
    on_progress: Progress | None = None,
) -> TransferStats:
    """Upload ``items`` exactly as given (seq 0 first; no firmware policy, no read-back)."""
    part = upload_part(
        session,
        items,
        mission_type,
        options or TransferOptions(),
        verify=False,
        on_progress=on_progress,
    )
    return part.stats


def download_items(
    session: Session,
    options: TransferOptions | None = None,
    *,
    mission_type: int = MAV_MISSION_TYPE_MISSION,
    on_progress: Progress | None = None,
    serving: Sequence[MissionItem] = (),
    round_trips: RoundTrips | None = None,
) -> tuple[tuple[MissionItem, ...], TransferStats]:
    """Every item of ``mission_type`` the vehicle holds, seq 0 first, as it sends them."""
    machine = DownloadMachine(
        Peer.of(session),
        options or TransferOptions(),
        session.link.dialect,
        on_progress,
        mission_type=mission_type,
        serving=serving,
        round_trips=round_trips,
    )
    stats = run_machine(session.link, machine)
    return tuple(machine.items), stats


def clear_items(
    session: Session,
    options: TransferOptions | None = None,
    *,
    mission_type: int = MAV_MISSION_TYPE_MISSION,
) -> TransferStats:
    machine = ClearMachine(
        Peer.of(session), options or TransferOptions(), session.link.dialect, mission_type
    )
    return run_machine(session.link, machine)


def verify_items(
    session: Session,
    sent: Sequence[MissionItem],
    options: TransferOptions | None = None,
    *,
    mission_type: int = MAV_MISSION_TYPE_MISSION,
    serving: Sequence[MissionItem] = (),
    round_trips: RoundTrips | None = None,
) -> VerifyReport:
    """Download ``mission_type`` back and compare it item by item; VerifyError on a difference."""
    skip = policy_for(session.vehicle.firmware).has_home(mission_type)

    # A read-back that differs is taken again once: MISSION_COUNT names no transaction, and a
    # late one from an earlier download (a duplicate MAVSDK kept serving) reads as the list.
    def read() -> tuple[TransferStats, tuple[ItemDifference, ...]]:
        held, stats = download_items(
            session, options, mission_type=mission_type, serving=serving, round_trips=round_trips
        )
        return stats, compare_items(sent, held, skip_seq0=skip)

    stats, differences = read()
    if differences:
        stats, differences = read()
        stats = replace(stats, restarts=stats.restarts + 1)
    if differences:
        shown = "; ".join(str(d) for d in differences[:3])
        more = f" (and {len(differences) - 3} more)" if len(differences) > 3 else ""
        raise VerifyError(
            f"verify failed: the vehicle holds a different {_what(mission_type)}: {shown}{more}",
            differences,
        )
    return VerifyReport(compared=len(sent), skipped_seq0=skip, stats=stats)


def upload_part(
    session: Session,
    wire: Sequence[MissionItem],
    mission_type: int,
    transfer: TransferOptions,
    *,
    verify: bool = True,
    on_progress: Progress | None = None,
    round_trips: RoundTrips | None = None,
) -> PartUpload:
    """Upload one mission type's wire items, verify them, resolve a lost final ACK.

    A restart (see :mod:`.machines`) begins the upload again, at most ``transfer.retries``
    times in all; a read-back after a lost final ACK that shows other items counts as one: the
    vehicle evidently did not take the upload, so it is uploaded again.
    """
    what = _what(mission_type)
    round_trips = round_trips if round_trips is not None else RoundTrips()
    policy = policy_for(session.vehicle.firmware)
    check_items(wire, what)
    restarts = 0
    while True:
        machine = UploadMachine(
            wire,
            Peer.of(session),
            transfer,
            session.link.dialect,
            on_progress,
            mission_type=mission_type,
            resolve_lost_ack=verify,
            round_trips=round_trips,
            silence=policy.silence_s,
            restart_limit=transfer.retries - restarts,
            rerequest=policy.rerequest_s,
        )
        stats = run_machine(session.link, machine)
        restarts += machine.restarts
        if not machine.ack_lost:
            break
        try:
            report = verify_items(
                session,
                wire,
                transfer,
                mission_type=mission_type,
                serving=wire,
                round_trips=round_trips,
            )
        except VerifyError as error:
            if restarts < transfer.retries:
                restarts += 1
                continue
            raise VerifyError(
                f"{what} upload: the final MISSION_ACK did not come and the read-back differs "
                f"from what was sent: {str(error).split(': ', 2)[-1]}",
                error.differences,
            ) from None
        except UavplanError as error:
            raise LinkError(
                f"{what} upload: the final MISSION_ACK did not come and the read-back failed "
                f"too ({error}); the vehicle may or may not hold the new {what}"
            ) from None
        return _part(session, wire, mission_type, stats, report, FINAL_ACK_LOST, restarts)
    # Serving too: a late duplicate of our MISSION_COUNT makes ArduPilot (and PX4, once idle)
    # begin the upload again; answered, it ends with the same items and the list follows.
    report = (
        verify_items(
            session,
            wire,
            transfer,
            mission_type=mission_type,
            serving=wire,
            round_trips=round_trips,
        )
        if verify
        else None
    )
    return _part(session, wire, mission_type, stats, report, FINAL_ACK_RECEIVED, restarts)


def _part(
    session: Session,
    wire: Sequence[MissionItem],
    mission_type: int,
    stats: TransferStats,
    report: VerifyReport | None,
    final_ack: str,
    restarts: int = 0,
) -> PartUpload:
    return PartUpload(
        mission_type=_what(mission_type),
        wire_items=len(wire),
        home_at_seq0=policy_for(session.vehicle.firmware).has_home(mission_type) and bool(wire),
        stats=stats,
        verify=report,
        final_ack=final_ack,
        restarts=restarts,
    )


def held_equal(
    session: Session,
    wire: Sequence[MissionItem],
    mission_type: int,
    transfer: TransferOptions,
    *,
    round_trips: RoundTrips | None = None,
) -> tuple[VerifyReport | None, int]:
    """Read ``mission_type`` back: a VerifyReport if the vehicle holds exactly ``wire``
    (as :func:`verify_items` compares), else None; and how many items it holds. A vehicle
    holding another number of items is not read on. Raises the download's errors."""
    machine = DownloadMachine(
        Peer.of(session),
        transfer,
        session.link.dialect,
        mission_type=mission_type,
        round_trips=round_trips,
        only_count=len(wire),
    )
    stats = run_machine(session.link, machine)
    if machine.cut_short:
        return None, machine.count
    skip = policy_for(session.vehicle.firmware).has_home(mission_type)
    if compare_items(wire, machine.items, skip_seq0=skip):
        return None, machine.count
    return VerifyReport(compared=len(wire), skipped_seq0=skip, stats=stats), machine.count


class UploadIncompleteError(UavplanError):
    """An upload of several types that failed part-way: ``report`` says, type by type, what
    the vehicle holds now; the exit code is the failure's (3 link, 1 refused)."""

    def __init__(self, message: str, exit_code: int, report: UploadReport) -> None:
        super().__init__(message)
        self.exit_code = exit_code
        self.report = report


def _holding(
    session: Session,
    name: str,
    wire: Sequence[MissionItem],
    transfer: TransferOptions,
    round_trips: RoundTrips,
) -> Holding:
    """What the vehicle holds of type ``name`` after a failure, by a read-back."""
    try:
        same, count = held_equal(
            session, wire, MISSION_TYPES[name], transfer, round_trips=round_trips
        )
    except UavplanError as error:
        return Holding(name, HOLDS_UNKNOWN, None, str(error))
    return Holding(name, HOLDS_NEW if same is not None else HOLDS_OTHER, count)


def upload_mission(
    mission: Mission,
    connection: str | Session,
    *,
    types: Sequence[str] | None = None,
    connect_options: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    verify: bool = True,
    on_progress: Progress | None = None,
    trace: Trace | None = None,
) -> UploadReport:
    """Upload ``mission``'s ``types`` (default :func:`types_held`) to the vehicle on
    ``connection``, reading each back unless told not to.

    The firmware policy follows the vehicle's heartbeat (or ``connect_options.firmware``),
    not ``mission.firmware``: an ArduPilot vehicle gets ``mission.home`` at seq 0 of the
    mission type. Raises LinkError (exit 3) on a timeout, VehicleRefusedError (exit 1) on a
    refusal or a read-back that differs, InputError (exit 2) on items MISSION_ITEM_INT cannot
    carry.

    With verify on, each type is read back first and not uploaded if the vehicle holds it
    already (``final_ack`` "not uploaded"): rerunning an upload that failed part-way resumes
    it, decided by what the vehicle holds, not by what an earlier run remembers. If a type
    fails after others went in, every type is read back and UploadIncompleteError (with the
    failure's exit code) carries the report of what the vehicle holds now, type by type.
    """
    transfer = transfer or TransferOptions()
    names = parse_types(types) if types is not None else types_held(mission)
    opened = _open(connection, connect_options, trace)
    try:
        session = opened.session
        policy = policy_for(session.vehicle.firmware)
        round_trips = RoundTrips()  # shared by every machine of this session
        wires = {name: policy.wire_items(mission, MISSION_TYPES[name]) for name in names}
        for name, wire in wires.items():
            check_items(wire, name)
        parts: list[PartUpload] = []
        for name in names:
            mission_type = MISSION_TYPES[name]
            try:
                parts.append(
                    _upload_or_keep(
                        session,
                        wires[name],
                        mission_type,
                        transfer,
                        verify=verify,
                        on_progress=on_progress
                        if mission_type == MAV_MISSION_TYPE_MISSION
                        else None,
                        round_trips=round_trips,
                    )
                )
            except UavplanError as error:
                if len(names) == 1:
                    raise
                raise _incomplete(
                    session, policy.name, mission, names, wires, parts, error, transfer
                ) from None
        return UploadReport(
            vehicle=session.vehicle,
            firmware=policy.name,
            mission_items=len(mission.items),
            parts=tuple(parts),
            holdings=tuple(
                Holding(part.mission_type, HOLDS_NEW, part.wire_items) for part in parts
            ),
        )
    finally:
        opened.close()


def _upload_or_keep(
    session: Session,
    wire: Sequence[MissionItem],
    mission_type: int,
    transfer: TransferOptions,
    *,
    verify: bool,
    on_progress: Progress | None,
    round_trips: RoundTrips,
) -> PartUpload:
    """:func:`upload_part`, unless (verify on) the vehicle holds ``wire`` already. A read-back
    that fails decides nothing: the upload goes ahead and its own outcome is reported."""
    if verify:
        try:
            same, _ = held_equal(session, wire, mission_type, transfer, round_trips=round_trips)
        except UavplanError:
            same = None
        if same is not None:
            if on_progress is not None:
                on_progress(len(wire), len(wire))
            return _part(session, wire, mission_type, same.stats, same, FINAL_ACK_NONE)
    return upload_part(
        session,
        wire,
        mission_type,
        transfer,
        verify=verify,
        on_progress=on_progress,
        round_trips=round_trips,
    )


def _incomplete(
    session: Session,
    firmware: str,
    mission: Mission,
    names: Sequence[str],
    wires: dict[str, tuple[MissionItem, ...]],
    parts: Sequence[PartUpload],
    error: UavplanError,
    transfer: TransferOptions,
) -> UploadIncompleteError:
    """The failure of a several-type upload, with what the vehicle holds of each type."""
    done = {part.mission_type: part for part in parts}
    round_trips = RoundTrips()  # a failing link's round trips are no guide
    holdings = tuple(
        Holding(name, HOLDS_NEW, done[name].wire_items)
        if name in done and done[name].verify is not None
        else _holding(session, name, wires[name], transfer, round_trips)
        for name in names
    )
    report = UploadReport(
        vehicle=session.vehicle,
        firmware=firmware,
        mission_items=len(mission.items),
        parts=tuple(parts),
        holdings=holdings,
    )
    held = "; ".join(str(holding) for holding in holdings)
    return UploadIncompleteError(
        f"{error}; the vehicle now holds: {held} (rerun the same upload to resume)",
        int(error.exit_code),
        report,
    )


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


def _home_position(session: Session) -> Home | None:
    position = session.link.home_position
    if position is not None and position.get_srcSystem() == session.vehicle.system:
        return Home(int(position.latitude), int(position.longitude), position.altitude / 1000.0)
    return None


def download_mission(
    connection: str | Session,
    *,
    types: Sequence[str] = ("mission",),
    connect_options: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    on_progress: Progress | None = None,
    trace: Trace | None = None,
) -> DownloadReport:
    """Download the vehicle's ``types`` as a :class:`Mission` (ArduPilot's seq 0 becomes its
    home; a type not downloaded is empty).

    Without a seq 0 home (PX4), the home is the vehicle's HOME_POSITION if it sends one, else
    uavplan's default home; ``home_source`` says which.
    """
    transfer = transfer or TransferOptions()
    names = parse_types(types)
    opened = _open(connection, connect_options, trace)
    try:
        session = opened.session
        policy = policy_for(session.vehicle.firmware)
        if not policy.home_at_seq0 and session.link.home_position is None:
            _request_home(session)
        parts = []
        for name in names:
            mission_type = MISSION_TYPES[name]
            progress = on_progress if mission_type == MAV_MISSION_TYPE_MISSION else None
            wire, stats = download_items(
                session, transfer, mission_type=mission_type, on_progress=progress
            )
            parts.append(PartTransfer(name, wire, stats))
        by_name = {part.mission_type: part.wire_items for part in parts}
        items, home = policy.split_home(by_name.get("mission", ()))
        source = "seq0"
        if home is None:
            home = _home_position(session)
            source = "HOME_POSITION"
            if home is None:
                home, source = DEFAULT_HOME, "default"
        where = f"the vehicle's {{}} ({connection if isinstance(connection, str) else 'link'})"
        mission = Mission(
            items=items,
            home=home,
            firmware=policy.name,
            vehicle_type=session.vehicle.vehicle_type,
            fence=fence_from_items(by_name.get("fence", ()), where.format("fence")),
            rally=rally_from_items(by_name.get("rally", ()), where.format("rally points")),
        )
        return DownloadReport(
            vehicle=session.vehicle,
            firmware=policy.name,
            mission=mission,
            home_source=source,
            parts=tuple(parts),
        )
    finally:
        opened.close()


def clear_mission(
    connection: str | Session,
    *,
    types: Sequence[str] = ("mission",),
    connect_options: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    trace: Trace | None = None,
) -> ClearReport:
    """Clear the vehicle's ``types`` (MISSION_CLEAR_ALL for each)."""
    names = parse_types(types)
    opened = _open(connection, connect_options, trace)
    try:
        parts = tuple(
            PartTransfer(
                name, (), clear_items(opened.session, transfer, mission_type=MISSION_TYPES[name])
            )
            for name in names
        )
        return ClearReport(vehicle=opened.session.vehicle, parts=parts)
    finally:
        opened.close()

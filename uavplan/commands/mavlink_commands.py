"""The MAVLink commands: ``upload``, ``download``, ``clear`` and ``vehicle``.

Each command parses options, calls the run API's vehicle side (:mod:`uavplan.vehicle`) and
prints the result; failures are raised as uavplan errors for the CLI's funnel (exit 1 refused, 2 bad
input, 3 link). pymavlink is imported only when a command runs.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict
from enum import Enum
from pathlib import Path
from typing import IO, TYPE_CHECKING, Annotated, Any

import typer

from uavplan.commands.link_options import (
    Connection,
    JsonOutput,
    LinkChoices,
    LogFile,
    link_options,
)
from uavplan.errors import InputError

if TYPE_CHECKING:
    from uavplan.mavlink.link import VehicleInfo
    from uavplan.mavlink.options import ConnectOptions, TransferOptions
    from uavplan.mavlink.reports import UploadReport
    from uavplan.mission.items import Mission

# Version of the --json objects of upload, download, clear and vehicle (a key of each).
REPORT_SCHEMA = 1


class VehicleFirmware(str, Enum):
    ardupilot = "ardupilot"
    px4 = "px4"


class RejectPoint(str, Enum):
    count = "count"
    item = "item"
    download = "download"
    clear = "clear"


def _warn(line: str) -> None:
    typer.echo(line, err=True)


# -- mission files ------------------------------------------------------------------------------


def load_mission(path: Path) -> Mission:
    """A mission from a .plan, a .waypoints or a plan result / mission .json file."""
    from uavplan.mission.files import read_mission

    return read_mission(path, on_warning=_warn)


def save_mission(path: Path, mission: Mission) -> None:
    from uavplan.mission.files import write_mission

    write_mission(path, mission, option="--output", on_warning=_warn)


# -- output -------------------------------------------------------------------------------------


class ProgressLine:
    """``label [#####.....] 123/500`` on stderr, redrawn in place, only on a terminal."""

    def __init__(self, label: str, stream: IO[str] | None = None) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = 0.0
        self._drawn = False

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if done < total and now - self._last < 0.05:
            return
        self._last = now
        width = 30
        filled = width if total == 0 else int(width * done / total)
        bar = "#" * filled + "." * (width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {done}/{total}")
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False


def _describe(vehicle: VehicleInfo) -> str:
    return (
        f"system {vehicle.system}/{vehicle.component} "
        f"({vehicle.autopilot_name}, {vehicle.firmware} policy)"
    )


def _emit_json(payload: dict[str, Any]) -> None:
    typer.echo(json.dumps({"schema": REPORT_SCHEMA, **payload}, allow_nan=False))


def _print_upload(report: UploadReport, mission: Mission | None = None) -> None:
    for part in report.parts:
        if part.mission_type == "mission":
            what = f"{report.mission_items} mission items"
            what += " + home at seq 0" if part.home_at_seq0 else ""
        else:
            what = f"{part.wire_items} {part.mission_type} items"
        typer.echo(
            f"uploaded {what} to {_describe(report.vehicle)} "
            f"in {part.stats.elapsed_s:.3f} s ({part.stats.resends} resends, "
            f"{part.stats.repeated_requests} repeated requests)"
        )
        if part.ack_lost:
            typer.echo(
                f"the final MISSION_ACK of the {part.mission_type} upload did not come: "
                "resolved by reading it back"
            )
        if part.verify is not None:
            note = " (seq 0, the vehicle's home, not compared)" if part.verify.skipped_seq0 else ""
            typer.echo(
                f"verified: the vehicle holds the same {part.verify.compared} "
                f"{part.mission_type} items{note} ({part.verify.stats.elapsed_s:.3f} s)"
            )
        else:
            typer.echo("not verified (--no-verify)")
    if mission is not None and report.part("fence") is not None:
        from uavplan.mission.fence import fence_summary

        summary = fence_summary(mission.fence)
        if summary is not None:
            typer.echo(f"fence: {summary}")


@contextmanager
def _progress(label: str, shown: bool) -> Iterator[ProgressLine]:
    """A progress line on a terminal (unless not ``shown``), ended however the transfer ends."""
    progress = ProgressLine(label)
    progress.enabled = progress.enabled and shown
    try:
        yield progress
    finally:
        progress.close()


def upload_from_plan(
    mission: Mission,
    connection: str,
    *,
    quiet: bool = False,
    verify: bool = True,
    connect_options: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
) -> UploadReport:
    """``uavplan plan ... --upload CONN``: upload (and verify) with the spec's defaults.

    Prints the upload summary on stdout and a progress line on a terminal, unless ``quiet``
    (``plan --json`` keeps stdout to its one JSON object). Raises uavplan errors.
    """
    from uavplan.vehicle import upload as upload_to

    with _progress("upload", not quiet) as progress:
        report = upload_to(
            mission,
            connection,
            connect=connect_options,
            transfer=transfer,
            verify=verify,
            on_progress=progress,
        )
    if not quiet:
        _print_upload(report, mission)
    return report


# -- commands -------------------------------------------------------------------------------------


@link_options()
def upload(
    mission_file: Annotated[
        Path, typer.Argument(metavar="MISSION", help="A .plan, .waypoints or plan result .json.")
    ],
    connection: Connection,
    verify: Annotated[
        bool, typer.Option("--verify/--no-verify", help="Download the mission back and compare.")
    ] = True,
    link: LinkChoices = LinkChoices(),
) -> None:
    """Upload a mission to a vehicle and verify it by reading back.

    MISSION is a .plan, .waypoints or plan result .json; its geofence and rally points go too.
    Each part is read back and compared (unless --no-verify).

    \b
    Example:
      uavplan upload A.plan --connection udpout:127.0.0.1:14550

    \b
    Exit codes:
      0  uploaded and verified
      1  the vehicle refused, or holds another mission
      2  bad input or usage (one line names the file, field or option)
      3  the link failed (no heartbeat, no answer after all retries)
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.vehicle import upload as upload_to

    connect, transfer = link.connect_options(), link.transfer_options()
    mission = load_mission(mission_file)
    with _progress("upload", not link.json_output) as progress:
        report = upload_to(
            mission,
            connection,
            types=link.types,
            verify=verify,
            connect=connect,
            transfer=transfer,
            log=link.log,
            on_progress=progress,
        )
    if link.json_output:
        _emit_json(
            {
                "command": "upload",
                "ok": True,
                "mission": str(mission_file),
                "connection": connection,
                **report.to_dict(),
            }
        )
        return
    _print_upload(report, mission)


@link_options()
def download(
    connection: Connection,
    output: Annotated[
        Path,
        typer.Option("--output", "-o", help="Write the mission to a .plan, .waypoints or .json."),
    ],
    link: LinkChoices = LinkChoices(),
) -> None:
    """Download the vehicle's mission to a file.

    With --types, its fence and rally points too; --output is a .plan, .waypoints or .json.

    \b
    Example:
      uavplan download --connection udpout:127.0.0.1:14550 --output held.plan

    \b
    Exit codes:
      0  downloaded
      1  the vehicle refused
      2  bad input or usage (one line names the file, field or option)
      3  the link failed (no heartbeat, no answer after all retries)
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.mission.files import mission_format
    from uavplan.vehicle import download as download_from

    mission_format(output, "--output")  # before any link is opened
    connect, transfer = link.connect_options(), link.transfer_options()
    with _progress("download", not link.json_output) as progress:
        report = download_from(
            connection,
            types=link.types,
            connect=connect,
            transfer=transfer,
            log=link.log,
            on_progress=progress,
        )
    save_mission(output, report.mission)
    if link.json_output:
        _emit_json(
            {
                "command": "download",
                "ok": True,
                "output": str(output),
                "connection": connection,
                **report.to_dict(),
            }
        )
        return
    home = {
        "seq0": "home from seq 0",
        "HOME_POSITION": "home from HOME_POSITION",
        "default": "the vehicle sent no home; the file has uavplan's default home",
    }[report.home_source]
    extra = ""
    if report.part("fence") is not None:
        fence = report.mission.fence
        extra += f", a fence of {len(fence.polygons) + len(fence.circles)} zones"
    if report.part("rally") is not None:
        extra += f", {len(report.mission.rally)} rally points"
    typer.echo(
        f"downloaded {len(report.mission.items)} mission items{extra} from "
        f"{_describe(report.vehicle)} to {output} ({home})"
    )


@link_options(omit=("item_timeout",))
def clear(connection: Connection, link: LinkChoices = LinkChoices()) -> None:
    """Clear the vehicle's mission (MISSION_CLEAR_ALL).

    With --types, its fence and rally points too.

    \b
    Example:
      uavplan clear --connection udpout:127.0.0.1:14550 --types mission,fence

    \b
    Exit codes:
      0  cleared
      1  the vehicle refused
      2  bad input or usage (one line names the file, field or option)
      3  the link failed (no heartbeat, no answer after all retries)
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.vehicle import clear as clear_on

    report = clear_on(
        connection,
        types=link.types,
        connect=link.connect_options(),
        transfer=link.transfer_options(),
        log=link.log,
    )
    if link.json_output:
        _emit_json({"command": "clear", "ok": True, "connection": connection, **report.to_dict()})
        return
    names = ", ".join(part.mission_type for part in report.parts)
    typer.echo(f"cleared the {names} on {_describe(report.vehicle)}")


def parse_result(text: str) -> int:
    """A MAV_MISSION_RESULT from 'NO_SPACE', 'MAV_MISSION_NO_SPACE' or '4'."""
    from uavplan.mavlink.transfer import mission_result_name

    if text.strip().isdigit():
        return int(text)
    wanted = text.strip().upper()
    if not wanted.startswith("MAV_MISSION_"):
        wanted = "MAV_MISSION_" + wanted
    for code in range(1, 64):
        if mission_result_name(code) == wanted:
            return code
    raise InputError(
        f"--reject {text!r} is not a MAV_MISSION_RESULT (e.g. NO_SPACE, DENIED, ERROR)"
    )


def parse_home(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        lat, lon, alt = (float(part) for part in parts)
    except ValueError as exc:
        raise InputError(
            f"--home: must be LAT,LON,ALT_AMSL (degrees, degrees, metres), got {text!r}"
        ) from exc
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and math.isfinite(alt)):
        raise InputError(f"--home {text!r} is not a position on Earth")
    return lat, lon, alt


def vehicle(
    listen: Annotated[
        str,
        typer.Option(
            help="Where the vehicle listens (udpin:127.0.0.1:14550) or sends (udpout:HOST:PORT)."
        ),
    ] = "udpin:127.0.0.1:14550",
    firmware: Annotated[VehicleFirmware, typer.Option(help="Which autopilot to behave as.")] = (
        VehicleFirmware.ardupilot
    ),
    system_id: Annotated[int, typer.Option(help="The vehicle's system id.")] = 1,
    home: Annotated[
        str | None, typer.Option(help="Its home as LAT,LON,ALT_AMSL (ArduPilot SITL's by default).")
    ] = None,
    max_items: Annotated[int, typer.Option(help="Refuse larger uploads with NO_SPACE.")] = 1000,
    item_timeout: Annotated[
        float | None, typer.Option(help="Re-request interval (firmware's own by default).")
    ] = None,
    loss_up: Annotated[
        float, typer.Option(help="Probability of losing a message to the vehicle.")
    ] = 0.0,
    loss_down: Annotated[
        float, typer.Option(help="Probability of losing a message from the vehicle.")
    ] = 0.0,
    duplicate: Annotated[float, typer.Option(help="Probability of duplicating a message.")] = 0.0,
    delay: Annotated[
        float, typer.Option(help="Probability of delaying (reordering) a message.")
    ] = 0.0,
    reject: Annotated[
        str | None, typer.Option(help="Refuse with this MAV_MISSION_RESULT (NO_SPACE, DENIED...).")
    ] = None,
    reject_on: Annotated[RejectPoint, typer.Option(help="Where to refuse.")] = RejectPoint.count,
    reject_seq: Annotated[int, typer.Option(help="With --reject-on item: which seq.")] = 0,
    reject_type: Annotated[
        str | None,
        typer.Option(help="Refuse only this mission type: mission, fence or rally (e.g. a fence)."),
    ] = None,
    drop_final_acks: Annotated[
        int, typer.Option(help="Leave out the final MISSION_ACK of the first N uploads.")
    ] = 0,
    silent: Annotated[
        bool, typer.Option(help="Answer no mission message (heartbeats go on).")
    ] = False,
    no_heartbeat: Annotated[bool, typer.Option(help="Send no heartbeat either.")] = False,
    restart_after: Annotated[
        int | None, typer.Option(help="Restart once after receiving this many items.")
    ] = None,
    corrupt_seq: Annotated[
        int | None, typer.Option(help="Store this seq's latitude 1e-7 degree off.")
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the fault generator.")] = 0,
    duration: Annotated[
        float | None, typer.Option(help="Stop after this many seconds (default: until Ctrl-C).")
    ] = None,
    json_output: JsonOutput = False,
    log: LogFile = None,
) -> None:
    """Run an emulated vehicle, with faults on demand.

    The vehicle side of the mission protocol, ArduPilot's or PX4's, on any connection: lost,
    duplicated or delayed messages, refusals and restarts on demand.

    \b
    Example:
      uavplan vehicle --listen udpin:127.0.0.1:14550 --loss-up 0.2 --loss-down 0.2

    \b
    Exit codes:
      0  stopped (Ctrl-C or --duration)
      2  bad input or usage (one line names the file, field or option)
      3  its connection will not open
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.mavlink.vehicle import EmulatedVehicle, Faults, Rejection, VehicleOptions
    from uavplan.mission.items import DEFAULT_HOME, Home

    rejection = None
    if reject is not None:
        rejection = Rejection(
            result=parse_result(reject),
            on=reject_on.value,
            seq=reject_seq,
            mission_type=reject_type,
        )
    elif reject_type is not None:
        raise InputError("--reject-type needs --reject RESULT")
    faults = Faults(
        loss_to_vehicle=loss_up,
        loss_to_gcs=loss_down,
        duplicate=duplicate,
        delay=delay,
        reject=rejection,
        silent=silent,
        no_heartbeat=no_heartbeat,
        restart_after_items=restart_after,
        corrupt_seq=corrupt_seq,
        drop_final_acks=drop_final_acks,
        seed=seed,
    )
    options = VehicleOptions(
        firmware=firmware.value,
        system=system_id,
        home=DEFAULT_HOME if home is None else Home.from_degrees(*parse_home(home)),
        max_items=max_items,
        item_timeout=item_timeout,
        faults=faults,
    )

    def show(event: Any) -> None:
        if not json_output:
            typer.echo(f"{event.time_s:9.3f} {event.kind}: {event.detail}")

    from uavplan.vehicle import log_trace

    with log_trace(log) as trace:
        emulated = EmulatedVehicle(listen, options, on_event=show, trace=trace)
        if not json_output:
            typer.echo(
                f"emulated {firmware.value} vehicle, system {system_id}, on {listen}"
                f"{'' if duration else '; Ctrl-C to stop'}",
                err=True,
            )
        try:
            emulated.run(duration)
        except KeyboardInterrupt:
            emulated.stop()
    if json_output:
        _emit_json(
            {
                "command": "vehicle",
                "ok": True,
                "listen": listen,
                "firmware": firmware.value,
                "events": [asdict(event) for event in emulated.events],
                "faults": emulated.counts,
                "mission_items": len(emulated.mission),
                "fence_items": len(emulated.held("fence")),
                "rally_items": len(emulated.held("rally")),
            }
        )


def register(app: typer.Typer) -> None:
    """Add ``upload``, ``download``, ``clear`` and ``vehicle`` to ``app``."""
    app.command("upload")(upload)
    app.command("download")(download)
    app.command("clear")(clear)
    app.command("vehicle")(vehicle)

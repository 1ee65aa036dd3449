"""The run API's vehicle side: upload a mission to a vehicle, download its mission, clear it.

    from uavplan.vehicle import upload, download, clear

    report = upload(run.mission, "udpout:127.0.0.1:14550")        # -> UploadReport
    upload(run, "udpout:127.0.0.1:14550")                          # a MissionRun: its mission
    upload("demo.plan", "udpout:127.0.0.1:14550")                  # a file, by its extension
    print(report.wire_items, report.verify.compared)
    held = download("udpout:127.0.0.1:14550", types=("mission", "fence")).mission
    clear("udpout:127.0.0.1:14550")                                 # -> ClearReport

The CLI's ``upload``, ``download``, ``clear`` and ``plan --upload`` call these and print. Each
returns the frozen report of :mod:`uavplan.mavlink.reports` (``to_dict()`` is what the
command's ``--json`` prints) and raises uavplan errors: LinkError (exit 3) when the link fails,
VehicleRefusedError (exit 1) on a refusal or a read-back that differs, InputError (exit 2) on
bad options, UnsafeMissionError (exit 1, nothing sent) for a mission the run API judged
must not be flown (``mission.safety``, e.g. ``--strict`` limits or an unsafe corridor) unless
``allow_unsafe=True`` says in so many words to fly it anyway. An upload of several types that
fails after some went in raises UploadIncompleteError (:mod:`uavplan.mavlink.transfer`, the
failure's exit code) whose ``report.holdings`` say what the vehicle holds of each type; the
same upload again resumes (a type the vehicle holds already is read back, not uploaded).
Nothing here prints. (The emulated vehicle the tests fly against is :mod:`uavplan.emulator`.)
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import IO, TYPE_CHECKING

from uavplan.errors import InputError

if TYPE_CHECKING:
    from uavplan.mavlink.link import Session
    from uavplan.mavlink.options import ConnectOptions, TransferOptions
    from uavplan.mavlink.reports import ClearReport, DownloadReport, UploadReport
    from uavplan.mission.items import Mission
    from uavplan.run import MissionRun

# pymavlink is imported only when one of these runs (by uavplan.mavlink.transfer).

Progress = Callable[[int, int], None]
LogPath = str | os.PathLike[str] | None


@contextmanager
def log_trace(log: LogPath) -> Iterator[Callable[[str], None] | None]:
    """A trace that writes every MAVLink message exchanged to ``log``, one a line; or None."""
    if log is None:
        yield None
        return
    try:
        stream: IO[str] = open(log, "w", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--log {log}: {exc.strerror or exc}") from exc
    with stream:
        yield lambda line: stream.write(line + "\n")


def upload(
    mission: Mission | MissionRun | str | os.PathLike[str],
    connection: str | Session,
    *,
    types: str | Sequence[str] | None = None,
    verify: bool = True,
    connect: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    log: LogPath = None,
    on_progress: Progress | None = None,
    allow_unsafe: bool = False,
) -> UploadReport:
    """Upload ``mission``'s ``types`` ("mission,fence" or a sequence; default: what it holds)
    to the vehicle on ``connection`` and, unless ``verify`` is off, read each back and compare.
    ``mission`` may be a MissionRun (its mission) or a mission file (.plan, .waypoints or
    .json, read by its extension). A mission whose ``safety`` refuses it is not sent
    (UnsafeMissionError, before any link is opened) unless ``allow_unsafe``."""
    from uavplan.mavlink.transfer import parse_types, types_held, upload_mission
    from uavplan.mission.items import Mission
    from uavplan.run import MissionRun, refuse_unsafe

    if isinstance(mission, MissionRun):
        if mission.mission is None:
            from uavplan.errors import NoPathError

            raise NoPathError("upload: the run found no path: there is no mission to upload")
        mission = mission.mission
    elif not isinstance(mission, Mission):
        from uavplan.mission.files import read_mission

        mission = read_mission(mission)
    refuse_unsafe(mission, "upload: nothing was sent", allow_unsafe)
    chosen = types_held(mission) if types is None else parse_types(types)
    with log_trace(log) as trace:
        return upload_mission(
            mission,
            connection,
            types=chosen,
            connect_options=connect,
            transfer=transfer,
            verify=verify,
            on_progress=on_progress,
            trace=trace,
        )


def download(
    connection: str | Session,
    *,
    types: str | Sequence[str] | None = None,
    connect: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    log: LogPath = None,
    on_progress: Progress | None = None,
) -> DownloadReport:
    """Download the vehicle's ``types`` (default: the mission) as ``report.mission``."""
    from uavplan.mavlink.transfer import download_mission, parse_types

    with log_trace(log) as trace:
        return download_mission(
            connection,
            types=("mission",) if types is None else parse_types(types),
            connect_options=connect,
            transfer=transfer,
            on_progress=on_progress,
            trace=trace,
        )


def clear(
    connection: str | Session,
    *,
    types: str | Sequence[str] | None = None,
    connect: ConnectOptions | None = None,
    transfer: TransferOptions | None = None,
    log: LogPath = None,
) -> ClearReport:
    """Clear the vehicle's ``types`` (default: the mission) with MISSION_CLEAR_ALL."""
    from uavplan.mavlink.transfer import clear_mission, parse_types

    with log_trace(log) as trace:
        return clear_mission(
            connection,
            types=("mission",) if types is None else parse_types(types),
            connect_options=connect,
            transfer=transfer,
            trace=trace,
        )

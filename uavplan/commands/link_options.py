"""The connection options of the MAVLink commands, declared once.

``upload``, ``download`` and ``clear`` (and ``plan --upload``) talk to a vehicle the same way.
Their options are the fields of one frozen dataclass, :class:`LinkChoices`, each annotated with
its typer option; :func:`link_options` expands them into a command's signature in place of its
``link: LinkChoices`` parameter and hands the command one ``LinkChoices``. Typer has no option
groups of its own, so the expansion is a signature rewrite (the same one typer reads). The
defaults are :mod:`uavplan.mavlink.options`' (defined there once); that module is light, so
``uavplan --help`` still imports no pymavlink.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import typing
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Annotated, Any

import typer

from uavplan.mavlink.options import ConnectOptions, TransferOptions


class FirmwareChoice(str, Enum):
    auto = "auto"
    ardupilot = "ardupilot"
    px4 = "px4"


Connection = Annotated[
    str,
    typer.Option(
        "--connection",
        "-c",
        help="pymavlink connection: udpin:0.0.0.0:14550, udpout:127.0.0.1:14550, "
        "tcp:127.0.0.1:5760 or a serial device (with --baud).",
    ),
]
JsonOutput = Annotated[bool, typer.Option("--json", help="Print one JSON object; no progress.")]
LogFile = Annotated[
    Path | None, typer.Option("--log", help="Write every MAVLink message exchanged to this file.")
]


@dataclass(frozen=True)
class LinkChoices:
    """The connection, transfer and output options of a MAVLink command, as given."""

    firmware: Annotated[
        FirmwareChoice,
        typer.Option(
            "--firmware",
            "--autopilot",
            help="Firmware policy; auto follows the heartbeat (ArduPilot keeps home at seq 0).",
        ),
    ] = FirmwareChoice.auto
    target_system: Annotated[
        int | None, typer.Option(help="The vehicle's system id, to choose among several.")
    ] = ConnectOptions.target_system
    target_component: Annotated[int | None, typer.Option(help="The vehicle's component id.")] = (
        ConnectOptions.target_component
    )
    baud: Annotated[int, typer.Option(help="Baud rate for a serial device.")] = ConnectOptions.baud
    heartbeat_timeout: Annotated[
        float, typer.Option(help="Seconds to wait for the vehicle's heartbeat.")
    ] = ConnectOptions.heartbeat_timeout
    timeout: Annotated[
        float,
        typer.Option(
            help="Seconds before resending MISSION_COUNT, REQUEST_LIST, CLEAR_ALL or an item."
        ),
    ] = TransferOptions.timeout
    item_timeout: Annotated[
        float, typer.Option(help="Seconds before re-requesting an item while downloading.")
    ] = TransferOptions.item_timeout
    retries: Annotated[int, typer.Option(help="Resends of one message before giving up.")] = (
        TransferOptions.retries
    )
    source_system: Annotated[int, typer.Option(help="Our own (ground station) system id.")] = (
        ConnectOptions.source_system
    )
    types: Annotated[
        str | None,
        typer.Option(
            "--types",
            help="Mission types, comma-separated: mission,fence,rally "
            "(upload: what the file holds; download and clear: mission).",
        ),
    ] = None
    json_output: JsonOutput = False
    log: LogFile = None

    def connect_options(self) -> ConnectOptions:
        return ConnectOptions(
            baud=self.baud,
            heartbeat_timeout=self.heartbeat_timeout,
            target_system=self.target_system,
            target_component=self.target_component,
            firmware=None if self.firmware is FirmwareChoice.auto else self.firmware.value,
            source_system=self.source_system,
        )

    def transfer_options(self) -> TransferOptions:
        return TransferOptions(
            timeout=self.timeout, item_timeout=self.item_timeout, retries=self.retries
        )


def link_options(
    *, omit: tuple[str, ...] = ()
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Give a command the options of :class:`LinkChoices` (less ``omit``, which keep their
    defaults) in place of its ``link`` parameter, in the dataclass's order."""
    fields = [f for f in dataclasses.fields(LinkChoices) if f.name not in omit]
    unknown = set(omit) - {f.name for f in dataclasses.fields(LinkChoices)}
    if unknown:
        raise ValueError(f"link_options: no such option(s): {sorted(unknown)}")
    hints = typing.get_type_hints(LinkChoices, include_extras=True)

    def expand(command: Callable[..., Any]) -> Callable[..., Any]:
        signature = inspect.signature(command, eval_str=True)
        names = list(signature.parameters)
        if "link" not in names:
            raise TypeError(f"{command.__name__}: link_options needs a `link` parameter")
        at = names.index("link")
        expanded = [
            inspect.Parameter(
                f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default, annotation=hints[f.name]
            )
            for f in fields
        ]
        kept = list(signature.parameters.values())
        # Keyword-only, so they may follow parameters without defaults; typer reads the order.
        parameters = (
            [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in kept[:at]]
            + expanded
            + [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in kept[at + 1 :]]
        )

        @functools.wraps(command)
        def run(**kwargs: Any) -> Any:
            link = LinkChoices(**{f.name: kwargs.pop(f.name) for f in fields})
            return command(link=link, **kwargs)

        run.__signature__ = signature.replace(parameters=parameters)  # type: ignore[attr-defined]
        run.__annotations__ = {p.name: p.annotation for p in parameters}
        return run

    return expand

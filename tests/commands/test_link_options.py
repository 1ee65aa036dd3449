"""The MAVLink commands' connection options: declared once (LinkChoices), expanded by typer."""

from __future__ import annotations

import dataclasses

import typer
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.commands.link_options import FirmwareChoice, LinkChoices, link_options
from uavplan.mavlink.options import ConnectOptions, TransferOptions


def _probe(omit: tuple[str, ...] = ()) -> tuple[typer.Typer, list[LinkChoices]]:
    seen: list[LinkChoices] = []

    @link_options(omit=omit)
    def probe(name: str = typer.Argument(...), link: LinkChoices = LinkChoices()) -> None:
        seen.append(link)

    probe_app = typer.Typer()
    probe_app.command()(probe)
    probe_app.command("other")(lambda: None)  # two commands: `probe` is a subcommand
    return probe_app, seen


def test_options_reach_the_command_as_one_typed_value():
    probe_app, seen = _probe()
    args = [
        "probe",
        "x",
        "--firmware",
        "px4",
        "--baud",
        "115200",
        "--timeout",
        "0.5",
        "--item-timeout",
        "0.05",
        "--retries",
        "2",
        "--target-system",
        "3",
        "--json",
        "--types",
        "mission,fence",
        "--source-system",
        "200",
    ]
    done = CliRunner().invoke(probe_app, args)
    assert done.exit_code == 0, done.output
    [link] = seen
    assert link == dataclasses.replace(
        LinkChoices(),
        firmware=FirmwareChoice.px4,
        baud=115200,
        timeout=0.5,
        item_timeout=0.05,
        retries=2,
        target_system=3,
        json_output=True,
        types="mission,fence",
        source_system=200,
    )
    assert link.connect_options() == ConnectOptions(
        baud=115200, target_system=3, firmware="px4", source_system=200
    )
    assert link.transfer_options() == TransferOptions(timeout=0.5, item_timeout=0.05, retries=2)


def test_defaults_are_the_link_and_transfer_defaults():
    probe_app, seen = _probe()
    assert CliRunner().invoke(probe_app, ["probe", "x"]).exit_code == 0
    assert seen[0].connect_options() == ConnectOptions()  # firmware auto: the heartbeat decides
    assert seen[0].transfer_options() == TransferOptions()


def test_an_omitted_option_is_not_offered_and_keeps_its_default():
    probe_app, seen = _probe(omit=("item_timeout",))
    done = CliRunner().invoke(probe_app, ["probe", "x", "--item-timeout", "1"])
    assert done.exit_code == 2 and not seen
    assert CliRunner().invoke(probe_app, ["probe", "x"]).exit_code == 0
    assert seen[0].item_timeout == TransferOptions.item_timeout


def test_every_mavlink_command_offers_the_same_options():
    def options(command: str) -> set[str]:
        text = CliRunner().invoke(app, [command, "--help"], terminal_width=200).output
        return {word.rstrip(",") for word in text.split() if word.startswith("--")}

    shared = {
        "--firmware",
        "--target-system",
        "--target-component",
        "--baud",
        "--heartbeat-timeout",
        "--timeout",
        "--retries",
        "--source-system",
        "--types",
        "--json",
        "--log",
        "--connection",
    }
    assert shared <= options("upload") and "--item-timeout" in options("upload")
    assert shared <= options("download") and "--item-timeout" in options("download")
    assert shared <= options("clear") and "--item-timeout" not in options("clear")

"""Every command's --help has a one-line summary, an example that parses, and its exit codes,
and those codes are the ones the manual's exit-code table gives the command."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from uavplan.cli import app

ROOT = Path(__file__).resolve().parent.parent
CODE_LINE = re.compile(r"^\s+(\d)\s{2}\S")


def is_group(command) -> bool:
    return hasattr(command, "commands")  # typer's vendored click: duck-typed, not isinstance


def commands() -> list[tuple[str, ...]]:
    """The path of every command and group, the top level first: (), ("plan",), ..."""
    found: list[tuple[str, ...]] = []

    def walk(command, path: tuple[str, ...]) -> None:
        found.append(path)
        if is_group(command):
            for name, sub in command.commands.items():
                walk(sub, (*path, name))

    walk(typer.main.get_command(app), ())
    return found


def help_text(path: tuple[str, ...]) -> str:
    result = CliRunner().invoke(app, [*path, "--help"])
    assert result.exit_code == 0, result.output
    return result.stdout


def section(text: str, title: str) -> list[str]:
    """The indented lines under ``title:`` in a help text."""
    lines = text.splitlines()
    start = lines.index(f"  {title}:") + 1
    block = []
    for line in lines[start:]:
        if not line.startswith("    "):
            break
        block.append(line)
    return block


def manual_exit_codes() -> dict[str, set[int]]:
    """docs/exit-codes.md's per-command table: the codes whose cell is not empty, plus 4."""
    table: dict[str, set[int]] = {}
    header: list[str] = []
    for line in (ROOT / "docs" / "exit-codes.md").read_text(encoding="utf-8").splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if cells[0] == "command":
            header = cells
        elif header and len(cells) == len(header) and cells[0].startswith("`"):
            codes = {int(code) for code, cell in zip(header[1:], cells[1:]) if cell}
            table[cells[0].strip("`")] = codes | {4}
        elif header and not line.startswith("|"):
            header = []
    return table


@pytest.mark.parametrize("path", commands(), ids=lambda path: " ".join(path) or "uavplan")
def test_help_has_summary_example_and_exit_codes(path):
    text = help_text(path)
    summary = text.split("\n\n")[1].strip()
    assert "\n" not in summary and len(summary) <= 70 and summary.endswith("."), summary
    examples = section(text, "Example")
    assert examples, "no example"
    for example in examples:
        words = shlex.split(example)
        assert words[0] == "uavplan", example
        command = typer.main.get_command(app)
        rest = words[1:]
        while is_group(command) and rest and rest[0] in command.commands:
            command, rest = command.commands[rest[0]], rest[1:]
        if rest == ["--help"] or rest[:1] == ["COMMAND"]:
            continue
        assert tuple(words[1 : len(words) - len(rest)])[: len(path)] == path, example
        command.make_context(command.name, list(rest))  # parses: options exist, values convert
    codes = [int(m.group(1)) for line in section(text, "Exit codes") if (m := CODE_LINE.match(line))]
    assert codes == sorted(set(codes)) and {0, 2, 4} <= set(codes) <= {0, 1, 2, 3, 4}, codes


def test_exit_codes_in_help_match_the_manual():
    table = manual_exit_codes()
    leaves = [path for path in commands() if path and path[0] != "world" or len(path) == 2]
    assert {" ".join(path) for path in leaves} == set(table), "docs/exit-codes.md's rows"
    for path in leaves:
        lines = section(help_text(path), "Exit codes")
        codes = {int(m.group(1)) for line in lines if (m := CODE_LINE.match(line))}
        assert codes == table[" ".join(path)], (path, codes)


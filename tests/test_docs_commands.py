"""Every command the README and the manual show runs, so the docs cannot drift from the tool.

The convention (docs/contributing.md): a fenced block opened with ```console is run; each line
starting ``$ `` is one ``uavplan`` command (a trailing ``\\`` continues it), the other lines are
its output and are not compared. A command is expected to exit 0, or N when the line ends in
``# exit N``. Each page runs in its own temporary directory holding copies of ``envs/`` and
``missions/``, top to bottom. ``$ uavplan vehicle ...`` starts the emulated vehicle in its own
process, kept until the page ends (or another vehicle takes its port); every MAVLink port a page
names is mapped to a free port of 127.0.0.1, so pages never meet each other or a real vehicle.
Blocks of other languages (```sh, ```text, ```yaml) are shown, never run.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

from uavplan.cli import app

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
FENCE = re.compile(r"^(\s*)(`{3,})(.*)$")
EXIT = re.compile(r"\s+#\s*exit\s+(\d+)\s*$")
PORT = re.compile(r"\b((?:udpin|udpout|tcp):[\w.]+):(\d+)\b")
VEHICLE_START_S = 20.0


@dataclass(frozen=True)
class Command:
    """One ``$ `` line of a console block: where it is, its words and the exit code expected."""

    page: Path
    line: int
    words: tuple[str, ...]
    exit_code: int

    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}: $ {shlex.join(self.words)}"


def console_commands(page: Path) -> list[Command]:
    """The ``$ `` commands of every ```console block of ``page``, in order."""
    commands: list[Command] = []
    fence: str | None = None
    running = False
    pending: tuple[int, str] | None = None
    for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), start=1):
        match = FENCE.match(line)
        if fence is None:
            if match:
                fence, running = match.group(2), match.group(3).strip() == "console"
            continue
        if match and match.group(2).startswith(fence) and not match.group(3).strip():
            fence = None
            continue
        if not running:
            continue
        text = line.strip()
        if pending is not None:
            start, words = pending
            text = f"{words} {text}"
        elif text.startswith("$ "):
            start, text = number, text[2:]
        else:
            continue
        if text.endswith("\\"):
            pending = (start, text[:-1].rstrip())
            continue
        pending = None
        commands.append(_command(page, start, text))
    return commands


def _command(page: Path, line: int, text: str) -> Command:
    expected = EXIT.search(text)
    words = tuple(shlex.split(text, comments=True))
    return Command(page, line, words, int(expected.group(1)) if expected else 0)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


class Vehicles:
    """The emulated vehicles a page started, one process per port."""

    def __init__(self) -> None:
        self.processes: dict[str, subprocess.Popen[str]] = {}
        self.logs: list[Path] = []

    def start(self, command: Command, words: list[str]) -> None:
        port = next((m.group(2) for w in words for m in PORT.finditer(w)), "")
        self.stop(port)
        environment = {**os.environ, "PYTHONUNBUFFERED": "1"}
        environment["PYTHONPATH"] = os.pathsep.join(
            [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]
        )
        # stderr to a file, not a pipe: a vehicle that writes much can never block on it.
        log = Path(f"vehicle-{port}-{len(self.logs)}.log")
        self.logs.append(log)
        with log.open("w") as stderr:
            process = subprocess.Popen(
                [sys.executable, "-m", "uavplan", *words[1:]],
                stdout=subprocess.DEVNULL,
                stderr=stderr,
                text=True,
                env=environment,
            )
        self.processes[port] = process
        # The vehicle names its connection on stderr once its socket is open.
        deadline = time.monotonic() + VEHICLE_START_S
        while "emulated" not in log.read_text() and process.poll() is None:
            assert time.monotonic() < deadline, f"{command.where()}: the vehicle did not start"
            time.sleep(0.05)
        assert process.poll() is None, f"{command.where()}: the vehicle stopped: {log.read_text()}"

    def stop(self, port: str) -> None:
        process = self.processes.pop(port, None)
        if process is None:
            return
        process.send_signal(signal.SIGINT)  # the command's own Ctrl-C: it stops cleanly
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()

    def stop_all(self) -> None:
        for port in list(self.processes):
            self.stop(port)


def _on_free_ports(words: tuple[str, ...], ports: dict[str, int]) -> list[str]:
    def swap(match: re.Match[str]) -> str:
        port = ports.setdefault(match.group(2), free_udp_port())
        return f"{match.group(1)}:{port}"

    return [PORT.sub(swap, word) for word in words]


def test_pages_are_found_and_the_tour_has_commands():
    tour = console_commands(ROOT / "README.md")
    names = {command.words[1] for command in tour}
    assert {"plan", "plot", "export", "vehicle", "upload", "bench"} <= names


def test_console_blocks_are_parsed_as_the_convention_says(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "```console\n$ uavplan plan envs/A.yaml \\\n    --seed 3  # a comment\nplanned\n"
        "$ uavplan upload m.plan -c udpout:127.0.0.1:14550  # exit 1\n```\n"
        "```sh\n$ uavplan not run\n```\n````markdown\n```console\n$ uavplan inner\n```\n````\n",
        encoding="utf-8",
    )
    commands = console_commands(page)
    assert [c.words for c in commands] == [
        ("uavplan", "plan", "envs/A.yaml", "--seed", "3"),
        ("uavplan", "upload", "m.plan", "-c", "udpout:127.0.0.1:14550"),
    ]
    assert [(c.line, c.exit_code) for c in commands] == [(2, 0), (5, 1)]
    mapped = _on_free_ports(commands[1].words, ports := {})
    assert mapped[-1] == f"udpout:127.0.0.1:{ports['14550']}" and ports["14550"] != 14550


@pytest.mark.parametrize("page", PAGES, ids=lambda page: str(page.relative_to(ROOT)))
def test_every_console_command_runs(page, tmp_path, monkeypatch):
    commands = console_commands(page)
    if not commands:
        pytest.skip("no console block")
    for folder in ("envs", "missions"):
        shutil.copytree(ROOT / folder, tmp_path / folder)
    monkeypatch.chdir(tmp_path)
    vehicles, ports = Vehicles(), {}
    try:
        for command in commands:
            assert command.words[0] == "uavplan", f"{command.where()}: not a uavplan command"
            words = _on_free_ports(command.words, ports)
            if words[1] == "vehicle":
                vehicles.start(command, words)
                continue
            started = time.perf_counter()
            result = CliRunner().invoke(app, words[1:])
            output = f"{result.stdout}{result.stderr}"[-2000:]
            assert result.exit_code == command.exit_code, (
                f"{command.where()}: exit {result.exit_code}, the page says "
                f"{command.exit_code} ({time.perf_counter() - started:.1f} s)\n{output}"
            )
    finally:
        vehicles.stop_all()

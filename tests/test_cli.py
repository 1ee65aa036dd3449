"""The CLI's error funnel: an unexpected exception is reported as a bug in one line, exit 4."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from support import ROOT
from typer.testing import CliRunner

from uavplan import postprocess as postprocess_package  # plan imports it when it runs
from uavplan.cli import app
from uavplan.errors import EXIT_BAD_INPUT, EXIT_BUG, EXIT_OK

runner = CliRunner()
WORLD_A = str(ROOT / "envs" / "A.yaml")


def broken_postprocess(*args, **kwargs):
    raise ZeroDivisionError("a planted fault")


def test_an_unexpected_exception_is_one_line_and_a_traceback_file(monkeypatch, tmp_path):
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # where the traceback file goes
    monkeypatch.setattr("tempfile.tempdir", None)
    monkeypatch.setattr(postprocess_package, "postprocess", broken_postprocess)
    result = runner.invoke(app, ["plan", WORLD_A, "--iterations", "50"])
    assert result.exit_code == EXIT_BUG
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    line = lines[0]
    assert "a bug in uavplan" in line and "`plan`" in line and "ZeroDivisionError" in line
    report = Path(re.search(r"the traceback is in (\S+)", line).group(1))
    assert report.parent == tmp_path
    text = report.read_text(encoding="utf-8")
    assert "Traceback (most recent call last)" in text and "a planted fault" in text


def test_debug_prints_the_traceback(monkeypatch):
    monkeypatch.setattr(postprocess_package, "postprocess", broken_postprocess)
    result = runner.invoke(app, ["--debug", "plan", WORLD_A, "--iterations", "50"])
    assert result.exit_code == EXIT_BUG
    assert "Traceback (most recent call last)" in result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith("uavplan: a bug in uavplan")


def test_bad_input_keeps_exit_2_and_its_line(tmp_path):
    world = tmp_path / "w.yaml"
    world.write_text("bounds: [1, 2]\n", encoding="utf-8")
    result = runner.invoke(app, ["plan", str(world)])
    assert result.exit_code == EXIT_BAD_INPUT
    assert len(result.stderr.strip().splitlines()) == 1 and "bug" not in result.stderr


def test_a_bad_option_value_is_typers_usage_error():
    result = runner.invoke(app, ["plan", WORLD_A, "--iterations", "x"])
    assert result.exit_code == EXIT_BAD_INPUT
    assert "Invalid value for '--iterations'" in result.stderr
    assert "Traceback" not in result.stderr and "bug" not in result.stderr


def test_exit_statuses_are_the_manuals_table():
    from uavplan.errors import ExitStatus

    table = (ROOT / "docs" / "exit-codes.md").read_text(encoding="utf-8")
    for status in ExitStatus:
        assert f"\n| {int(status)} | " in table, status


@pytest.mark.parametrize("command", [["planners"], ["plan", WORLD_A, "--first-solution"]])
def test_a_reader_that_closes_the_output_does_not_stop_the_command(command):
    # The read end is closed before the command writes: its first write finds no reader.
    process = subprocess.Popen(
        [sys.executable, "-m", "uavplan", *command],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=ROOT,
    )
    process.stdout.close()
    stderr = process.stderr.read().decode()
    # It finishes its work and returns its own code, without a word about the pipe.
    assert process.wait(timeout=60) == EXIT_OK
    assert stderr == ""

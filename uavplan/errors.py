"""The error vocabulary of uavplan and the exit status each one maps to.

Every module raises one of these; only the CLI turns them into a message line and an exit
status, one of ``ExitStatus`` (the table in docs/exit-codes.md).
"""

from __future__ import annotations

from enum import IntEnum


class ExitStatus(IntEnum):
    """The exit codes of every command (docs/exit-codes.md)."""

    OK = 0  # done
    FAILED = 1  # no path found, a --strict violation, or the vehicle refused
    BAD_INPUT = 2  # bad input or usage: a file, a field or an option is wrong
    LINK = 3  # the link failed: no heartbeat, no answer after all retries, a port
    BUG = 4  # an unexpected exception: a bug in uavplan, reported as one


# The names the modules and tests use; each is the ExitStatus member.
EXIT_OK = ExitStatus.OK
EXIT_FAILED = ExitStatus.FAILED
EXIT_BAD_INPUT = ExitStatus.BAD_INPUT
EXIT_LINK = ExitStatus.LINK
EXIT_BUG = ExitStatus.BUG


class UavplanError(Exception):
    """Base class: a one-line, user-facing message and an exit code."""

    exit_code = EXIT_FAILED


class InputError(UavplanError):
    """Bad input: a file, a field or an option is wrong. The message names which."""

    exit_code = EXIT_BAD_INPUT


class NoPathError(UavplanError):
    """The planner found no path within its budget."""

    exit_code = EXIT_FAILED


class UnsafeMissionError(UavplanError):
    """A mission the run API judged not to be flown (its ``safety`` reasons) was to be
    uploaded or written; nothing was."""

    exit_code = EXIT_FAILED


class VehicleRefusedError(UavplanError):
    """The vehicle answered, but refused (a MISSION_ACK other than accepted) or holds other items."""

    exit_code = EXIT_FAILED


class LinkError(UavplanError):
    """The link failed: no heartbeat, a timeout after all retries, a port that will not open."""

    exit_code = EXIT_LINK

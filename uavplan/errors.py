"""The error vocabulary of uavplan and the exit code each one maps to.

Every module raises one of these; only the CLI turns them into a message line and an exit code
(0 done, 1 no path or the vehicle refused, 2 bad input or usage, 3 link failure; 4 is left for
an unexpected exception, a bug in uavplan, which the CLI reports as one).
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_LINK = 3
EXIT_BUG = 4


class UavplanError(Exception):
    """Base class: a one-line, user-facing message and an exit code."""

    exit_code = EXIT_FAILED


class InputError(UavplanError):
    """Bad input: a file, a field or an option is wrong. The message names which."""

    exit_code = EXIT_BAD_INPUT


class NoPathError(UavplanError):
    """The planner found no path within its budget."""

    exit_code = EXIT_FAILED


class VehicleRefusedError(UavplanError):
    """The vehicle answered, but refused (a MISSION_ACK other than accepted) or holds other items."""

    exit_code = EXIT_FAILED


class LinkError(UavplanError):
    """The link failed: no heartbeat, a timeout after all retries, a port that will not open."""

    exit_code = EXIT_LINK

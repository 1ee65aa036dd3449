"""The uavplan command line: assembles the commands and funnels every error to one line.

Exit codes: 0 done, 1 no path found or the vehicle refused, 2 bad input or usage,
3 link failure, 4 a bug in uavplan (an unexpected exception: one line, and the traceback in a
file, or on stderr with ``--debug``).
"""

from __future__ import annotations

import functools
import os
import sys
import time

import typer
from typer._click.globals import get_current_context  # typer vendors click (pyproject: >= 0.27.2)

from uavplan.errors import EXIT_BUG, UavplanError

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: rendering it with rich costs ~0.1 s of imports
    help=(
        "Plan collision-free UAV paths (the fused RRT* family) and fly them.\n\n"
        "\b\nExample:\n  uavplan plan envs/A.yaml --output A.plan\n"
        "  uavplan COMMAND --help\n\n"
        "\b\nExit codes:\n  0  done\n  1  no path found, or the vehicle refused\n"
        "  2  bad input or usage\n  3  the link failed\n  4  a bug in uavplan"
    ),
)


DEBUG_KEY = "uavplan.debug"


@app.callback()
def _options(
    context: typer.Context,
    debug: bool = typer.Option(
        False, "--debug", help="On an internal error, print the full traceback to stderr."
    ),
) -> None:
    context.meta[DEBUG_KEY] = debug


def _funnel(callback):
    """Turn a UavplanError into its one line on stderr and its exit code, no traceback; any
    other exception is a bug in uavplan: one line too, the traceback in a file (exit 4)."""

    @functools.wraps(callback)
    def run(*args, **kwargs):
        try:
            return callback(*args, **kwargs)
        except UavplanError as error:
            typer.echo(f"uavplan: {error}", err=True)
            raise typer.Exit(error.exit_code) from None
        except KeyboardInterrupt:
            typer.echo("uavplan: interrupted", err=True)
            raise typer.Exit(130) from None
        except (typer.Exit, typer.Abort, typer.TyperException):
            raise  # Typer's own usage errors and exits
        except Exception as error:  # noqa: BLE001 - the last line of defence
            typer.echo(_report_bug(callback.__name__, error), err=True)
            raise typer.Exit(EXIT_BUG) from None

    return run


def _report_bug(command: str, error: Exception) -> str:
    """The one line for an unexpected exception; its traceback goes to stderr (--debug) or to
    a file in the temporary directory, which the line names."""
    import tempfile  # here, not at the top: `uavplan --help` should not pay for them
    import traceback

    text = "".join(traceback.format_exception(type(error), error, error.__traceback__))
    frame = traceback.extract_tb(error.__traceback__)[-1]
    where = f"{os.path.basename(frame.filename)}:{frame.lineno}"
    name = command.removesuffix("_command").replace("_", " ")
    line = f"uavplan: a bug in uavplan: `{name}` failed with {type(error).__name__}: {error} (at {where})"
    context = get_current_context(silent=True)
    if context is not None and context.find_root().meta.get(DEBUG_KEY):
        return f"{text.rstrip()}\n{line}"
    try:
        handle, report = tempfile.mkstemp(
            prefix=f"uavplan-bug-{time.strftime('%Y%m%dT%H%M%S')}-", suffix=".txt"
        )
        with os.fdopen(handle, "w", encoding="utf-8") as file:
            file.write(f"uavplan {' '.join(sys.argv[1:])}\n\n{text}")
    except OSError:
        return f"{line}; run it again with --debug for the traceback"
    return f"{line}; the traceback is in {report} (or run with --debug to print it)"


def _register_commands() -> None:
    from uavplan.commands import bench, mavlink_commands, plot, world
    from uavplan.commands import plan as plan_commands

    plan_commands.register(app)
    bench.register(app)
    plot.register(app)
    mavlink_commands.register(app)
    world.register(app)
    groups = [group.typer_instance for group in app.registered_groups]
    for info in [c for t in (app, *groups) for c in t.registered_commands]:
        info.callback = _funnel(info.callback)


_register_commands()


class _ReaderMayLeave:
    """stdout for a reader that may close it early (``uavplan planners | head -1``): once a
    write or flush finds the pipe closed, the rest of the output goes to the null device and
    the command carries on, so it still finishes its work (an upload) and returns its own
    exit code. Python ignores SIGPIPE, so without this the first write after ``head`` leaves
    would abort the command halfway with a BrokenPipeError."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._drop()
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._drop()

    def _drop(self) -> None:
        # The descriptor too: the interpreter's last flush at exit must not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, self._stream.fileno())
        os.close(devnull)
        self._stream = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115 - lives to exit

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def main() -> None:
    sys.stdout = _ReaderMayLeave(sys.stdout)
    app(prog_name="uavplan")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

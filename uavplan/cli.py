"""The uavplan command line: assembles the commands and funnels every error to one line.

Exit codes: 0 done, 1 no path found or the vehicle refused, 2 bad input or usage,
3 link failure.
"""

from __future__ import annotations

import functools
import sys

import typer

from uavplan.errors import UavplanError

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: rendering it with rich costs ~0.1 s of imports
    help="Plan collision-free UAV paths with the fused RRT* family and fly them as missions.",
)


def _funnel(callback):
    """Turn a UavplanError into its one line on stderr and its exit code, no traceback."""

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

    return run


def _register_commands() -> None:
    from uavplan.commands import bench, mavlink_commands, plot
    from uavplan.commands import plan as plan_commands

    plan_commands.register(app)
    bench.register(app)
    plot.register(app)
    mavlink_commands.register(app)
    for info in app.registered_commands:
        info.callback = _funnel(info.callback)


_register_commands()


def main() -> None:
    app(prog_name="uavplan")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

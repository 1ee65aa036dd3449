"""Helpers of the benchmark and plot tests (imported as ``from bench_helpers import ...``)."""

from __future__ import annotations

import functools

import typer

from uavplan.errors import UavplanError


def make_app(*modules) -> typer.Typer:
    """A fresh app with the commands of ``modules``, behind the same error funnel as the CLI."""
    app = typer.Typer(add_completion=False, pretty_exceptions_enable=False)

    @app.callback()
    def main() -> None:
        """A group, as in uavplan.cli, so even one command is invoked by its name."""

    for module in modules:
        module.register(app)

    def funnel(callback):
        @functools.wraps(callback)
        def run(*args, **kwargs):
            try:
                return callback(*args, **kwargs)
            except UavplanError as error:
                typer.echo(f"uavplan: {error}", err=True)
                raise typer.Exit(error.exit_code) from None

        return run

    for info in app.registered_commands:
        info.callback = funnel(info.callback)
    return app

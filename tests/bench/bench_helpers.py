"""Helpers of the benchmark and plot tests (imported as ``from bench_helpers import ...``)."""

from __future__ import annotations

import typer


def make_app(*modules) -> typer.Typer:
    """The uavplan app itself (every command, behind its error funnel); ``modules`` are
    the command modules a test relies on, kept for readability."""
    from uavplan.cli import app

    return app

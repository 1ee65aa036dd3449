"""`uavplan plot`: draw a world and, optionally, a plan result into a figure."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    app.command("plot")(plot_command)


def plot_command(
    world_file: Annotated[Path, typer.Argument(metavar="WORLD.yaml", help="World file (YAML).")],
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Figure file: .png, .pdf or .svg.")
    ],
    result_file: Annotated[
        Path | None,
        typer.Option("--result", help="Plan result JSON (uavplan plan --output RESULT.json)."),
    ] = None,
    view: Annotated[
        str,
        typer.Option(
            "--view",
            help="3d, top, front, all (those three side by side), or profile (the terrain "
            "profile along the flown path).",
        ),
    ] = "all",
    trees: Annotated[
        bool, typer.Option("--trees/--no-trees", help="Draw the trees' branches.")
    ] = True,
    domains: Annotated[
        bool,
        typer.Option("--domains/--no-domains", help="Draw the sampling cylinders and ellipsoids."),
    ] = True,
) -> None:
    """Draw a world and a plan result's trees, domains and paths.

    WORLD's obstacles, start and goal, and a --result's trees, sampling domains, paths and
    waypoints, in 3-D, from the top and from the front.

    \b
    Example:
      uavplan plot envs/A.yaml --result result.json --output A.png

    \b
    Exit codes:
      0  drawn
      2  bad input (not a plan result, unknown format) or usage
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan import plot
    from uavplan.world import load_world

    plot.check_view(view)
    plot.check_figure_path(output)
    world = load_world(world_file)
    result = plot.read_result(result_file) if result_file is not None else None
    if result is not None:
        mismatch = plot.other_world(world, world_file, result, result_file)
        if mismatch is not None:
            typer.echo(f"uavplan: note: {mismatch}", err=True)
    plot.plot_result(world, result, output, view=view, trees=trees, domains=domains)
    typer.echo(f"wrote {output}")

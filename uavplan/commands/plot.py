"""`uavplan plot`: draw a world and, optionally, a plan result into a figure."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from uavplan.errors import InputError
from uavplan.fileio import read_text_file
from uavplan.world import World, load_world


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
        str, typer.Option("--view", help="3d, top, front, or all (side by side).")
    ] = "all",
    trees: Annotated[
        bool, typer.Option("--trees/--no-trees", help="Draw the trees' branches.")
    ] = True,
    domains: Annotated[
        bool,
        typer.Option("--domains/--no-domains", help="Draw the sampling cylinders and ellipsoids."),
    ] = True,
) -> None:
    """Draw WORLD's obstacles, start and goal, and a plan result's trees, domains and paths."""
    from uavplan import plot

    plot.check_view(view)
    plot.check_figure_path(output)
    world = load_world(world_file)
    result = read_result(result_file) if result_file is not None else None
    if result is not None:
        mismatch = other_world(world, world_file, result, result_file)
        if mismatch is not None:
            typer.echo(f"uavplan: note: {mismatch}", err=True)
    plot.plot_result(world, result, output, view=view, trees=trees, domains=domains)
    typer.echo(f"wrote {output}")


# A plan result has these keys (uavplan plan --output RESULT.json); a JSON without them is not one.
RESULT_KEYS = ("planner", "success", "path")


def other_world(
    world: World, world_file: Path, result: dict[str, Any], result_file: Path
) -> str | None:
    """A sentence if ``result`` was planned on another world than ``world`` (by content:
    the result's world digest, or for older results its start and goal), else None."""
    named = result.get("world_name") or result.get("world") or "another world"
    digest = result.get("world_digest")
    if isinstance(digest, str):
        same = digest == world.digest
    else:
        path = result.get("path")
        ends = (path[0], path[-1]) if isinstance(path, list) and len(path) >= 2 else None
        same = ends is None or (
            np.allclose(ends[0], world.start) and np.allclose(ends[1], world.goal)
        )
    if same:
        return None
    return (
        f"--result: {result_file} was planned on another world ({named}), not {world_file}: "
        "its paths are drawn among obstacles they were not planned around"
    )


def read_result(path: Path) -> dict[str, Any]:
    """The plan result JSON at ``path``; any problem is one InputError line naming the file."""
    text = read_text_file(path, "--result: ")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(
            f"--result: {path}: not valid JSON "
            f"(line {error.lineno}, column {error.colno}): {error.msg}"
        ) from None
    if not isinstance(data, dict):
        raise InputError(f"--result: {path}: must be a JSON object (a plan result)")
    missing = [key for key in RESULT_KEYS if key not in data]
    if missing:
        raise InputError(
            f"--result: {path}: not a plan result (no {', '.join(missing)}; "
            "write one with uavplan plan WORLD --output RESULT.json)"
        )
    return data

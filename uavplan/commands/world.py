"""`uavplan world generate`: write a generated world file (uavplan.worldgen) of a kind and seed.
`uavplan world from-map`: write a world file for an area of a GeoJSON map of buildings."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from uavplan.errors import InputError
from uavplan.fileio import atomic_write_text


def register(app: typer.Typer) -> None:
    # No import of uavplan.worldgen here: `uavplan --help` must not pay for numpy.
    group = typer.Typer(
        no_args_is_help=True,
        help=(
            "World files: generated, or for an area of a map of buildings."
            "\n\n\b\nExample:\n  uavplan world generate city --seed 3 --output city-3.yaml\n\n"
            "\b\nExit codes:\n  0  written\n  2  bad input or usage\n  4  a bug in uavplan"
        ),
    )
    group.command("generate")(generate_command)
    group.command("from-map")(from_map_command)
    app.add_typer(group, name="world")


def generate_command(
    kind: Annotated[
        str,
        typer.Argument(
            metavar="KIND",
            help="paper, clutter, passage, city, forest, overhang, buildings or terrain.",
        ),
    ],
    seed: Annotated[int, typer.Option("--seed", help="The world's seed (>= 0).")] = 0,
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", help="World file to write (YAML); stdout without it."),
    ] = None,
) -> None:
    """Write the generated world of KIND for --seed.

    The straight start-goal line is blocked, the world is solvable, and the same KIND and --seed
    give the same file every time.

    \b
    Example:
      uavplan world generate forest --seed 3 --output forest-3.yaml

    \b
    Exit codes:
      0  written (to --output, or stdout)
      2  bad input or usage (one line names the file, field or option)
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.worldgen import generate_world

    generated = generate_world(kind, seed)
    if output is None:
        typer.echo(generated.text, nl=False)
        return
    try:
        atomic_write_text(output, generated.text)
    except OSError as error:
        raise InputError(f"--output: {output}: cannot write: {error.strerror or error}") from None
    typer.echo(f"wrote {output} ({generated.name}, {generated.world.obstacle_count} obstacles)")


def from_map_command(
    map_file: Annotated[
        Path, typer.Argument(metavar="MAP.geojson", help="Buildings: GeoJSON in WGS84 lon/lat.")
    ],
    center: Annotated[
        str, typer.Option("--center", help="LAT,LON of the area's centre (the world's origin).")
    ],
    radius: Annotated[
        float, typer.Option("--radius", help="Half the side of the square area, metres.")
    ],
    start: Annotated[
        str,
        typer.Option(
            "--start", help="LAT,LON,HEIGHT (height above the ground, m) or local:X,Y,Z metres."
        ),
    ],
    goal: Annotated[str, typer.Option("--goal", help="As --start.")],
    ceiling: Annotated[
        float, typer.Option("--ceiling", help="Top of the world, metres above the ground.")
    ] = 60.0,
    ground_amsl: Annotated[
        float, typer.Option("--ground-amsl", help="The ground's height above mean sea level, m.")
    ] = 0.0,
    margin: Annotated[
        float, typer.Option("--margin", help="Safety margin (clearance from buildings), m.")
    ] = 2.0,
    level_height: Annotated[
        float, typer.Option("--level-height", help="Metres per building:levels.")
    ] = 3.0,
    default_height: Annotated[
        float, typer.Option("--default-height", help="Height of a building without tags, m.")
    ] = 10.0,
    name: Annotated[str | None, typer.Option("--name", help="The world's name.")] = None,
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", help="World file to write (YAML); stdout without it."),
    ] = None,
) -> None:
    """Write a world for an area of a GeoJSON map of buildings.

    The square area of --radius about --center of MAP: its origin there, its buildings read
    from MAP (the path written relative to the world file).

    \b
    Example:
      uavplan world from-map buildings.geojson --center 60.1716,24.9443 --radius 200 --start 60.1702,24.9410,12 --goal 60.1731,24.9478,12 -o area.yaml

    \b
    Exit codes:
      0  written
      2  bad input (not GeoJSON, not longitude/latitude, start or goal blocked) or usage
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.mapdata import MapArea, area_world_text

    area = MapArea(
        map_file=map_file,
        center=_numbers(center, "--center", 2),
        radius_m=radius,
        ceiling_m=ceiling,
        ground_amsl_m=ground_amsl,
        margin_m=margin,
        level_height_m=level_height,
        default_height_m=default_height,
        name=name,
    )
    folder = output.parent if output is not None else Path(".")
    text, world = area_world_text(
        area, _point(start, "--start"), _point(goal, "--goal"), folder, source=str(output or "-")
    )
    if output is None:
        typer.echo(text, nl=False)
        return
    try:
        atomic_write_text(output, text)
    except OSError as error:
        raise InputError(f"--output: {output}: cannot write: {error.strerror or error}") from None
    typer.echo(f"wrote {output} ({len(world.prisms)} buildings in the area)")
    for line in world.notes:
        typer.echo(line, err=True)


def _numbers(text: str, option: str, count: int) -> tuple[float, ...]:
    parts = text.split(",")
    try:
        values = tuple(float(part) for part in parts)
    except ValueError:
        raise InputError(f"{option}: {text!r} is not {count} numbers separated by commas") from None
    if len(values) != count or not all(v == v and abs(v) != float("inf") for v in values):
        raise InputError(f"{option}: {text!r} must be {count} finite numbers separated by commas")
    return values


def _point(text: str, option: str) -> tuple[str, tuple[float, ...]]:
    """("local", (x, y, z)) or ("geo", (lat, lon, height above ground))."""
    if text.startswith("local:"):
        return "local", _numbers(text.removeprefix("local:"), option, 3)
    return "geo", _numbers(text, option, 3)

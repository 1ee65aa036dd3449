"""`uavplan world generate`: write a generated world file (uavplan.worldgen) of a kind and seed."""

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
            "Generated worlds: write a world file of a kind and seed.\n\n"
            "\b\nExample:\n  uavplan world generate city --seed 3 --output city-3.yaml\n\n"
            "\b\nExit codes:\n  0  written\n  2  bad input or usage\n  4  a bug in uavplan"
        ),
    )
    group.command("generate")(generate_command)
    app.add_typer(group, name="world")


def generate_command(
    kind: Annotated[
        str,
        typer.Argument(metavar="KIND", help="paper, clutter, passage, city, forest or overhang."),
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

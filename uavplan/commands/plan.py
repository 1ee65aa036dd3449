"""`uavplan plan` and `uavplan planners`."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Optional

import typer

from uavplan.errors import InputError, NoPathError
from uavplan.fileio import atomic_write_text
from uavplan.planning.planner import plan
from uavplan.planning.presets import (
    PRESETS,
    PlannerParameters,
    get_preset,
    parameters_from_mapping,
)
from uavplan.planning.search import Budget, SearchResult
from uavplan.world import World, load_world, parse_yaml_file

# Without an explicit budget: this many samples, and never more than this many seconds.
DEFAULT_ITERATIONS = 1000
DEFAULT_FIRST_SOLUTION_ITERATIONS = 20000
DEFAULT_TIME_CAP_S = 30.0


def register(app: typer.Typer) -> None:
    app.command("plan")(plan_command)
    app.command("planners")(planners_command)


def planners_command() -> None:
    """List the planner presets, one line each."""
    width = max(len(name) for name in PRESETS)
    for name, preset in PRESETS.items():
        typer.echo(f"{name:<{width}}  {preset.summary}")


def parse_param_options(options: list[str]) -> dict[str, float]:
    values: dict[str, float] = {}
    for option in options:
        name, sep, text = option.partition("=")
        if not sep or not name:
            raise InputError(f"--param: expected NAME=VALUE, got {option!r}")
        try:
            values[name.strip()] = float(text)
        except ValueError:
            raise InputError(f"--param {name}: not a number: {text!r}") from None
    return values


def load_parameters(params_file: Path | None, options: list[str]) -> PlannerParameters:
    """Planner parameters from a YAML file (a mapping name: number), then --param overrides."""
    values: dict[str, Any] = {}
    if params_file is not None:
        data = parse_yaml_file(params_file)
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise InputError(f"{params_file}: must be a mapping of parameter: number")
        parameters_from_mapping(data, str(params_file))  # names and values checked here
        values.update(data)
    cli_values = parse_param_options(options)
    parameters_from_mapping(cli_values, "--param")
    values.update(cli_values)
    return parameters_from_mapping(values, "--param")


def make_budget(iterations: int | None, time_s: float | None, first_solution: bool) -> Budget:
    if iterations is not None and iterations <= 0:
        raise InputError(f"--iterations: must be > 0, got {iterations}")
    if time_s is not None and not (time_s > 0 and math.isfinite(time_s)):
        raise InputError(f"--time: must be a positive number of seconds, got {time_s}")
    if iterations is None:
        iterations = DEFAULT_FIRST_SOLUTION_ITERATIONS if first_solution else DEFAULT_ITERATIONS
        if time_s is not None and not first_solution:
            iterations = None  # a time budget alone: run for that long
    return Budget(iterations, time_s if time_s is not None else DEFAULT_TIME_CAP_S, first_solution)


def result_to_dict(
    world: World, world_path: str, planner: str, seed: int, result: SearchResult, setup_s: float
) -> dict[str, Any]:
    """The JSON plan result (the contract other tools and `uavplan export` read)."""
    first = result.first_solution
    return {
        "world": world_path,
        "world_name": world.name,
        "planner": planner,
        "seed": seed,
        "success": result.solved,
        "status": result.status.value,
        "path": None if result.path is None else result.path.tolist(),
        "length_m": None if not result.solved else result.length_m,
        "length_of": "path",
        "samples": result.samples,
        "nodes": result.nodes,
        "time_s": result.time_s,
        "setup_s": setup_s,
        "first_solution": None
        if first is None
        else {"samples": first.samples, "time_s": first.time_s, "length_m": first.length_m},
        "middle_point": None if result.middle is None else result.middle.tolist(),
        "notes": list(result.notes),
        "history": [
            {"samples": s, "time_s": t, "length_m": c} for s, t, c in result.history
        ],
    }


def plan_command(
    world_file: Path = typer.Argument(..., metavar="WORLD.yaml", help="World file (YAML)."),
    planner: str = typer.Option("baifr", "--planner", "-p", help="Preset; see `uavplan planners`."),
    seed: int = typer.Option(0, "--seed", help="Seed of every random choice."),
    iterations: Optional[int] = typer.Option(
        None, "--iterations", "-n", help="Sample budget (default 1000; 20000 with --first-solution)."
    ),
    time_s: Optional[float] = typer.Option(
        None, "--time", help="Time budget in seconds (default: a 30 s cap)."
    ),
    first_solution: bool = typer.Option(
        False, "--first-solution", help="Stop at the first path found (the paper's Table 2)."
    ),
    param: list[str] = typer.Option([], "--param", help="Planner parameter NAME=VALUE (repeatable)."),
    params_file: Optional[Path] = typer.Option(
        None, "--params", help="YAML file of planner parameters (name: number)."
    ),
    output: Optional[Path] = typer.Option(
        None, "--output", "-o", help="Write the result; by extension: .json."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of a summary."),
) -> None:
    """Plan a collision-free path through WORLD."""
    preset = get_preset(planner)
    parameters = load_parameters(params_file, param)
    budget = make_budget(iterations, time_s, first_solution)
    if output is not None and output.suffix.lower() != ".json":
        raise InputError(f"--output: {output}: unknown extension {output.suffix!r} (use .json)")
    world = load_world(world_file)
    result, setup_s = plan(world, preset, parameters, budget, seed)
    data = result_to_dict(world, str(world_file), planner, seed, result, setup_s)
    text = json.dumps(data, allow_nan=False)
    if output is not None:
        try:
            atomic_write_text(output, text + "\n")
        except OSError as error:
            raise InputError(f"--output: {output}: cannot write: {error.strerror}") from None
    if as_json:
        typer.echo(text)
    else:
        typer.echo(_summary(world_file, planner, seed, result, setup_s))
    if not result.solved:
        raise NoPathError(f"{world_file}: {planner}: {result.status.value} ({result.samples} samples, {result.time_s:.2f} s)")


def _summary(world_file: Path, planner: str, seed: int, result: SearchResult, setup_s: float) -> str:
    lines = [f"world    {world_file}", f"planner  {planner} (seed {seed})", f"outcome  {result.status.value}"]
    if result.solved:
        lines.append(f"length   {result.length_m:.3f} m over {len(result.path)} points")
        first = result.first_solution
        if first is not None:
            lines.append(
                f"first    {first.length_m:.3f} m after {first.samples} samples, {first.time_s * 1e3:.1f} ms"
            )
    lines.append(f"samples  {result.samples}, tree nodes {result.nodes}")
    lines.append(f"time     {result.time_s * 1e3:.1f} ms (+ set-up {setup_s * 1e3:.1f} ms)")
    lines.extend(f"note     {note}" for note in result.notes)
    return "\n".join(lines)

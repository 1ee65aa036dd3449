"""`uavplan plan` and `uavplan planners`."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import typer

from uavplan.errors import InputError, NoPathError
from uavplan.fileio import atomic_write_text, read_text_file
from uavplan.mission.build import build_mission
from uavplan.mission.config import MissionConfig, load_mission_config
from uavplan.mission.fence import fence_summary, with_fence_and_rally
from uavplan.mission.files import write_mission
from uavplan.mission.geo import enu_to_geodetic
from uavplan.mission.serialize import mission_from_dict, mission_to_dict
from uavplan.planning.planner import plan
from uavplan.planning.presets import (
    PRESETS,
    PlannerParameters,
    get_preset,
    parameters_from_mapping,
)
from uavplan.planning.search import Budget, SearchResult
from uavplan.postprocess import PostprocessOptions, PostprocessResult, path_length, postprocess
from uavplan.world import World, load_world, parse_yaml_file

# Without an explicit budget: this many samples, and never more than this many seconds.
DEFAULT_ITERATIONS = 1000
DEFAULT_FIRST_SOLUTION_ITERATIONS = 20000
DEFAULT_TIME_CAP_S = 30.0


def register(app: typer.Typer) -> None:
    app.command("plan")(plan_command)
    app.command("planners")(planners_command)
    app.command("export")(export_command)


def export_command(
    result_file: Path = typer.Argument(
        ..., metavar="RESULT.json", help="A saved `uavplan plan` result."
    ),
    output: Path = typer.Option(
        ..., "--output", "-o", help="The file to write: .plan, .waypoints or .json."
    ),
) -> None:
    """Convert a saved plan result into a QGroundControl .plan or a QGC WPL 110 .waypoints file."""
    kind = output_kind(output)
    text = read_text_file(result_file)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(f"{result_file}: not a plan result (JSON): {error}") from None
    if not isinstance(data, dict) or "mission" not in data:
        raise InputError(f"{result_file}: mission: missing (was the plan solved?)")
    mission = mission_from_dict(data["mission"], f"{result_file}: mission")
    write_output(output, kind, data, mission)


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


def load_parameters(
    params_file: Path | None, options: list[str], base: dict[str, Any] | None = None
) -> PlannerParameters:
    """Planner parameters: ``base`` (a mission's), then a YAML file (name: number), then --param."""
    values: dict[str, Any] = dict(base or {})
    parameters_from_mapping(values, "mission planner.params")
    if params_file is not None:
        data = parse_yaml_file(params_file)
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise InputError(f"{params_file}: must be a mapping of parameter: number")
        if "planner" in data and "parameters" in data:  # a saved plan result: replay its run
            data = data["parameters"]
            if not isinstance(data, dict):
                raise InputError(f"{params_file}: parameters: must be a mapping (a plan result's)")
            data = {name: value for name, value in data.items() if value is not None}  # unset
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
    world: World,
    world_path: str,
    planner: str,
    seed: int,
    result: SearchResult,
    setup_s: float,
    parameters: PlannerParameters | None = None,
    budget: Budget | None = None,
) -> dict[str, Any]:
    """The JSON plan result (the contract other tools and `uavplan export` read). With the
    planner ``parameters`` (resolved for the world) and the ``budget`` it records how to replay
    the run: ``uavplan plan WORLD --planner P --seed S --params RESULT.json`` and the budget."""
    first = result.first_solution
    return {
        "world": world_path,
        "world_name": world.name,
        "world_digest": world.digest,
        "planner": planner,
        "seed": seed,
        "parameters": None
        if parameters is None
        else dataclasses.asdict(parameters.resolved(world)),
        "budget": None if budget is None else dataclasses.asdict(budget),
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
        "history": [{"samples": s, "time_s": t, "length_m": c} for s, t, c in result.history],
        "trees": [{"name": name, "edges": edges.tolist()} for name, edges in result.trees],
    }


def plan_command(
    world_file: Path | None = typer.Argument(
        None, metavar="WORLD.yaml", help="World file (YAML); default: the mission's world."
    ),
    mission_file: Path | None = typer.Option(
        None,
        "--mission",
        "-m",
        help="Mission config (YAML): home, speeds, finish, planner, post-processing.",
    ),
    planner: str | None = typer.Option(
        None, "--planner", "-p", help="Preset (default baifr); see `uavplan planners`."
    ),
    seed: int | None = typer.Option(
        None, "--seed", help="Seed of every random choice (default 0)."
    ),
    iterations: int | None = typer.Option(
        None,
        "--iterations",
        "-n",
        help="Sample budget (default 1000; 20000 with --first-solution).",
    ),
    time_s: float | None = typer.Option(
        None, "--time", help="Time budget in seconds (default: a 30 s cap)."
    ),
    first_solution: bool | None = typer.Option(
        None,
        "--first-solution",
        help="Stop at the first path found (the paper's Table 2).",
        show_default=False,
    ),
    param: list[str] = typer.Option(
        [], "--param", help="Planner parameter NAME=VALUE (repeatable)."
    ),
    params_file: Path | None = typer.Option(
        None, "--params", help="YAML file of planner parameters (name: number)."
    ),
    prune: bool | None = typer.Option(
        None, "--prune/--no-prune", help="Triangle-inequality pruning (default on)."
    ),
    smooth: bool | None = typer.Option(
        None, "--smooth/--no-smooth", help="B-spline smoothing (default on)."
    ),
    spacing: float | None = typer.Option(
        None, "--spacing", help="Waypoint spacing in metres (default 0.1 x scale)."
    ),
    max_waypoints: int | None = typer.Option(
        None, "--max-waypoints", help="At most this many waypoints."
    ),
    adaptive: bool | None = typer.Option(
        None, "--adaptive/--no-adaptive", help="Fewer waypoints on straight stretches."
    ),
    strict: bool | None = typer.Option(
        None, "--strict/--no-strict", help="A yaw/pitch violation is an error (exit 1)."
    ),
    output: Path | None = typer.Option(
        None,
        "--output",
        "-o",
        help="Write the result, by extension: .json, .plan (QGroundControl), .waypoints (QGC WPL 110).",
    ),
    as_json: bool = typer.Option(
        False, "--json", help="Print one JSON object instead of a summary."
    ),
    plot_file: Path | None = typer.Option(
        None, "--plot", help="Also draw the world and the paths to this PNG."
    ),
    upload: str | None = typer.Option(
        None, "--upload", help="Upload the mission to this MAVLink connection."
    ),
) -> None:
    """Plan a collision-free path through WORLD and turn it into a mission."""
    config = load_mission_config(mission_file) if mission_file is not None else MissionConfig()
    if world_file is None:
        if config.world is None:
            raise InputError("plan: give a WORLD.yaml, or a --mission that names its world")
        world_file = config.world
    planner = planner or config.planner.name
    preset = get_preset(planner)
    seed = config.planner.seed if seed is None else seed
    first_solution = config.planner.first_solution if first_solution is None else first_solution
    parameters = load_parameters(params_file, param, dict(config.planner.params))
    budget = make_budget(
        config.planner.iterations if iterations is None else iterations,
        config.planner.time_s if time_s is None else time_s,
        first_solution,
    )
    post = config.postprocess
    options = postprocess_options(
        prune=post.prune if prune is None else prune,
        smooth=post.smooth if smooth is None else smooth,
        spacing=post.spacing_m if spacing is None else spacing,
        max_waypoints=post.max_waypoints if max_waypoints is None else max_waypoints,
        adaptive=post.adaptive if adaptive is None else adaptive,
        limits=parameters.limits,
    )
    strict = (post.strict if mission_file is not None else False) if strict is None else strict
    kind = output_kind(output)
    if plot_file is not None:
        from uavplan.plot import check_figure_path

        check_figure_path(plot_file, "--plot")
    world = load_world(world_file)
    parameters.resolved(world)  # pairs that must be ordered, with this world's defaults
    result, setup_s = plan(world, preset, parameters, budget, seed)
    data = result_to_dict(
        world, str(world_file), planner, seed, result, setup_s, parameters, budget
    )
    mission = None
    processed = None
    if result.solved:
        processed = postprocess(world, result.path, options)
        mission = build_mission(processed.waypoints, config.mission_settings())
        # issue 12: the geofence (from the world and the mission file) and rally points.
        mission = with_fence_and_rally(mission, world, processed.waypoints, config.fence,
                                       config.rally, warn=lambda line: typer.echo(line, err=True))
        data.update(mission_result_fields(processed, mission))
    # Under --strict a mission outside the yaw/pitch limits is refused before it can be flown:
    # no .plan or .waypoints file and no upload (the JSON result is still written, to inspect).
    refusal = _strict_refusal(world_file, processed, upload, kind) if strict and mission else None
    if output is not None and mission is not None and refusal is None or kind == "json":
        write_output(output, kind, data, mission)
    if plot_file is not None:
        from uavplan.plot import plot_result

        plot_result(world, data, plot_file, view="all", trees=True, domains=True, option="--plot")
    if as_json:
        typer.echo(json.dumps(data, allow_nan=False))
    else:
        typer.echo(_summary(world_file, planner, seed, result, setup_s, processed))
        if mission is not None and fence_summary(mission.fence):
            typer.echo(f"fence    {fence_summary(mission.fence)}")
    if not result.solved:
        raise NoPathError(
            f"{world_file}: {planner}: {result.status.value} ({result.samples} samples, {result.time_s:.2f} s)"
        )
    if refusal is not None:
        raise NoPathError(refusal)
    if upload is not None:
        from uavplan.commands.mavlink_commands import upload_from_plan

        upload_from_plan(mission, upload, quiet=as_json)


def _strict_refusal(
    world_file, processed: PostprocessResult, upload: str | None, kind: str | None
) -> str | None:
    """The --strict error for a mission with yaw/pitch violations (saying what was withheld),
    or None if it has none."""
    report = processed.report
    if report.ok:
        return None
    first = report.violations[0]
    withheld = (["nothing was uploaded"] if upload is not None else []) + (
        ["no mission file was written"] if kind in ("plan", "waypoints") else []
    )
    return (
        f"{world_file}: --strict: {len(report.violations)} yaw/pitch violation(s), first at "
        f"waypoint {first.index}: {first.kind} {first.angle_deg:.1f} deg > {first.limit_deg:.1f} deg"
        + "".join(f"; {part}" for part in withheld)
    )


def postprocess_options(**values) -> PostprocessOptions:
    if values["spacing"] is not None and not (
        values["spacing"] > 0 and math.isfinite(values["spacing"])
    ):
        raise InputError(f"--spacing: must be a positive number of metres, got {values['spacing']}")
    if values["max_waypoints"] is not None and values["max_waypoints"] < 2:
        raise InputError(
            f"--max-waypoints: must be at least 2 (start and goal), got {values['max_waypoints']}"
        )
    return PostprocessOptions(**values)


OUTPUT_KINDS = {".json": "json", ".plan": "plan", ".waypoints": "waypoints"}


def output_kind(output: Path | None) -> str | None:
    if output is None:
        return None
    kind = OUTPUT_KINDS.get(output.suffix.lower())
    if kind is None:
        raise InputError(
            f"--output: {output}: unknown extension {output.suffix!r} (use .json, .plan or .waypoints)"
        )
    return kind


def write_output(output: Path, kind: str, data: dict[str, Any], mission) -> None:
    """Write the result (.json) or its mission (.plan, .waypoints), atomically."""
    try:
        if kind == "json":
            atomic_write_text(output, json.dumps(data, allow_nan=False) + "\n")
        else:
            write_mission(output, mission, on_warning=lambda line: typer.echo(line, err=True))
    except OSError as error:
        raise InputError(f"--output: {output}: cannot write: {error.strerror or error}") from None


def mission_result_fields(processed: PostprocessResult, mission) -> dict[str, Any]:
    """The post-processing and mission keys of the JSON result."""
    fields = processed.to_dict()
    geo = enu_to_geodetic(processed.waypoints, mission.home)
    return {
        "pruned_path": fields["pruned_path"],
        "smoothed_path": fields["smoothed_path"],
        "waypoints": fields["waypoints"],
        "waypoints_geo": geo.tolist(),
        "constraints": fields["report"],
        "min_clearance_m": fields["min_clearance"],
        "postprocess_notes": fields["notes"],
        "waypoints_length_m": path_length(processed.waypoints),
        "mission": mission_to_dict(mission),
    }


def _summary(
    world_file, planner: str, seed: int, result: SearchResult, setup_s: float, processed
) -> str:
    lines = [
        f"world    {world_file}",
        f"planner  {planner} (seed {seed})",
        f"outcome  {result.status.value}",
    ]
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
    if processed is not None:
        lines.append(
            f"mission  {len(processed.waypoints)} waypoints, {path_length(processed.waypoints):.3f} m "
            f"(pruned {len(processed.pruned_path)} points)"
        )
        report = processed.report
        lines.append(
            f"angles   max yaw {report.max_yaw_deg:.1f} deg, climb {report.max_climb_deg:.1f} deg, "
            f"descent {report.max_descent_deg:.1f} deg; {len(report.violations)} violation(s)"
        )
        lines.extend(f"note     {note}" for note in processed.notes)
    return "\n".join(lines)

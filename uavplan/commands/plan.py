"""`uavplan plan` and `uavplan planners`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from uavplan.errors import InputError, NoPathError
from uavplan.run import DEFAULT_FIRST_SOLUTION_ITERATIONS
from uavplan.settings import DEFAULTS

if TYPE_CHECKING:
    from uavplan.mission.files import MissionFormat
    from uavplan.planning.problem import SearchResult

# `uavplan --help` and `uavplan planners` import this module: everything heavier than typer
# (numpy, scipy, the planners, the mission layer) is imported inside the command that uses it.
# A command parses its options, calls the run API (uavplan.run) and prints.


ENGINE_HELP = (
    "auto, numpy or compiled (default auto: compiled for long runs and large worlds; "
    "or $UAVPLAN_ENGINE)."
)
ALTITUDE_FRAME_HELP = (
    "Waypoint altitudes: relative (above home, MAV_FRAME 3), amsl (0) or terrain (10, above "
    "the world's DEM; ArduPilot only)"
)


def _on(flag: bool | None) -> str:
    return "on" if flag else "off"


def register(app: typer.Typer) -> None:
    app.command("plan")(plan_command)
    app.command("planners")(planners_command)
    app.command("export")(export_command)


def export_command(
    result_file: Path = typer.Argument(
        ..., metavar="RESULT.json", help="A saved `uavplan plan` result."
    ),
    output: Path = typer.Option(
        ..., "--output", "-o", help="The file to write: .plan, .waypoints, .json or .geojson."
    ),
    altitude_frame: str | None = typer.Option(
        None, "--altitude-frame", help=ALTITUDE_FRAME_HELP + " (default: as saved)."
    ),
) -> None:
    """Convert a saved plan result into a mission or map file.

    QGroundControl .plan, QGC WPL 110 .waypoints, a mission .json, or a GeoJSON map
    (.geojson: reads the result's world file too, for its obstacles), by the extension of
    --output.

    \b
    Example:
      uavplan export result.json --output A.plan

    \b
    Exit codes:
      0  written
      1  the result's run was refused (--strict): no .plan or .waypoints is written
      2  bad input (not a solved plan result, unknown extension) or usage
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.mission.files import MissionFormat, mission_from_document, read_json_document
    from uavplan.run import refuse_unsafe

    kind = output_kind(output)
    data = read_json_document(result_file)
    if not isinstance(data, dict) or "mission" not in data:
        raise InputError(f"{result_file}: mission: missing (was the plan solved?)")
    mission = mission_from_document(data, str(result_file))
    # The terrain frame, to or from, needs the ground: the result's world.
    terrain_items = any(int(item.frame) in (10, 11) for item in mission.items)
    needs_world = kind is MissionFormat.GEOJSON or (
        altitude_frame is not None and (altitude_frame == "terrain" or terrain_items)
    )
    world = _result_world(result_file, data) if needs_world else None
    if altitude_frame is not None:
        mission = _reframed(mission, altitude_frame, world)
    if kind is not MissionFormat.JSON:  # a mission file is for flying: not a refused run's
        refuse_unsafe(mission, f"{output}: not written", False, "plan it again without --strict")
    write_output(output, kind, data, mission, world)


def _reframed(mission, name: str, world):
    """``mission`` in the altitude frame ``name`` (export --altitude-frame); ``world`` (the
    result's, checked against its digest) gives the ground for the terrain frame."""
    from uavplan.mission.altitude import check_altitude_frame, in_altitude_frame, world_ground

    check_altitude_frame(name, mission.firmware, "--altitude-frame")
    ground = world_ground(world) if world is not None else None
    return in_altitude_frame(mission, name, ground, "--altitude-frame")


def _result_world(result_file: Path, data: dict[str, Any]):
    """The world a saved result was planned on (its path as given then, tried from here and
    from the result's folder), checked against the result's digest."""
    from uavplan.world import load_world

    name = data.get("world")
    if not isinstance(name, str) or not name:
        raise InputError(f"{result_file}: world: missing (a .geojson needs the world file)")
    candidates = [Path(name), result_file.parent / name]
    path = next((p for p in candidates if p.is_file()), None)
    if path is None:
        raise InputError(
            f"{result_file}: world: {name}: cannot read: no such file (a .geojson needs it)"
        )
    world = load_world(path)
    if data.get("world_digest") not in (None, world.digest):
        raise InputError(
            f"{result_file}: world_digest: {path} has changed since the plan "
            f"({world.digest} != {data['world_digest']})"
        )
    return world


def planners_command() -> None:
    """List the planner presets, one line each.

    \b
    Example:
      uavplan planners

    \b
    Exit codes:
      0  listed
      2  usage
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.planning.ompl_planner import INSTALL_HINT, ompl_available
    from uavplan.planning.presets import PRESETS

    missing = "" if ompl_available() else f" (needs {INSTALL_HINT})"
    width = max(len(name) for name in PRESETS)
    for name, preset in PRESETS.items():
        note = missing if preset.ompl is not None else ""
        typer.echo(f"{name:<{width}}  {preset.summary}{note}")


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
        None,
        "--planner",
        "-p",
        help=f"Preset (default {DEFAULTS.planner}); see `uavplan planners`.",
    ),
    seed: int | None = typer.Option(
        None, "--seed", help=f"Seed of every random choice (default {DEFAULTS.seed})."
    ),
    iterations: int | None = typer.Option(
        None,
        "--iterations",
        "-n",
        help=f"Sample budget (default: see --time; {DEFAULT_FIRST_SOLUTION_ITERATIONS} with "
        "--first-solution).",
    ),
    time_s: float | None = typer.Option(
        None,
        "--time",
        help="Time budget in seconds. Without --iterations, --time or --first-solution: the "
        "first path (30 s at most), then 1 s or 1000 samples of refining, whichever ends first.",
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
        None,
        "--prune/--no-prune",
        help=f"Triangle-inequality pruning (default {_on(DEFAULTS.prune)}).",
    ),
    smooth: bool | None = typer.Option(
        None, "--smooth/--no-smooth", help=f"B-spline smoothing (default {_on(DEFAULTS.smooth)})."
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
        help="Write the result, by extension: .json, .plan (QGroundControl), .waypoints (QGC WPL "
        "110), .geojson (a map of the path, waypoints, fence and obstacles).",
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
    altitude_frame: str | None = typer.Option(
        None, "--altitude-frame", help=ALTITUDE_FRAME_HELP + " (default relative)."
    ),
    engine: str | None = typer.Option(None, "--engine", help=ENGINE_HELP),
) -> None:
    """Plan a collision-free path through WORLD into a mission.

    The path is pruned, smoothed and resampled into waypoints within the yaw and pitch limits;
    --output writes it (.json, .plan, .waypoints), --upload flies it.

    \b
    Example:
      uavplan plan envs/A.yaml --iterations 300 --output result.json

    \b
    Exit codes:
      0  planned (and uploaded, with --upload)
      1  no path within the budget, a --strict violation, or the vehicle refused
      2  bad input or usage (one line names the file, field or option)
      3  --upload's link failed
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.mission.config import load_mission_config
    from uavplan.mission.corridor import corridor_summary
    from uavplan.mission.fence import fence_summary
    from uavplan.mission.files import MissionFormat
    from uavplan.run import RunSettings, parse_param_options, plan_mission
    from uavplan.settings import RunChoices
    from uavplan.world import load_world

    overrides = RunChoices(
        planner=planner or None,
        seed=seed,
        iterations=iterations,
        time_s=time_s,
        first_solution=first_solution,
        params=parse_param_options(param),
        prune=prune,
        smooth=smooth,
        spacing=spacing,
        max_waypoints=max_waypoints,
        adaptive=adaptive,
        strict=strict,
        altitude_frame=altitude_frame,
        engine=engine_option(engine),
    )
    config = load_mission_config(mission_file) if mission_file is not None else None
    if world_file is None and (config is None or config.world is None):
        raise InputError("plan: give a WORLD.yaml, or a --mission that names its world")
    settings = RunSettings.resolve(config, overrides, world=world_file, params_file=params_file)
    kind = output_kind(output)
    if plot_file is not None:
        from uavplan.plot import check_figure_path

        check_figure_path(plot_file, "--plot")
    world_file = settings.world
    run = plan_mission(load_world(world_file), settings, progress=EngineProgress())
    for line in run.warnings:
        typer.echo(line, err=True)
    result, processed, mission = run.result, run.stages, run.mission
    data = run.to_dict(str(world_file))
    # A mission the run API refuses (--strict: outside the yaw/pitch limits) is not flown:
    # no .plan or .waypoints file and no upload (the JSON result is still written, to inspect).
    refusal = _refusal(world_file, run.refusals, upload, kind) if run.refusals else None
    written = output is not None and mission is not None and refusal is None
    if written or kind is MissionFormat.JSON:
        write_output(output, kind, data, mission, run.world)
    if plot_file is not None:
        from uavplan.plot import plot_result

        plot_result(
            run.world, data, plot_file, view="all", trees=True, domains=True, option="--plot"
        )
    if as_json:
        typer.echo(json.dumps(data, allow_nan=False))
    else:
        typer.echo(
            _summary(world_file, settings.planner, settings.seed, result, run.setup_s, processed)
        )
        if mission is not None and fence_summary(mission.fence):
            typer.echo(f"fence    {fence_summary(mission.fence)}")
        if run.corridor is not None:
            typer.echo(f"corridor {corridor_summary(run.corridor)}")
    if not result.solved:
        raise NoPathError(
            f"{world_file}: {settings.planner}: {result.status.value} ({result.samples} samples, "
            f"{result.time_s:.2f} s)"
        )
    if refusal is not None:
        raise NoPathError(refusal)
    if upload is not None:
        from uavplan.commands.mavlink_commands import upload_from_plan

        upload_from_plan(mission, upload, quiet=as_json)


class EngineProgress:
    """The compiled engine loader's notice and progress on stderr: ``uavplan.compiled``'s
    ConsoleProgress, made at the loader's first report (importing it imports numba)."""

    def __init__(self) -> None:
        self._console = None

    def __call__(self, loading) -> None:
        if self._console is None:
            import sys

            from uavplan.compiled import ConsoleProgress

            self._console = ConsoleProgress(sys.stderr)
        self._console(loading)


def engine_option(option: str | None) -> str:
    """--engine, else $UAVPLAN_ENGINE, else auto; one line (exit 2) for an unknown name."""
    import os

    from uavplan.engines import requested_engine

    try:
        return requested_engine(option, os.environ)
    except ValueError as error:
        raise InputError(str(error)) from None


def _refusal(
    world_file, refusals: tuple[str, ...], upload: str | None, kind: MissionFormat | None
) -> str:
    """The --strict error line: the run's refusals and what was withheld."""
    from uavplan.mission.files import MissionFormat

    withheld = (["nothing was uploaded"] if upload is not None else []) + (
        ["no mission file was written"] if kind not in (None, MissionFormat.JSON) else []
    )
    return f"{world_file}: --strict: " + "; ".join([*refusals, *withheld])


def output_kind(output: Path | None) -> MissionFormat | None:
    """The format of ``--output`` by its extension (checked before planning), or None."""
    from uavplan.mission.files import mission_format

    return None if output is None else mission_format(output, "--output")


def write_output(
    output: Path, kind: MissionFormat, data: dict[str, Any], mission, world=None
) -> None:
    """Write the plan result (.json), its mission (.plan, .waypoints) or its map (.geojson, of
    ``world``), atomically."""
    from uavplan.mission.files import MissionFormat, write_mission

    write_mission(
        output,
        mission,
        document=data if kind in (MissionFormat.JSON, MissionFormat.GEOJSON) else None,
        option="--output",
        on_warning=lambda line: typer.echo(line, err=True),
        world=world,
    )


def _summary(
    world_file, planner: str, seed: int, result: SearchResult, setup_s: float, processed
) -> str:
    from uavplan.postprocess import path_length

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

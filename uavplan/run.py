"""The run API: uavplan as a library. The CLI's `plan`, `export` and `bench` call it; so can a
notebook or another tool.

    from uavplan.run import RunSettings, plan_mission, write_mission_file
    from uavplan.settings import RunChoices
    from uavplan.world import load_world

    settings = RunSettings.resolve(overrides=RunChoices(planner="baifr", seed=1, iterations=2000))
    run = plan_mission(load_world("envs/A.yaml"), settings)
    if run.flyable:
        write_mission_file("A.plan", run.mission)
    else:
        print(*run.refusals, sep="\n")  # why it must not be flown (or no mission at all)

``RunSettings.resolve`` merges the layers once (uavplan.settings: defaults < mission file <
overrides) and checks every value; ``plan_mission`` runs search, post-processing and the
mission build and returns a frozen ``MissionRun``. Nothing here prints: warnings are returned.

The run API, not the CLI, decides whether a mission may be flown: ``plan_mission`` runs the
safety checks (``SAFETY_CHECKS``) and stores their verdict in the mission (``mission.safety``,
a :class:`uavplan.mission.items.Safety`), so ``uavplan.vehicle.upload`` and
``write_mission_file`` refuse a mission that must not be flown, wherever it came from, unless
called with ``allow_unsafe=True``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uavplan.errors import InputError
from uavplan.settings import DEFAULTS, MISSION_FILE, RunChoices, merge

if TYPE_CHECKING:
    from uavplan.mission.config import MissionConfig
    from uavplan.mission.corridor import Corridor
    from uavplan.mission.items import Mission, Safety
    from uavplan.planning.presets import PlannerParameters
    from uavplan.planning.problem import Budget, SearchResult
    from uavplan.postprocess import PostprocessOptions, PostprocessResult
    from uavplan.world import World

# `uavplan --help` imports the commands, which import this module: everything heavier (numpy,
# the planners, the mission layer) is imported inside the functions that use it.

# Version of the JSON plan result (`plan --json`, `--output RESULT.json`).
PLAN_RESULT_SCHEMA = 1

# With first_solution and no iterations: this many samples; never more than this many seconds
# without a time budget. With no budget choice at all: search.DEFAULT_BUDGET.
DEFAULT_FIRST_SOLUTION_ITERATIONS = 20000
DEFAULT_TIME_CAP_S = 30.0

# The source named in errors about the overrides' planner parameters (the CLI's --param).
OVERRIDE_PARAMS_SOURCE = "--param"


@dataclass(frozen=True)
class RunSettings:
    """Everything a run needs, resolved and checked: the world file (if one was named), the
    planner and seed, the planner
    ``parameters`` (unresolved for a world: ``None`` lengths scale with it), the search
    ``budget``, the post-processing ``postprocess`` options, ``strict`` (a yaw/pitch violation
    refuses the mission) and the ``mission`` file's settings (home, speeds, fence, rally)."""

    world: Path | None
    planner: str
    seed: int
    parameters: PlannerParameters
    budget: Budget
    postprocess: PostprocessOptions
    strict: bool
    mission: MissionConfig
    altitude_frame: str = "relative"  # uavplan.mission.altitude.ALTITUDE_FRAMES
    engine: str = "auto"  # uavplan.engines.ENGINE_CHOICES

    @classmethod
    def resolve(
        cls,
        mission: MissionConfig | str | os.PathLike[str] | None = None,
        overrides: RunChoices = RunChoices(),
        *,
        world: str | os.PathLike[str] | None = None,
        params_file: str | os.PathLike[str] | None = None,
    ) -> RunSettings:
        """Merge ``DEFAULTS`` < the ``mission`` file (a path or a loaded config) < the
        ``params_file``'s planner parameters < ``overrides``; InputError (one line) on any
        value that is wrong. ``world`` (a file) overrides the mission file's world; neither:
        ``world`` is None (plan_mission takes the World itself)."""
        from uavplan.mission.config import MissionConfig, load_mission_config
        from uavplan.planning.presets import get_preset

        if mission is None:
            config, layers = MissionConfig(), [DEFAULTS]
        else:
            if not isinstance(mission, MissionConfig):
                mission = load_mission_config(mission)
            config, layers = mission, [DEFAULTS, MISSION_FILE, mission.run]
        world_file = Path(world) if world is not None else config.world
        # Planner parameters merge in planner_parameters: the same order, but each layer's
        # names and values checked apart, so an error names the layer (file or --param).
        choices = merge(*layers, dataclasses.replace(overrides, params=None))
        get_preset(choices.planner)  # unknown, or a missing extra: before any other work
        _check_altitude_frame(choices.altitude_frame, config)
        _check_engine(choices.engine)
        parameters = planner_parameters(
            params_file, dict(overrides.params or {}), dict(config.run.params or {})
        )
        budget = make_budget(choices.iterations, choices.time_s, choices.first_solution)
        options = postprocess_options(
            prune=choices.prune,
            smooth=choices.smooth,
            spacing=choices.spacing,
            max_waypoints=choices.max_waypoints,
            adaptive=choices.adaptive,
            limits=parameters.limits,
        )
        return cls(
            world=world_file,
            planner=choices.planner,
            seed=choices.seed,
            parameters=parameters,
            budget=budget,
            postprocess=options,
            strict=choices.strict,
            mission=config,
            altitude_frame=choices.altitude_frame,
            engine=choices.engine,
        )


def _check_engine(name: str) -> None:
    from uavplan.engines import ENGINE_CHOICES

    if name not in ENGINE_CHOICES:
        raise InputError(f"engine: unknown engine {name!r} (choose {', '.join(ENGINE_CHOICES)})")


def _check_altitude_frame(name: str, config: MissionConfig) -> None:
    """One line (exit 2) for an unknown altitude frame or one the mission's firmware cannot
    fly, before any planning."""
    from uavplan.mission.altitude import check_altitude_frame

    check_altitude_frame(name, config.firmware, "--altitude-frame")


@dataclass(frozen=True, eq=False)
class MissionRun:
    """One run's outcome: the ``result`` of the search (its ``setup_s`` apart), the
    ``parameters`` resolved for the world, the ``budget``; when solved, the post-processing
    ``stages`` and the ``mission`` (with its fence and rally points) and its certified swept
    ``corridor`` (issue 25); ``warnings`` to show."""

    settings: RunSettings
    world: World
    result: SearchResult
    setup_s: float
    parameters: PlannerParameters
    budget: Budget
    stages: PostprocessResult | None
    mission: Mission | None
    warnings: tuple[str, ...] = ()
    corridor: Corridor | None = None

    @property
    def solved(self) -> bool:
        return self.result.solved

    @property
    def refusals(self) -> tuple[str, ...]:
        """Why the mission must not be flown, one line each (the safety checks' reasons)."""
        return () if self.mission is None else self.mission.safety.reasons

    @property
    def flyable(self) -> bool:
        """A mission was made and no safety check refuses it."""
        return self.mission is not None and self.mission.safety.flyable

    def to_dict(self, world_path: str | None = None) -> dict[str, Any]:
        """The JSON plan result; ``world_path`` as given on the command line (default: the
        settings' world file, else the world's source)."""
        data = result_to_dict(
            self.world,
            world_path if world_path is not None else str(self.settings.world or self.world.source),
            self.settings.planner,
            self.settings.seed,
            self.result,
            self.setup_s,
            self.parameters,
            self.budget,
        )
        if self.stages is not None and self.mission is not None:
            data.update(mission_result_fields(self.stages, self.mission, self.world))
        if self.corridor is not None:
            data["corridor"] = self.corridor.to_dict()
        data["flyable"] = self.flyable
        data["refusals"] = list(self.refusals)
        return data


def plan_mission(
    world: World, settings: RunSettings, progress: Callable[[str], None] | None = None
) -> MissionRun:
    """Plan ``world`` with ``settings``: search, then (when a path is found) post-processing,
    the mission, its geofence and rally points. Raises InputError for parameters that do not
    fit this world; an unsolved search is a MissionRun with no mission, not an error.
    ``progress`` receives the engine loader's lines (a first compile takes seconds)."""
    from uavplan.engines import choose_engine
    from uavplan.mission.altitude import in_altitude_frame, world_ground
    from uavplan.mission.build import build_mission
    from uavplan.mission.corridor import certify_corridor
    from uavplan.mission.fence import with_fence_and_rally
    from uavplan.mission.geo import origin_home
    from uavplan.planning.planner import plan
    from uavplan.planning.presets import get_preset
    from uavplan.postprocess import postprocess

    if settings.altitude_frame == "terrain" and world.terrain is None:
        raise InputError(
            "altitude frame: terrain needs a world with terrain (terrain: {file: DEM}) to give "
            "each waypoint its height above the ground"
        )
    engine = choose_engine(settings.engine, world, settings.budget, progress)
    world = world.with_engine(engine.engine)
    parameters = settings.parameters.resolved(world)  # ordered pairs, with this world's defaults
    result, setup_s = plan(
        world, get_preset(settings.planner), settings.parameters, settings.budget, settings.seed
    )
    stages = mission = corridor = None
    warnings: list[str] = list(world.notes) + ([engine.notice] if engine.notice else [])
    if result.solved:
        stages = postprocess(world, result.path, settings.postprocess)
        config = settings.mission.over(origin_home(world.origin))  # home: the origin's default
        mission_settings = config.mission_settings()
        # issue 25: the corners the autopilot cuts, certified and repaired (hold, param2).
        corridor = certify_corridor(
            world,
            stages.waypoints,
            mission_settings.firmware,
            config.autopilot,
            mission_settings.acceptance_radius_m,
            mission_settings.cruise_speed,
        )
        warnings.extend(corridor.repairs + corridor.refusals)
        mission = build_mission(
            stages.waypoints, mission_settings, corridor.hold_s, corridor.acceptance_m
        )
        # issue 12: the geofence (from the world and the mission file) and rally points.
        mission = with_fence_and_rally(
            mission, world, stages.waypoints, config.fence, config.rally, warn=warnings.append
        )
        if settings.altitude_frame != "relative":
            mission = in_altitude_frame(
                mission, settings.altitude_frame, world_ground(world), "altitude frame"
            )
        mission = dataclasses.replace(mission, safety=mission_safety(stages, settings, corridor))
    return MissionRun(
        settings=settings,
        world=world,
        result=result,
        setup_s=setup_s,
        parameters=parameters,
        budget=settings.budget,
        stages=stages,
        mission=mission,
        warnings=tuple(warnings),
        corridor=corridor,
    )


def write_mission_file(
    path: str | os.PathLike[str],
    mission: Mission,
    warn: Callable[[str], None] | None = None,
    *,
    allow_unsafe: bool = False,
) -> None:
    """Write ``mission`` as .plan, .waypoints or uavplan's mission .json (by extension),
    atomically; ``warn`` hears what a .waypoints file leaves out. A mission whose ``safety``
    refuses it is not written (UnsafeMissionError, exit 1) unless ``allow_unsafe``."""
    from uavplan.mission.files import write_mission

    refuse_unsafe(mission, f"{path}: not written", allow_unsafe)
    write_mission(Path(path), mission, on_warning=warn or (lambda line: None))


# ----------------------------------------------------------------------------------------------
# Whether a mission may be flown


def limit_refusals(
    stages: PostprocessResult, settings: RunSettings, corridor: Corridor | None = None
) -> tuple[str, ...]:
    """Under ``strict``: the waypoints' yaw/pitch violations, and whether the planner's own
    path already breaks the limits (post-processing keeps them wherever that path does)."""
    report = stages.report
    if not settings.strict or report.ok:
        return ()
    first = report.violations[0]
    own = stages.raw_report
    if own.ok:
        cause = "post-processing could not keep them (see its notes)"
    else:
        cause = (
            f"the planner's own path breaks them ({len(own.violations)} violation(s), first "
            f"at path point {own.violations[0].index}: {_violation_text(own.violations[0])})"
        )
    return (
        f"limits: {len(report.violations)} yaw/pitch violation(s), first at waypoint "
        f"{first.index}: {_violation_text(first)}; {cause}",
    )


def _violation_text(violation: Any) -> str:
    return f"{violation.kind} {violation.angle_deg:.1f} deg > {violation.limit_deg:.1f} deg"


def corridor_refusals(
    stages: PostprocessResult, settings: RunSettings, corridor: Corridor | None = None
) -> tuple[str, ...]:
    """Under ``strict``: the corners whose swept corridor could not be made safe (issue 25)."""
    if not settings.strict or corridor is None or not corridor.refusals:
        return ()
    refusals = corridor.refusals
    return (
        f"corridor: {len(refusals)} corner(s) of the swept corridor cannot be made safe, "
        f"first {refusals[0]}",
    )


# The checks whose reasons make up a mission's Safety: (name, check), each check taking the
# post-processing result, the settings and the certified corridor, and returning one line
# per reason to refuse.
SafetyCheck = Callable[["PostprocessResult", RunSettings, "Corridor | None"], tuple[str, ...]]
SAFETY_CHECKS: tuple[tuple[str, SafetyCheck], ...] = (
    ("limits", limit_refusals),
    ("corridor", corridor_refusals),
)


def mission_safety(
    stages: PostprocessResult, settings: RunSettings, corridor: Corridor | None = None
) -> Safety:
    """The verdict of every check in ``SAFETY_CHECKS`` on one run's post-processed path and
    its corridor."""
    from uavplan.mission.items import Safety

    reasons = tuple(
        reason for _, check in SAFETY_CHECKS for reason in check(stages, settings, corridor)
    )
    return Safety(reasons=reasons, checks=tuple(name for name, _ in SAFETY_CHECKS))


def refuse_unsafe(
    mission: Mission, withheld: str, allow_unsafe: bool, override: str = "allow_unsafe=True"
) -> None:
    """Raise UnsafeMissionError (``withheld`` says what was not done, then the reasons and
    ``override``, how to do it anyway) when ``mission.safety`` refuses it and the caller did
    not say ``allow_unsafe``."""
    from uavplan.errors import UnsafeMissionError

    if allow_unsafe or mission.safety.flyable:
        return
    raise UnsafeMissionError(
        f"{withheld}: the mission must not be flown: {'; '.join(mission.safety.reasons)} "
        f"({override} to override)"
    )


# ----------------------------------------------------------------------------------------------
# Checked pieces of the settings (also the bench command's)


def parse_param_options(options: list[str]) -> dict[str, float]:
    """``NAME=VALUE`` texts (the CLI's --param) as numbers."""
    values: dict[str, float] = {}
    for option in options:
        name, sep, text = option.partition("=")
        if not sep or not name:
            raise InputError(f"--param: must be NAME=VALUE, got {option!r}")
        try:
            values[name.strip()] = float(text)
        except ValueError:
            raise InputError(f"--param {name}: not a number: {text!r}") from None
    return values


def planner_parameters(
    params_file: str | os.PathLike[str] | None,
    overrides: Mapping[str, float],
    base: Mapping[str, Any] | None = None,
) -> PlannerParameters:
    """Planner parameters: ``base`` (a mission's), then a YAML file (name: number, or a saved
    plan result, to replay its run), then ``overrides``; each layer checked on its own."""
    from uavplan.planning.presets import parameters_from_mapping

    values: dict[str, Any] = dict(base or {})
    parameters_from_mapping(values, "mission planner.params")
    if params_file is not None:
        data = read_params_file(Path(params_file))
        parameters_from_mapping(data, str(params_file))  # names and values checked here
        values.update(data)
    cli_values = dict(overrides)
    parameters_from_mapping(cli_values, OVERRIDE_PARAMS_SOURCE)
    values.update(cli_values)
    return parameters_from_mapping(values, OVERRIDE_PARAMS_SOURCE)


def read_params_file(path: Path) -> dict[str, Any]:
    """The ``{name: number}`` of a parameter file (YAML), or of a saved plan result's
    ``parameters`` (its unset ones left out); values are checked by the caller."""
    from uavplan.fields import load_yaml_file

    data = load_yaml_file(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(f"{path}: must be a mapping of parameter: number")
    if "planner" in data and "parameters" in data:  # a saved plan result: replay its run
        data = data["parameters"]
        if not isinstance(data, dict):
            raise InputError(f"{path}: parameters: must be a mapping (a plan result's)")
        data = {name: value for name, value in data.items() if value is not None}  # unset
    return data


def make_budget(iterations: int | None, time_s: float | None, first_solution: bool) -> Budget:
    """The search budget of a sample count and/or seconds; neither: search's default."""
    from uavplan.planning.problem import DEFAULT_BUDGET, Budget

    if iterations is not None and iterations <= 0:
        raise InputError(f"--iterations: must be > 0, got {iterations}")
    if time_s is not None and not (time_s > 0 and math.isfinite(time_s)):
        raise InputError(f"--time: must be a positive number of seconds, got {time_s}")
    if iterations is None and time_s is None and not first_solution:
        return DEFAULT_BUDGET  # the first path (30 s at most), then 1 s or 1000 samples more
    if iterations is None and first_solution:
        iterations = DEFAULT_FIRST_SOLUTION_ITERATIONS
    return Budget(iterations, time_s if time_s is not None else DEFAULT_TIME_CAP_S, first_solution)


def postprocess_options(**values: Any) -> PostprocessOptions:
    """Checked PostprocessOptions (spacing > 0, at least 2 waypoints)."""
    from uavplan.postprocess import PostprocessOptions

    if values["spacing"] is not None and not (
        values["spacing"] > 0 and math.isfinite(values["spacing"])
    ):
        raise InputError(f"--spacing: must be a positive number of metres, got {values['spacing']}")
    if values["max_waypoints"] is not None and values["max_waypoints"] < 2:
        raise InputError(
            f"--max-waypoints: must be at least 2 (start and goal), got {values['max_waypoints']}"
        )
    return PostprocessOptions(**values)


# ----------------------------------------------------------------------------------------------
# The JSON plan result (the contract other tools and `uavplan export` read)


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
    """The search part of the JSON plan result. With the planner ``parameters`` (resolved for
    the world) and the ``budget`` it records how to replay the run:
    ``uavplan plan WORLD --planner P --seed S --params RESULT.json`` and the budget."""
    first = result.first_solution
    return {
        "schema": PLAN_RESULT_SCHEMA,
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


def mission_result_fields(
    stages: PostprocessResult, mission: Mission, world: World
) -> dict[str, Any]:
    """The post-processing and mission keys of the JSON plan result."""
    from uavplan.mission.geo import origin_home, world_to_geodetic
    from uavplan.mission.serialize import mission_to_dict
    from uavplan.postprocess import path_length

    fields = stages.to_dict()
    geo = world_to_geodetic(stages.waypoints, mission.home, origin_home(world.origin))
    return {
        "pruned_path": fields["pruned_path"],
        "smoothed_path": fields["smoothed_path"],
        "waypoints": fields["waypoints"],
        "waypoints_geo": geo.tolist(),
        "constraints": fields["report"],
        "raw_constraints": fields["raw_report"],
        "min_clearance_m": fields["min_clearance"],
        "postprocess_notes": fields["notes"],
        "waypoints_length_m": path_length(stages.waypoints),
        "mission": mission_to_dict(mission),
    }

"""Benchmark results in OMPL's benchmark log format, for ompl_benchmark_statistics.py and
Planner Arena.

The grammar is OMPL's own (doc/markdown/benchmark.md, "The benchmark logfile format"), written
the way ompl::tools::Benchmark::saveResultsToStream writes it and read back the way
scripts/ompl_benchmark_statistics.py's readBenchmarkLog reads it::

    uavplan version 0.1.0
    Experiment A_first_solution
    0 experiment properties
    Running on HOST
    Starting at 2026-05-09T10:00:00+02:00
    <<<|
    (world, budget and planner set-up, several lines)
    |>>>
    <<<|
    (cpu information)
    |>>>
    0 is the random seed
    30 seconds per run
    0 MB per run
    30 runs per planner
    12.3 seconds spent to collect the data
    1 enum type
    status|Unknown status|Invalid start|...
    5 planners
    geometric_baifr
    N common properties
    name = value                 (N lines)
    K properties for each run
    property name TYPE           (K lines; TYPE is BOOLEAN, INTEGER, REAL or ENUM)
    R runs
    v1; v2; ...; vK;             (R lines; an empty value where a run has none)
    3 progress properties for each run
    best cost REAL
    iterations INTEGER
    time REAL
    R runs
    c,i,t,;c,i,t,;               (R lines: one "values," group per improvement, then ";")
    .

One log holds one OMPL experiment: one problem under one request (time limit, run count). So
each (world, budget) pair is its own experiment and its own file; the statistics script merges
several logs into one database (``ompl_benchmark_statistics.py a.log b.log -d bench.db``).

Planner names carry OMPL's ``geometric_`` prefix, which Planner Arena strips for display.
"status" uses OMPL's PlannerStatus enum (same names, same order), so a database may mix these
logs with OMPL's own. "0 MB per run" means no memory limit.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from pathlib import Path

from uavplan import __version__
from uavplan.bench.runner import BenchResult, RunRecord
from uavplan.engines import split_engine_label
from uavplan.errors import InputError
from uavplan.fileio import atomic_write_text
from uavplan.planning.presets import PlannerParameters, get_preset
from uavplan.planning.problem import PlannerStatus
from uavplan.world import World

# ompl::base::PlannerStatus::StatusType, in order, with asString()'s words.
OMPL_STATUSES = (
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
    "Infeasible",
)
_STATUS_CODES = {
    PlannerStatus.INVALID_START.value: OMPL_STATUSES.index("Invalid start"),
    PlannerStatus.INVALID_GOAL.value: OMPL_STATUSES.index("Invalid goal"),
    PlannerStatus.NO_PATH.value: OMPL_STATUSES.index("Timeout"),
    PlannerStatus.SOLVED.value: OMPL_STATUSES.index("Exact solution"),
}

# (property line, how to get its value from a record); sorted by name, as OMPL sorts them.
# Property names become SQL column names (words joined by "_"), so only letters and spaces.
_RUN_PROPERTIES: tuple[tuple[str, str], ...] = (
    ("first solution iterations INTEGER", "first_samples"),
    ("first solution length REAL", "first_length_m"),
    ("first solution time REAL", "first_time_s"),
    ("graph states INTEGER", "nodes"),
    ("iterations INTEGER", "samples"),
    ("seed INTEGER", "seed"),
    ("solution length REAL", "length_m"),
    ("solution segments INTEGER", "segments"),
    ("solved BOOLEAN", "success"),
    ("status ENUM", "status"),
    ("time REAL", "time_s"),
)
# In the order of the values of each progress sample (OMPL keeps them in a sorted map).
_PROGRESS_PROPERTIES = ("best cost REAL", "iterations INTEGER", "time REAL")


def experiment_name(world_name: str, budget_label: str) -> str:
    """One token (the statistics script keeps the line's last word): A_first_solution."""
    return re.sub(r"\s+", "_", f"{world_name} {budget_label}".strip())


def ompl_log_text(result: BenchResult, world: str, budget_label: str) -> str:
    """The log of one experiment: ``world`` (a path of ``result.config.worlds``), one budget."""
    config = result.config
    budget = next(b for b in config.budgets if b.label == budget_label)
    world_name = result.world_names[world]
    records = [r for r in result.records if r.world == world and r.budget == budget_label]
    lines = [
        f"uavplan version {__version__}",
        f"Experiment {experiment_name(world_name, budget_label)}",
        "0 experiment properties",
        f"Running on {_one_token(result.hostname) or 'UNKNOWN'}",
        f"Starting at {result.started_at}",
        "<<<|",
        *_setup_lines(result, world, budget_label),
        "|>>>",
        "<<<|",
        _safe_line(result.cpu_info),
        "|>>>",
        f"{config.seed} is the random seed",
        f"{_time_limit(budget.budget.time_s)} seconds per run",
        "0 MB per run",
        f"{config.runs} runs per planner",
        f"{_number(sum(r.time_s for r in records))} seconds spent to collect the data",
        "1 enum type",
        "|".join(("status", *OMPL_STATUSES)),
        f"{len(config.planners)} planners",
    ]
    for planner in config.planners:
        runs = [r for r in records if r.planner == planner]
        lines.append(f"geometric_{planner}")
        common = _common_properties(planner, config.params, result.worlds[world])
        lines.append(f"{len(common)} common properties")
        lines.extend(f"{name} = {value}" for name, value in common)
        lines.append(f"{len(_RUN_PROPERTIES)} properties for each run")
        lines.extend(name for name, _ in _RUN_PROPERTIES)
        lines.append(f"{len(runs)} runs")
        lines.extend(_run_line(run) for run in runs)
        lines.append(f"{len(_PROGRESS_PROPERTIES)} progress properties for each run")
        lines.extend(_PROGRESS_PROPERTIES)
        lines.append(f"{len(runs)} runs")
        lines.extend(_progress_line(run) for run in runs)
        lines.append(".")
    return "\n".join(lines) + "\n"


def ompl_log_paths(
    result: BenchResult, path: str | os.PathLike[str]
) -> list[tuple[Path, str, str]]:
    """Where each experiment goes: ``path`` itself when there is one (world, budget), else
    ``STEM.WORLD.BUDGET.SUFFIX`` beside it (e.g. bench.B.100_iterations.log)."""
    target = Path(path)
    experiments = [
        (w, b.label) for w in dict.fromkeys(result.config.worlds) for b in result.config.budgets
    ]
    if len(experiments) == 1:
        world, budget = experiments[0]
        return [(target, world, budget)]
    suffix = target.suffix or ".log"
    stem = target.name[: -len(target.suffix)] if target.suffix else target.name
    names: list[tuple[Path, str, str]] = []
    for world, budget in experiments:
        tag = _file_token(f"{result.world_names[world]}.{experiment_name('', budget)}")
        names.append((target.with_name(f"{stem}.{tag}{suffix}"), world, budget))
    if len({p for p, _, _ in names}) != len(names):  # two worlds with one name
        names = [
            (
                target.with_name(f"{stem}.{i + 1}.{_file_token(experiment_name('', b))}{suffix}"),
                w,
                b,
            )
            for i, (_, w, b) in enumerate(names)
        ]
    return names


def write_ompl_logs(result: BenchResult, path: str | os.PathLike[str]) -> list[Path]:
    """Write every experiment's log (atomically); return the files written."""
    written = []
    for target, world, budget in ompl_log_paths(result, path):
        try:
            atomic_write_text(target, ompl_log_text(result, world, budget))
        except OSError as error:
            raise InputError(f"--ompl-log: {target}: cannot write: {error.strerror}") from None
        written.append(target)
    return written


# ----------------------------------------------------------------------------------------------


def _run_line(record: RunRecord) -> str:
    values = {
        **dataclasses.asdict(record),
        "segments": max(record.path_points - 1, 0) if record.success else None,
        "status": _STATUS_CODES.get(record.status, 0),
    }
    return "".join(f"{_value(values[key])}; " for _, key in _RUN_PROPERTIES)


def _progress_line(record: RunRecord) -> str:
    return "".join(
        f"{_number(cost)},{samples},{_number(elapsed)},;"
        for samples, elapsed, cost in record.history
    )


def _value(value: object) -> str:
    """A run value: booleans as 0/1, missing or non-finite values empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return _number(value) if math.isfinite(value) else ""
    raise TypeError(f"not a log value: {value!r}")


def _number(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else ""


def _time_limit(time_s: float | None) -> str:
    return _number(time_s) if time_s is not None else "inf"


def _common_properties(
    planner: str, params: PlannerParameters, world: World
) -> list[tuple[str, str]]:
    """The planner's configuration: its strategies and its parameters resolved for the world."""
    preset = get_preset(split_engine_label(planner)[0])
    if preset.ompl is not None:  # OMPL's own planner with its defaults; uavplan's parameters unused
        return [("exact_motion_validator", "1"), ("ompl_planner", preset.ompl)]
    resolved = params.resolved(world)
    values: dict[str, object] = {
        "trees": preset.trees,
        "partition_sampling": preset.partition,
        "informed_sampling": preset.informed,
        "apf_guidance": preset.apf,
        "fuzzy_step": preset.fuzzy,
    }
    values.update({f.name: getattr(resolved, f.name) for f in dataclasses.fields(resolved)})
    rows = []
    for name in sorted(values):
        value = values[name]
        if isinstance(value, bool):
            text = "1" if value else "0"
        elif isinstance(value, float):
            text = f"{value:.12g}"  # 1, not 1.0000000000000002
        else:
            text = str(value)
        rows.append((name, text))
    return rows


def _setup_lines(result: BenchResult, world_path: str, budget_label: str) -> list[str]:
    config = result.config
    world = result.worlds[world_path]
    budget = next(b for b in config.budgets if b.label == budget_label).budget
    lines = [
        f"uavplan bench: world {world_path} ({result.world_names[world_path]})",
        f"bounds {world.bounds_min.tolist()} to {world.bounds_max.tolist()} m, "
        f"start {world.start.tolist()}, goal {world.goal.tolist()}, margin {world.margin:g} m",
        "obstacles: "
        + ", ".join(
            _count(len(items), name)
            for items, name in (
                (world.spheres.radii, "sphere"),
                (world.cylinders.radii, "cylinder"),
                (world.boxes.mins, "box"),
            )
        ),
        f"budget: {budget_label} (iterations {budget.iterations}, time cap {budget.time_s} s, "
        f"first solution {budget.first_solution})",
        f"planners: {', '.join(config.planners)}",
        f"runs: {config.runs} per planner, run i uses seed {config.seed} + i "
        f"(replay: uavplan plan WORLD --planner P --seed S)",
        f"workers: {config.workers}",
    ]
    return [_safe_line(line) for line in lines]


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}" + ("" if number == 1 else "es" if noun.endswith("x") else "s")


def _safe_line(text: str) -> str:
    """One line that cannot end a multi-line block early."""
    line = " ".join(str(text).split())
    return line if not line.startswith("|>>>") else " " + line


def _one_token(text: str) -> str:
    return re.sub(r"\s+", "_", text.strip())


def _file_token(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("._") or "experiment"

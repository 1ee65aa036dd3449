"""`uavplan bench`: every planner on every world for every budget, in the paper's tables."""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from uavplan.errors import InputError
from uavplan.planning.presets import MAIN_PRESETS

if TYPE_CHECKING:
    from uavplan.bench.runner import BenchBudget, RunExecutor

# Imported by `uavplan --help`: the benchmark machinery (numpy, the planners) is imported
# when the command runs.

DEFAULT_AGAINST = "bi-rrt-star"


def register(app: typer.Typer) -> None:
    app.command("bench")(bench_command)


def bench_command(
    worlds: Annotated[
        list[Path] | None,
        typer.Argument(metavar="WORLD.yaml...", help="World files (YAML); or --generate."),
    ] = None,
    planners: Annotated[
        str | None,
        typer.Option(
            "--planners", "-p", help=f"Comma-separated presets (default: {','.join(MAIN_PRESETS)})."
        ),
    ] = None,
    runs: Annotated[
        int, typer.Option("--runs", "-r", help="Runs per planner, world and budget.")
    ] = 30,
    first_solution: Annotated[
        bool,
        typer.Option(
            "--first-solution", help="Stop each run at its first path (Table 2; the default)."
        ),
    ] = False,
    iterations: Annotated[
        str | None,
        typer.Option(
            "--iterations", "-n", help="Sample budgets, comma-separated, e.g. 100,200,300,400."
        ),
    ] = None,
    time_s: Annotated[
        float | None,
        typer.Option(
            "--time",
            help="Time budget per run in seconds (alone), or the cap on the other budgets.",
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers", "-j", help="Worker processes (default: the CPU count; 1 runs in-process)."
        ),
    ] = None,
    json_file: Annotated[
        Path | None, typer.Option("--json", help="Write every run's record to this JSON file.")
    ] = None,
    ompl_log: Annotated[
        Path | None,
        typer.Option(
            "--ompl-log",
            help="Write OMPL benchmark logs (one per world and budget) for Planner Arena.",
        ),
    ] = None,
    generate: Annotated[
        str | None,
        typer.Option(
            "--generate",
            "-g",
            help="Generated worlds KIND:COUNT,... (e.g. paper:20,passage:20), world seeds "
            "SEED, SEED+1, ...; one summary per kind beside the per-world tables.",
        ),
    ] = None,
    seed: Annotated[
        int, typer.Option("--seed", help="Run i uses seed SEED + i (and --generate's worlds).")
    ] = 0,
    against: Annotated[
        str | None,
        typer.Option(
            "--against",
            help=f"Reference planner of the relative changes (default: {DEFAULT_AGAINST}, if run).",
        ),
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option("--plot", help="Draw the tables as bar charts (.png, .pdf or .svg)."),
    ] = None,
    param: Annotated[
        list[str] | None,
        typer.Option("--param", help="Planner parameter NAME=VALUE (repeatable)."),
    ] = None,
    params_file: Annotated[
        Path | None,
        typer.Option("--params", help="YAML file of planner parameters (name: number)."),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            help="Run on a Dask cluster: its scheduler's address (tcp://host:8786), or local:N "
            "for a LocalCluster of N workers here. Needs uavplan[cluster].",
        ),
    ] = None,
    resume: Annotated[
        Path | None,
        typer.Option(
            "--resume",
            help="Keep every record in this file (JSON lines) as it arrives; run again with the "
            "same arguments to run only what it lacks.",
        ),
    ] = None,
    engine: Annotated[
        str | None,
        typer.Option(
            "--engine",
            help="Engine of the planners that name none (baifr@numpy names one): auto "
            "(compiled), numpy or compiled; or $UAVPLAN_ENGINE.",
        ),
    ] = None,
) -> None:
    """Benchmark planners on worlds: the paper's Tables 2-4.

    Every planner on every WORLD file (and --generate'd world) for every budget, --runs seeded
    runs each, in the paper's tables; --json, --ompl-log and --plot keep them.

    \b
    Example:
      uavplan bench envs/A.yaml --planners baifr,bi-rrt-star --runs 30

    \b
    Exit codes:
      0  tables printed (failed runs are counted in them, not an error)
      2  bad input or usage (one line names the file, field or option)
      3  the --scheduler cannot be reached
      4  a bug in uavplan (one line; the traceback in a file, or --debug)
    """
    from uavplan.bench.ompl_log import write_ompl_logs
    from uavplan.bench.resume import run_resumable
    from uavplan.bench.runner import BenchConfig
    from uavplan.bench.tables import format_kind_summaries, format_tables, summarize
    from uavplan.world import load_world

    generated = _generated_worlds(generate, seed)
    if not worlds and not generated:
        raise InputError("bench: give world files, or --generate KIND:COUNT")
    chosen = _planner_names(planners)
    reference = _reference(against, chosen)
    budgets = _budgets(first_solution, iterations, time_s)
    from uavplan.run import parse_param_options, planner_parameters

    parameters = planner_parameters(params_file, parse_param_options(param or []))
    # Ordered pairs (min_step <= max_step) with each world's defaults, before any run.
    for world in [load_world(w) for w in worlds or ()] + [g.world for g in generated]:
        parameters.resolved(world)
    if scheduler is not None and workers is not None:
        raise InputError("--workers: not with --scheduler (the cluster's workers run the runs)")
    for option, target in (("--json", json_file), ("--ompl-log", ompl_log), ("--resume", resume)):
        if target is not None:
            _check_folder(option, target)
    if plot is not None:
        from uavplan.plot import check_figure_path

        check_figure_path(plot, "--plot")
    config = BenchConfig(
        worlds=tuple(str(w) for w in worlds or ()) + tuple(g.name for g in generated),
        planners=chosen,
        budgets=budgets,
        runs=runs,
        seed=seed,
        workers=workers if workers is not None else (os.cpu_count() or 1),
        params=parameters,
    )
    from uavplan.commands.plan import engine_option

    requested_engine = engine_option(engine)
    progress = _ProgressBar() if sys.stderr.isatty() else None
    try:
        with _executor(scheduler, config.workers) as executor:
            # After every check of the input: a first compile takes seconds.
            config = dataclasses.replace(config, engine=_bench_engine(requested_engine, chosen))
            result = run_resumable(
                config,
                resume,
                progress,
                worlds={g.name: g.world for g in generated},
                executor=executor,
            )
    finally:
        if progress is not None:
            progress.close()
    summary = summarize(result.records)
    typer.echo(format_tables(summary, reference))
    if generated and reference is not None:
        typer.echo(
            "\n\n" + format_kind_summaries(summary, {g.name: g.kind for g in generated}, reference)
        )
    ran = len(result.records) - result.resumed
    typer.echo(
        f"\n{ran} runs in {result.wall_s:.1f} s wall time on {result.executed_on}"
        + (f"; {result.resumed} more from {resume}" if result.resumed else "")
        + (f"; {result.retried} re-run after their worker was lost" if result.retried else "")
    )
    if json_file is not None:
        text = json.dumps([r.to_dict() for r in result.records], indent=1, allow_nan=False)
        _write("--json", json_file, text + "\n")
        typer.echo(f"wrote {json_file}")
    if ompl_log is not None:
        for written in write_ompl_logs(result, ompl_log):
            typer.echo(f"wrote {written}")
    if plot is not None:
        from uavplan.plot import bench_bar_chart

        bench_bar_chart(summary, plot)
        typer.echo(f"wrote {plot}")


def _executor(scheduler: str | None, workers: int) -> AbstractContextManager[RunExecutor]:
    """Local processes, or the Dask cluster of --scheduler (the optional extra)."""
    from uavplan.bench.runner import LocalRuns

    if scheduler is None:
        return nullcontext(LocalRuns(workers))
    try:
        from uavplan.bench.cluster import dask_runs
    except ModuleNotFoundError as missing:
        if missing.name not in ("dask", "distributed"):
            raise
        raise InputError(
            "--scheduler: needs Dask; install it with: pip install 'uavplan[cluster]'"
        ) from None
    return dask_runs(scheduler)


def _generated_worlds(text: str | None, seed: int) -> list:
    """The worlds of --generate KIND:COUNT,...: COUNT worlds of each KIND, world seeds SEED up."""
    if text is None:
        return []
    from uavplan.worldgen import check_kind, generate_world

    counts: dict[str, int] = {}
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        kind, _, count = part.partition(":")
        if not count.strip().isdigit() or int(count) < 1:
            raise InputError(
                f"--generate: {part!r}: give KIND:COUNT with COUNT >= 1, e.g. paper:20"
            )
        kind = kind.strip()
        try:
            check_kind(kind)
        except InputError as error:
            raise InputError(f"--generate: {error}".replace("KIND: ", "")) from None
        if kind in counts:
            raise InputError(f"--generate: kind {kind!r} is given twice")
        counts[kind] = int(count)
    if not counts:
        raise InputError("--generate: give at least one KIND:COUNT, e.g. paper:20")
    if seed < 0:
        raise InputError(f"--seed: must be >= 0 with --generate, got {seed}")
    return [generate_world(k, seed + i) for k, n in counts.items() for i in range(n)]


def _planner_names(text: str | None) -> tuple[str, ...]:
    if text is None:
        return MAIN_PRESETS
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    if not names:
        raise InputError("--planners: give at least one planner")
    return names


def _reference(against: str | None, planners: tuple[str, ...]) -> str | None:
    if against is None:
        return DEFAULT_AGAINST if DEFAULT_AGAINST in planners else None
    if against not in planners:
        raise InputError(
            f"--against: {against!r} is not among the planners run ({', '.join(planners)})"
        )
    return against


def _budgets(
    first_solution: bool, iterations: str | None, time_s: float | None
) -> tuple[BenchBudget, ...]:
    """--first-solution (the default), --iterations N,M,... or --time S; --time also caps."""
    from uavplan.bench.runner import BenchBudget
    from uavplan.run import make_budget

    counts = _iteration_list(iterations)
    if not first_solution and not counts and time_s is None:
        first_solution = True
    if first_solution:
        if not counts:
            return (BenchBudget.of(make_budget(None, time_s, True)),)
        return tuple(
            BenchBudget(make_budget(n, time_s, True), f"first solution within {n} iterations")
            for n in counts
        )
    if counts:
        return tuple(BenchBudget.of(make_budget(n, time_s, False)) for n in counts)
    return (BenchBudget.of(make_budget(None, time_s, False)),)


def _iteration_list(text: str | None) -> list[int]:
    if text is None:
        return []
    counts = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            count = int(part)
        except ValueError:
            raise InputError(f"--iterations: not a whole number: {part!r}") from None
        if count <= 0:
            raise InputError(f"--iterations: must be > 0, got {count}")
        counts.append(count)
    if not counts:
        raise InputError("--iterations: give at least one number, e.g. 100,200")
    if len(set(counts)) != len(counts):
        raise InputError(f"--iterations: a budget is given twice: {text}")
    return counts


def _bench_engine(requested: str, planners: tuple[str, ...]) -> str:
    """The engine of the planners that name none, its notice (if any) on stderr."""
    from uavplan.commands.plan import EngineProgress
    from uavplan.engines import EngineUnavailable, bench_engine

    try:
        choice = bench_engine(requested, planners, EngineProgress())
    except EngineUnavailable as error:
        raise InputError(f"--planners: a planner names the compiled engine, but {error}") from None
    if choice.notice:
        typer.echo(choice.notice, err=True)
    return choice.engine


def _check_folder(option: str, target: Path) -> None:
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{option}: {target}: no such folder {folder}")


def _write(option: str, target: Path, text: str) -> None:
    from uavplan.fileio import atomic_write_text

    try:
        atomic_write_text(target, text)
    except OSError as error:
        raise InputError(f"{option}: {target}: cannot write: {error.strerror}") from None


class _ProgressBar:
    """A one-line progress bar on stderr (only used when stderr is a terminal)."""

    WIDTH = 30

    def __init__(self) -> None:
        self._shown = False

    def __call__(self, done: int, total: int) -> None:
        filled = self.WIDTH * done // max(total, 1)
        bar = "#" * filled + "-" * (self.WIDTH - filled)
        typer.echo(f"\rbench [{bar}] {done}/{total} runs", err=True, nl=False)
        self._shown = True

    def close(self) -> None:
        if self._shown:
            typer.echo("\r\033[K", err=True, nl=False)

"""Run every planner on every world for every budget, many seeded runs each, over the cores.

A benchmark is a grid: worlds × budgets × planners × runs. Run ``i`` uses seed ``seed + i``
(the same seed for every planner, world and budget), so any run can be replayed alone with
``uavplan plan WORLD --planner P --seed S`` and the same budget options.

Runs are spread over worker processes (``concurrent.futures.ProcessPoolExecutor``) or, through
:mod:`uavplan.bench.cluster`, a Dask cluster. Every worker gets the same
:class:`WorkerPayload` (worlds as data, not paths), builds from it the worlds and each preset's
one-time :class:`Setup` once, warms each planner up on each world, and keeps that
:class:`WorkerContext` for every run it is handed; ``workers=1`` runs everything in the calling
process with the same context, so every path times the same thing and makes the same records.
The per-world segment checker is built before the first run too, so no run pays for another
run's set-up.

Times are wall-clock per run (``time.perf_counter`` inside the planner), so on a loaded machine
they are noisier with more workers than cores: compare planners within one benchmark.
"""

from __future__ import annotations

import math
import os
import platform
import socket
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Any, Protocol

from uavplan.engines import split_engine_label
from uavplan.errors import InputError
from uavplan.planning.planner import Setup, plan
from uavplan.planning.presets import PlannerParameters, get_preset
from uavplan.planning.problem import Budget
from uavplan.world import World, load_world, world_from_data

WARM_UP_SAMPLES = 20  # per world and planner, untimed, in every worker before its first run


@dataclass(frozen=True)
class BenchBudget:
    """One budget of a benchmark and the label its tables and logs use for it."""

    budget: Budget
    label: str

    @classmethod
    def of(cls, budget: Budget) -> BenchBudget:
        return cls(budget, budget_label(budget))

    @property
    def first_solution(self) -> bool:
        return self.budget.first_solution


def budget_label(budget: Budget) -> str:
    """ "first solution", "100 iterations" or "2 s" (the budget that is not a safety cap)."""
    if budget.first_solution:
        return "first solution"
    if budget.iterations is not None:
        return f"{budget.iterations} iterations"
    if budget.time_s is not None:
        return f"{budget.time_s:g} s"
    return "unbounded"


@dataclass(frozen=True)
class BenchConfig:
    """What to run. ``worlds`` are the worlds' keys: world-file paths as the user gave them, or
    the display names of worlds given as data (``run_bench(..., worlds=...)``)."""

    worlds: tuple[str, ...]
    planners: tuple[str, ...]
    budgets: tuple[BenchBudget, ...]
    runs: int = 30
    seed: int = 0
    workers: int = 1
    params: PlannerParameters = field(default_factory=PlannerParameters)
    # The engine of the planners whose label names none ("baifr@numpy" names one): "numpy" or
    # "compiled" ("auto" is resolved before a benchmark: uavplan.engines.bench_engine).
    engine: str = "numpy"

    def __post_init__(self) -> None:
        if not self.worlds:
            raise InputError("bench: give at least one world file")
        if not self.planners:
            raise InputError("--planners: give at least one planner")
        if len(set(self.planners)) != len(self.planners):
            raise InputError(f"--planners: a planner is named twice: {','.join(self.planners)}")
        for label in self.planners:
            try:
                name, _ = split_engine_label(label)
            except ValueError as error:
                raise InputError(str(error)) from None
            get_preset(name)  # an unknown name is an InputError naming the known ones
        if self.engine not in ("numpy", "compiled"):
            raise InputError(f"--engine: a benchmark runs numpy or compiled, not {self.engine!r}")
        if not self.budgets:
            raise InputError("bench: give at least one budget")
        if self.runs < 1:
            raise InputError(f"--runs: must be >= 1, got {self.runs}")
        if self.workers < 1:
            raise InputError(f"--workers: must be >= 1, got {self.workers}")

    @property
    def run_count(self) -> int:
        return len(self.worlds) * len(self.budgets) * len(self.planners) * self.runs

    @property
    def engines(self) -> dict[str, str]:
        """Each planner label's engine: the one it names, else ``engine``."""
        return {label: split_engine_label(label)[1] or self.engine for label in self.planners}


@dataclass(frozen=True)
class RunTask:
    """One run: which world, planner and budget, with which seed."""

    world: str
    planner: str
    budget_index: int
    run: int
    seed: int


# Version of a run record's JSON (`bench --json`, `--resume` files); records without one are 1.
BENCH_RECORD_SCHEMA = 1


@dataclass(frozen=True)
class RunRecord:
    """What one run measured. Lengths in metres, times in seconds.

    ``first_*`` describe the first path found (None when none was); ``length_m`` is the final
    path's length (None when the run failed), ``time_s`` and ``samples`` the whole run's.
    ``history`` is the best cost over the run: (samples, time_s, length_m) at each improvement.
    """

    world: str
    world_name: str
    planner: str
    seed: int
    run: int
    budget: str
    budget_iterations: int | None
    budget_time_s: float | None
    budget_first_solution: bool
    success: bool
    status: str
    first_time_s: float | None
    first_samples: int | None
    first_length_m: float | None
    length_m: float | None
    time_s: float
    samples: int
    nodes: int
    path_points: int
    history: tuple[tuple[int, float, float], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The JSON record (``bench --json`` writes a list of these)."""
        return {
            "schema": BENCH_RECORD_SCHEMA,
            "world": self.world,
            "world_name": self.world_name,
            "planner": self.planner,
            "seed": self.seed,
            "run": self.run,
            "budget": {
                "label": self.budget,
                "iterations": self.budget_iterations,
                "time_s": self.budget_time_s,
                "first_solution": self.budget_first_solution,
            },
            "success": self.success,
            "status": self.status,
            "first_time_s": self.first_time_s,
            "first_samples": self.first_samples,
            "first_length_m": self.first_length_m,
            "length_m": self.length_m,
            "time_s": self.time_s,
            "samples": self.samples,
            "nodes": self.nodes,
            "path_points": self.path_points,
            "history": [{"samples": s, "time_s": t, "length_m": c} for s, t, c in self.history],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunRecord:
        """The record :meth:`to_dict` made (KeyError or TypeError when it is not one)."""
        budget = data["budget"]
        fields = {k: v for k, v in data.items() if k not in ("schema", "budget", "history")}
        return cls(
            **fields,
            budget=budget["label"],
            budget_iterations=budget["iterations"],
            budget_time_s=budget["time_s"],
            budget_first_solution=budget["first_solution"],
            history=tuple((h["samples"], h["time_s"], h["length_m"]) for h in data["history"]),
        )

    @property
    def key(self) -> tuple[str, str, str, int]:
        """Which run of the benchmark this is: (world, budget, planner, run)."""
        return (self.world, self.budget, self.planner, self.run)


@dataclass(frozen=True)
class BenchResult:
    """Every run's record (ordered world, budget, planner, run) and how the benchmark ran."""

    config: BenchConfig
    records: tuple[RunRecord, ...]
    worlds: dict[str, World]  # by path, as loaded in the parent process
    started_at: str  # local time, ISO 8601
    wall_s: float
    hostname: str
    cpu_info: str
    resumed: int = 0  # records taken from a --resume file, not run again
    retried: int = 0  # runs sent again after the worker running them was lost
    executed_on: str = ""  # where the runs went, e.g. "2 workers"

    @property
    def world_names(self) -> dict[str, str]:
        """Each world's name (its ``name:``, else the file's stem), by path."""
        return {path: world.name or _stem(path) for path, world in self.worlds.items()}

    def records_for(self, world: str, budget: str, planner: str) -> list[RunRecord]:
        return [
            r
            for r in self.records
            if r.world == world and r.budget == budget and r.planner == planner
        ]


ProgressCallback = Callable[[int, int], None]  # (runs done, runs in all)
RecordCallback = Callable[[RunRecord], None]


class RunExecutor(Protocol):
    """Where the runs execute: this process, a local process pool or a Dask cluster.

    ``run`` yields each run's record as it finishes (in any order); every executor builds its
    workers from the same :class:`WorkerPayload` and runs each task through
    :meth:`WorkerContext.execute`, so the records do not depend on where they were made.
    """

    def run(self, payload: WorkerPayload, tasks: Sequence[RunTask]) -> Iterator[RunRecord]: ...

    def retried(self) -> int:
        """How many runs were sent again after the worker running them was lost."""
        ...

    def describe(self) -> str:
        """Where the runs went, for the line under the tables ("2 workers", ...)."""
        ...


def load_bench_worlds(
    config: BenchConfig, worlds: Mapping[str, World] | None = None
) -> dict[str, World]:
    """Each world of ``config`` by key: from ``worlds`` (worlds given as data, e.g. generated
    ones, under their display names) or else loaded from the file the key names."""
    given = dict(worlds or {})
    unknown = set(given) - set(config.worlds)
    if unknown:
        raise InputError(f"bench: worlds given that the benchmark does not name: {sorted(unknown)}")
    return {
        key: given[key] if key in given else load_world(key) for key in dict.fromkeys(config.worlds)
    }


def run_bench(
    config: BenchConfig,
    on_progress: ProgressCallback | None = None,
    *,
    worlds: Mapping[str, World] | None = None,
    executor: RunExecutor | None = None,
    finished: Sequence[RunRecord] = (),
    on_record: RecordCallback | None = None,
) -> BenchResult:
    """Run the whole grid of ``config``; report progress after every finished run.

    ``worlds``: worlds given as data by key (see :func:`load_bench_worlds`). ``executor``:
    where to run (default: ``config.workers`` local processes). ``finished``: records of runs
    already done (``--resume``): those runs are not run again and are part of the result.
    ``on_record`` sees every new record as it arrives, before the next one is awaited.
    """
    loaded = load_bench_worlds(config, worlds)  # fail early, before any worker starts
    tasks = _tasks(config)
    labels = [b.label for b in config.budgets]
    wanted = {_task_key(task, labels) for task in tasks}
    done_before = {r.key: r for r in finished if r.key in wanted}
    todo = [t for t in tasks if _task_key(t, labels) not in done_before]
    if executor is None:
        executor = LocalRuns(config.workers)
    started_at = datetime.now(timezone.utc).astimezone().isoformat(timespec="seconds")
    started = time.perf_counter()
    total = len(tasks)
    records = list(done_before.values())
    if on_progress is not None:
        on_progress(len(records), total)
    if todo:
        for record in executor.run(WorkerPayload.of(config, loaded), todo):
            records.append(record)
            if on_record is not None:
                on_record(record)
            if on_progress is not None:
                on_progress(len(records), total)
    worlds_order = {w: i for i, w in enumerate(loaded)}
    budgets_order = {label: i for i, label in enumerate(labels)}
    planners_order = {p: i for i, p in enumerate(config.planners)}
    records.sort(
        key=lambda r: (
            worlds_order[r.world],
            budgets_order[r.budget],
            planners_order[r.planner],
            r.run,
        )
    )
    return BenchResult(
        config=config,
        records=tuple(records),
        worlds=loaded,
        started_at=started_at,
        wall_s=time.perf_counter() - started,
        hostname=socket.gethostname() or "UNKNOWN",
        cpu_info=_cpu_info(),
        resumed=len(done_before),
        retried=executor.retried(),
        executed_on=executor.describe(),
    )


def _tasks(config: BenchConfig) -> list[RunTask]:
    labels = [b.label for b in config.budgets]
    if len(set(labels)) != len(labels):
        raise InputError(f"bench: a budget is given twice: {', '.join(labels)}")
    # Interleaved (run by run, every planner in turn) so that a change in the machine's load
    # during the benchmark falls on every planner alike; the records are sorted afterwards.
    return [
        RunTask(world, planner, budget_index, run, config.seed + run)
        for world in dict.fromkeys(config.worlds)
        for budget_index in range(len(config.budgets))
        for run in range(config.runs)
        for planner in config.planners
    ]


def _task_key(task: RunTask, labels: Sequence[str]) -> tuple[str, str, str, int]:
    """The task's identity as its record states it (:attr:`RunRecord.key`)."""
    return (task.world, labels[task.budget_index], task.planner, task.run)


@dataclass(frozen=True)
class WorkerPayload:
    """Everything a worker needs to run tasks, as plain data: worlds in the world-file format
    (not paths on the caller's disk), so it travels to other processes and other machines."""

    worlds: tuple[tuple[str, dict[str, Any]], ...]  # (key, World.to_dict())
    planners: tuple[str, ...]
    params: PlannerParameters
    budgets: tuple[BenchBudget, ...]
    engines: tuple[str, ...] = ()  # each planner's engine (BenchConfig.engines); () all numpy

    @classmethod
    def of(cls, config: BenchConfig, worlds: Mapping[str, World]) -> WorkerPayload:
        data = tuple((key, world.to_dict()) for key, world in worlds.items())
        engines = tuple(config.engines[label] for label in config.planners)
        return cls(data, config.planners, config.params, config.budgets, engines)

    def build(self) -> WorkerContext:
        """Parse the worlds and warm every planner up on each (once per worker)."""
        worlds = {key: world_from_data(data, source=key) for key, data in self.worlds}
        engines = dict(zip(self.planners, self.engines or ("numpy",) * len(self.planners)))
        return WorkerContext.build(worlds, self.planners, self.params, self.budgets, engines)


@dataclass(frozen=True)
class WorkerContext:
    """What a worker keeps between runs: the worlds, each preset's Setup, the parameters."""

    worlds: dict[str, World]
    setups: dict[str, Setup]  # by planner label
    params: PlannerParameters
    budgets: tuple[BenchBudget, ...]
    # Each world of each engine, by (key, engine), and each planner label's engine.
    engine_worlds: dict[tuple[str, str], World] = field(default_factory=dict)
    engines: dict[str, str] = field(default_factory=dict)

    @classmethod
    def build(
        cls,
        worlds: dict[str, World],
        planners: Sequence[str],
        params: PlannerParameters,
        budgets: tuple[BenchBudget, ...],
        engines: Mapping[str, str] | None = None,
    ) -> WorkerContext:
        engines = {label: (engines or {}).get(label, "numpy") for label in planners}
        if "compiled" in engines.values():
            from uavplan.engines import load_compiled

            load_compiled(worlds=worlds.values())  # compiled or loaded before any timed run
        setups = {label: Setup.for_preset(_preset(label)) for label in planners}
        engine_worlds = {
            (key, engine): world.with_engine(engine)
            for key, world in worlds.items()
            for engine in sorted(set(engines.values()))
        }
        # Warm up: build each world's segment checker and run each planner a few samples, so
        # the first timed run pays for no lazy set-up (imports, caches) the others do not.
        warm_up = Budget(iterations=WARM_UP_SAMPLES, time_s=1.0, first_solution=False)
        for (_key, engine), world in engine_worlds.items():
            world.segment_checker  # noqa: B018 - built now, not inside the first timed run
            for label in planners:
                if engines[label] == engine:
                    plan(world, _preset(label), params, warm_up, 0, setups[label])
        return cls(worlds, setups, params, budgets, engine_worlds, engines)

    def world_for(self, key: str, planner: str) -> World:
        """The world ``key`` in the engine of the planner labelled ``planner``."""
        engine = self.engines.get(planner, "numpy")
        return self.engine_worlds.get((key, engine)) or self.worlds[key].with_engine(engine)

    def execute(self, task: RunTask) -> RunRecord:
        """Run one task: the one per-run function of every executor."""
        world = self.world_for(task.world, task.planner)
        bench_budget = self.budgets[task.budget_index]
        budget = bench_budget.budget
        common = {
            "world": task.world,
            "world_name": world.name or _stem(task.world),
            "planner": task.planner,
            "seed": task.seed,
            "run": task.run,
            "budget": bench_budget.label,
            "budget_iterations": budget.iterations,
            "budget_time_s": budget.time_s,
            "budget_first_solution": budget.first_solution,
        }
        started = time.perf_counter()
        try:
            preset = _preset(task.planner)
            result, _ = plan(
                world, preset, self.params, budget, task.seed, self.setups[task.planner]
            )
        except Exception as error:  # noqa: BLE001 - a run that fails is a failed run, not a crash
            return RunRecord(
                **common,
                success=False,
                status=f"error: {type(error).__name__}: {error}",
                first_time_s=None,
                first_samples=None,
                first_length_m=None,
                length_m=None,
                time_s=time.perf_counter() - started,
                samples=0,
                nodes=0,
                path_points=0,
            )
        first = result.first_solution
        return RunRecord(
            **common,
            success=result.solved,
            status=result.status.value,
            first_time_s=None if first is None else first.time_s,
            first_samples=None if first is None else first.samples,
            first_length_m=None if first is None else first.length_m,
            length_m=result.length_m if result.solved and math.isfinite(result.length_m) else None,
            time_s=result.time_s,
            samples=result.samples,
            nodes=result.nodes,
            path_points=0 if result.path is None else len(result.path),
            history=tuple((int(s), float(t), float(c)) for s, t, c in result.history),
        )


@dataclass(frozen=True)
class LocalRuns:
    """Runs on this machine: in the calling process (``workers == 1``) or a process pool."""

    workers: int

    def run(self, payload: WorkerPayload, tasks: Sequence[RunTask]) -> Iterator[RunRecord]:
        if self.workers == 1:
            context = payload.build()
            for task in tasks:
                yield context.execute(task)
            return
        with ProcessPoolExecutor(
            max_workers=min(self.workers, len(tasks)),
            initializer=_initialise_worker,
            initargs=(payload,),
        ) as pool:
            pending: set[Future[RunRecord]] = {pool.submit(_execute_in_worker, t) for t in tasks}
            try:
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for future in finished:
                        yield future.result()
            finally:  # interrupted (or the consumer stopped): drop what has not started
                for future in pending:
                    future.cancel()

    def retried(self) -> int:
        return 0  # a process pool re-runs nothing: a dead pool process breaks the benchmark

    def describe(self) -> str:
        return f"{self.workers} worker{'s' if self.workers != 1 else ''}"


# The one piece of module state: the context of *this worker process*, set once by the pool's
# initializer (in the worker, never in the parent) and read by every run the worker executes.
# A process pool offers no other place to keep per-process set-up between tasks.
_worker_context: WorkerContext | None = None


def _initialise_worker(payload: WorkerPayload) -> None:
    global _worker_context
    _worker_context = payload.build()


def _execute_in_worker(task: RunTask) -> RunRecord:
    if _worker_context is None:  # pragma: no cover - the initializer always runs first
        raise RuntimeError("benchmark worker used before its initializer ran")
    return _worker_context.execute(task)


def _preset(label: str):
    """The preset of a planner label ("baifr", "baifr@compiled")."""
    return get_preset(split_engine_label(label)[0])


def _stem(path: str) -> str:
    name = os.path.basename(path)
    return name.rsplit(".", 1)[0] if "." in name else name


def _cpu_info() -> str:
    processor = platform.processor() or platform.machine() or "unknown processor"
    return (
        f"{processor}, {os.cpu_count() or 1} logical cores; "
        f"{platform.system()} {platform.release()}; Python {platform.python_version()}"
    )

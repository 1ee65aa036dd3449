"""``bench --resume FILE``: every finished run's record appended to FILE as it arrives, so a
benchmark that was stopped can be completed by running the same command again.

FILE is JSON lines: a header naming the benchmark (what decides the records: worlds, planners,
budgets, runs, seed, parameters; not where the runs went), then one record per line, each as
``RunRecord.to_dict`` writes it, flushed as soon as it is written. Reading it back takes the
records of the runs done and drops a last line cut short by the interruption; a header of
another benchmark is an error, never a silent mix of two benchmarks' records.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from uavplan.bench.runner import (
    BenchConfig,
    BenchResult,
    ProgressCallback,
    RunExecutor,
    RunRecord,
    load_bench_worlds,
    run_bench,
)
from uavplan.errors import InputError
from uavplan.world import World

FORMAT = "uavplan bench resume 1"


def run_resumable(
    config: BenchConfig,
    path: str | os.PathLike[str] | None,
    on_progress: ProgressCallback | None = None,
    *,
    worlds: Mapping[str, World] | None = None,
    executor: RunExecutor | None = None,
) -> BenchResult:
    """:func:`run_bench`, keeping every record in ``path`` (None: no file) and running only
    the runs the file does not hold yet."""
    if path is None:
        return run_bench(config, on_progress, worlds=worlds, executor=executor)
    loaded = load_bench_worlds(config, worlds)
    header = {"format": FORMAT, "benchmark": benchmark_identity(config, loaded)}
    finished, stream = open_log(Path(path), header)
    with stream:

        def keep(record: RunRecord) -> None:
            stream.write(json.dumps(record.to_dict(), allow_nan=False) + "\n")
            stream.flush()

        return run_bench(
            config,
            on_progress,
            worlds=loaded,
            executor=executor,
            finished=finished,
            on_record=keep,
        )


def benchmark_identity(config: BenchConfig, worlds: Mapping[str, World]) -> dict[str, Any]:
    """What the records depend on, as JSON data; worlds by their content, not their file."""
    return {
        "worlds": [
            {"key": key, "sha256": _digest(world.to_dict())} for key, world in worlds.items()
        ],
        "planners": list(config.planners),
        # Times depend on the engine (the answers do not): a file holds one engine's runs.
        "engines": config.engines,
        "budgets": [{"label": b.label, **dataclasses.asdict(b.budget)} for b in config.budgets],
        "runs": config.runs,
        "seed": config.seed,
        "params": dataclasses.asdict(config.params),
    }


def open_log(path: Path, header: dict[str, Any]) -> tuple[list[RunRecord], IO[str]]:
    """The records already in ``path`` and the file open for appending more (made, with the
    header, when it does not exist or is empty)."""
    where = f"--resume: {path}"
    try:
        data = path.read_bytes() if path.exists() else b""
    except OSError as error:
        raise InputError(f"{where}: cannot read: {error.strerror or error}") from None
    records: list[RunRecord] = []
    if data.strip():
        complete = data[: data.rfind(b"\n") + 1]  # a last line without its newline was cut
        lines = complete.decode("utf-8", errors="replace").splitlines()
        if not lines:
            raise InputError(f"{where}: not a bench --resume file (no complete first line)")
        _check_header(where, lines[0], header)
        for number, line in enumerate(lines[1:], start=2):
            records.append(_record(where, number, line))
        _truncate(path, where, len(complete))
    try:
        stream = path.open("a" if records or data.strip() else "w", encoding="utf-8")
    except OSError as error:
        raise InputError(f"{where}: cannot write: {error.strerror or error}") from None
    if not data.strip():
        stream.write(json.dumps(header) + "\n")
        stream.flush()
    return records, stream


def _check_header(where: str, line: str, header: dict[str, Any]) -> None:
    try:
        found = json.loads(line)
    except json.JSONDecodeError:
        found = None
    if not isinstance(found, dict) or found.get("format") != FORMAT:
        raise InputError(f"{where}: not a bench --resume file (line 1 is not its header)")
    theirs = found.get("benchmark", {})
    ours = json.loads(json.dumps(header["benchmark"]))  # as it reads back from a file
    differing = [name for name in ours if theirs.get(name) != ours[name]]
    if differing:
        raise InputError(
            f"{where}: written by another benchmark ({', '.join(differing)} differ); "
            "give the same arguments, or another file"
        )


def _record(where: str, number: int, line: str) -> RunRecord:
    try:
        return RunRecord.from_dict(json.loads(line))
    except (json.JSONDecodeError, KeyError, TypeError, AttributeError):
        raise InputError(f"{where}: line {number}: not a run record") from None


def _truncate(path: Path, where: str, size: int) -> None:
    """Drop a cut-off last line, so the next record starts a line of its own."""
    if path.stat().st_size == size:
        return
    try:
        with path.open("r+b") as stream:
            stream.truncate(size)
    except OSError as error:
        raise InputError(f"{where}: cannot write: {error.strerror or error}") from None


def _digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode("utf-8")).hexdigest()

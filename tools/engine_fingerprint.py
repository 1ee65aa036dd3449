"""Fingerprint the planners' results by seed, to prove an engine change bit-identical.

    python tools/engine_fingerprint.py dump OUT.json [--runs N] [--planners a,b]
        [--engine numpy|compiled] [WORLD.yaml ...]
    python tools/engine_fingerprint.py diff BEFORE.json AFTER.json

``dump`` runs every preset on every world (default: envs/A, B, C and envs/paper-like/*) at
``--first-solution`` and ``--iterations 500``, seeds 0..N-1, through ``uavplan bench``'s own
runner (so the records are the bench JSON records), and writes each record with its times
removed plus SHA-256 digests of the exact bytes of the returned path and of every tree's
edges. ``--engine`` runs every world in that engine (default numpy): a dump of each engine,
diffed, checks that the compiled engine gives the numpy engine's results. ``diff`` prints every record that differs and exits 1 if any does. Run the old code with
``PYTHONPATH=<checkout of the old commit>`` to dump the "before" file.
"""

from __future__ import annotations

import glob
import hashlib
import json
import sys
from pathlib import Path

from uavplan.bench.runner import BenchBudget, RunTask, WorkerContext
from uavplan.planning.planner import plan
from uavplan.planning.presets import PRESETS, PlannerParameters, get_preset
from uavplan.run import make_budget
from uavplan.world import load_world

ROOT = Path(__file__).resolve().parent.parent


def _digest(array) -> str | None:
    return None if array is None else hashlib.sha256(array.tobytes()).hexdigest()[:16]


def dump(
    out: str, worlds: list[str], runs: int, planners: tuple[str, ...], engine: str = "numpy"
) -> None:
    budgets = (
        BenchBudget.of(make_budget(None, None, True)),
        BenchBudget.of(make_budget(500, None, False)),
    )
    params = PlannerParameters()
    loaded = {path: load_world(path).with_engine(engine) for path in worlds}
    context = WorkerContext.build(loaded, planners, params, budgets)
    records = []
    for path in worlds:
        for index, bench_budget in enumerate(budgets):
            for planner in planners:
                for run in range(runs):
                    task = RunTask(path, planner, index, run, run)
                    record = context.execute(task).to_dict()
                    # Replay the run for the bytes of its path and trees (the record has none).
                    result, _ = plan(
                        loaded[path],
                        get_preset(planner),
                        params,
                        bench_budget.budget,
                        run,
                        context.setups[planner],
                    )
                    record.pop("time_s")
                    record.pop("first_time_s")
                    for step in record["history"]:
                        step.pop("time_s")
                    record["path_sha"] = _digest(result.path)
                    record["trees_sha"] = [[n, _digest(e)] for n, e in result.trees]
                    record["replay_samples"] = result.samples
                    records.append(record)
        print(f"{path}: done", file=sys.stderr)
    Path(out).write_text(json.dumps(records, indent=0) + "\n")
    print(f"{len(records)} records to {out}", file=sys.stderr)


def diff(before: str, after: str) -> int:
    a = json.loads(Path(before).read_text())
    b = json.loads(Path(after).read_text())
    key = lambda r: (r["world"], r["budget"]["label"], r["planner"], r["seed"])  # noqa: E731
    old = {key(r): r for r in a}
    new = {key(r): r for r in b}
    bad = capped = 0
    for k in sorted(set(old) | set(new), key=str):
        # A run stopped by the time cap is not reproducible (its replay drew another count).
        if any(r and r["samples"] != r["replay_samples"] for r in (old.get(k), new.get(k))):
            capped += 1
            print("time-capped, not compared:", k)
            continue
        if old.get(k) != new.get(k):
            bad += 1
            if bad <= 20:
                print("DIFFERS:", k)
    print(f"{len(old)} before, {len(new)} after, {capped} time-capped, {bad} differ")
    return 1 if bad else 0


def main(argv: list[str]) -> int:
    if argv[:1] == ["diff"]:
        return diff(argv[1], argv[2])
    if argv[:1] != ["dump"]:
        print(__doc__)
        return 2
    out, rest = argv[1], argv[2:]
    runs, planners, engine = 3, tuple(PRESETS), "numpy"
    while rest[:1] in (["--runs"], ["--planners"], ["--engine"]):
        if rest[0] == "--runs":
            runs = int(rest[1])
        elif rest[0] == "--engine":
            engine = rest[1]
        else:
            planners = tuple(rest[1].split(","))
        rest = rest[2:]
    worlds = rest or [str(ROOT / "envs" / f"{name}.yaml") for name in ("A", "B", "C")] + sorted(
        glob.glob(str(ROOT / "envs" / "paper-like" / "*.yaml"))
    )
    dump(out, worlds, runs, planners, engine)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

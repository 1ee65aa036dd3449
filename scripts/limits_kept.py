"""Do the waypoints keep the yaw, climb and descent limits wherever the planner's path does?

    python scripts/limits_kept.py --worlds 300 --first-seed 25000 --out limits.jsonl
    python scripts/limits_kept.py --summarize limits.jsonl      # the table of a saved run
    python scripts/limits_kept.py --compare before.jsonl after.jsonl

Plans one generated world per seed (uavplan.worldgen; the kinds taken in turn, world seed and
planner seed both the seed) with the given limits and the planner's first path, runs the
post-processing and the mission build (uavplan.run.plan_mission), and records per world: was a
path found, does the raw path keep the limits, do the waypoints, and would ``--strict`` refuse
the mission. Prints one summary line per kind and a total. Runs against any checkout that has
``uavplan.run.plan_mission`` (the before and after of issue 25 alike): the verdict is taken
from the waypoints' constraint report, as ``plan --strict`` takes it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter

from uavplan.kinematics import path_within
from uavplan.polyline import drop_repeated_points
from uavplan.run import RunSettings, plan_mission
from uavplan.settings import RunChoices
from uavplan.worldgen import KINDS, generate_world


def run_one(kind: str, seed: int, planner: str, limits: dict[str, float]) -> dict:
    world = generate_world(kind, seed).world
    choices = RunChoices(planner=planner, seed=seed, first_solution=True, params=limits)
    settings = RunSettings.resolve(overrides=choices)
    started = time.perf_counter()
    run = plan_mission(world, settings)
    record = {"kind": kind, "seed": seed, "solved": run.solved, "time_s": None}
    record["time_s"] = time.perf_counter() - started
    if run.stages is None:
        return record
    # Judged without repeated points: a zero-length leg has no heading, and would hide the turn
    # between the legs on either side of it.
    raw = drop_repeated_points(run.stages.raw_path)
    record["raw_keeps"] = bool(path_within(raw, settings.postprocess.limits))
    report = run.stages.report
    record["waypoints_keep"] = report.ok
    record["violations"] = [v.to_dict() for v in report.violations]
    record["notes"] = list(run.stages.notes)
    return record


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=300)
    parser.add_argument("--first-seed", type=int, default=25000)
    parser.add_argument("--planner", default="baifr")
    parser.add_argument("--yaw", type=float, default=45.0)
    parser.add_argument("--pitch", type=float, default=30.0, help="climb and descent limit")
    parser.add_argument("--out", default=None, help="JSON lines, one world each")
    parser.add_argument(
        "--summarize", default=None, metavar="FILE", help="only summarize a saved --out file"
    )
    parser.add_argument(
        "--compare",
        nargs=2,
        default=None,
        metavar=("BEFORE", "AFTER"),
        help="compare two saved --out files of the same worlds",
    )
    args = parser.parse_args(argv)
    if args.summarize is not None:
        summarize(read_records(args.summarize), sys.stdout)
        return
    if args.compare is not None:
        compare(read_records(args.compare[0]), read_records(args.compare[1]), sys.stdout)
        return
    limits = {"max_yaw_deg": args.yaw, "max_climb_deg": args.pitch, "max_descent_deg": args.pitch}
    kinds = list(KINDS)
    out = open(args.out, "w", encoding="utf-8") if args.out else None
    records = []
    for i in range(args.worlds):
        record = run_one(kinds[i % len(kinds)], args.first_seed + i, args.planner, limits)
        records.append(record)
        if out is not None:
            out.write(json.dumps(record) + "\n")
            out.flush()
    summarize(records, sys.stdout)


def read_records(path: str) -> list[dict]:
    with open(path, encoding="utf-8") as saved:
        return [json.loads(line) for line in saved]


def compare(before: list[dict], after: list[dict], stream) -> None:
    """On the worlds both runs solved with a raw path that keeps the limits: how many each
    refused; and how many of the after run's plans carry a limit repair note."""
    by_world = {(r["kind"], r["seed"]): r for r in before}
    both = [
        (by_world[key], r)
        for r in after
        if (key := (r["kind"], r["seed"])) in by_world
        and r["solved"]
        and by_world[key]["solved"]
        and r["raw_keeps"]
        and by_world[key]["raw_keeps"]
    ]
    refused = [sum(not pair[side]["waypoints_keep"] for pair in both) for side in (0, 1)]
    repaired = sum(
        any("broke the" in note or "put back" in note for note in r.get("notes", ())) for r in after
    )
    stream.write(
        f"worlds both solved, raw path keeping the limits: {len(both)}; refused before "
        f"{refused[0]}, after {refused[1]}; after-run plans with a limit repair note: "
        f"{repaired}\n"
    )


def summarize(records: list[dict], stream) -> None:
    """Per kind: worlds, solved, raw path within the limits, and of those, refused by --strict."""
    rows: dict[str, Counter] = {}
    for record in records:
        for key in (record["kind"], "all"):
            row = rows.setdefault(key, Counter())
            row["worlds"] += 1
            row["solved"] += record["solved"]
            if record["solved"]:
                row["raw_keeps"] += record["raw_keeps"]
                row["refused"] += not record["waypoints_keep"]
                row["refused_raw_keeps"] += record["raw_keeps"] and not record["waypoints_keep"]
    stream.write("kind      worlds solved raw-keeps refused refused-though-raw-keeps\n")
    for key, row in sorted(rows.items(), key=lambda item: item[0] == "all"):
        stream.write(
            f"{key:<9} {row['worlds']:>6} {row['solved']:>6} {row['raw_keeps']:>9} "
            f"{row['refused']:>7} {row['refused_raw_keeps']:>24}\n"
        )


if __name__ == "__main__":
    main()

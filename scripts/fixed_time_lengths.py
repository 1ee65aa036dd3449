"""Fixed-time path lengths per world kind, from the JSON records of ``uavplan bench --json``.

    python scripts/fixed_time_lengths.py RECORDS.json [--planner baifr]

For each kind (a generated world's name less its seed, ``city-17003`` → ``city``) and budget,
prints every planner's mean final length over its solved runs and how many runs it left
unsolved; the worlds on which ``--planner``'s mean (the bench tables' per-world average) is the
lowest of all planners that solved the world at least once; and, because a planner that solves
only the easy runs has a short mean over them, each other planner's mean length over the runs
that both it and ``--planner`` solved (the same world and run, so the same seed), as a ratio to
``--planner``'s over those runs.
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import defaultdict

from uavplan.bench.runner import RunRecord
from uavplan.bench.tables import summarize


def _kind(world_name: str) -> str:
    stem, _, seed = world_name.rpartition("-")
    return stem if stem and seed.isdigit() else world_name


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("records")
    parser.add_argument("--planner", default="baifr")
    args = parser.parse_args()
    with open(args.records, encoding="utf-8") as handle:
        records = [RunRecord.from_dict(item) for item in json.load(handle)]
    summary = summarize(records)
    if args.planner not in summary.planners:
        raise SystemExit(f"{args.records}: no records of planner {args.planner!r}")
    names = {r.world: r.world_name for r in records}
    worlds_of: dict[str, list[str]] = defaultdict(list)
    for world in summary.worlds:
        worlds_of[_kind(names[world])].append(world)
    for budget in summary.budgets:
        # (world, planner, run) → final length, None where the run found no path.
        lengths = {(r.world, r.planner, r.run): r.length_m for r in records if r.budget == budget}
        for kind, worlds in sorted(worlds_of.items()):
            print(f"{kind} ({len(worlds)} worlds), {budget}")
            for planner in summary.planners:
                runs = [v for (w, p, _), v in lengths.items() if p == planner and w in worlds]
                solved = [v for v in runs if v is not None]
                mean = f"{statistics.mean(solved):.3f} m" if solved else "none solved"
                print(
                    f"  {planner:24s} {mean:>12s}  {len(runs) - len(solved)} of {len(runs)} unsolved"
                )
            lowest = 0
            for world in worlds:
                means = {
                    row.planner: row.length_m.average
                    for row in summary.rows_for(world, budget)
                    if row.length_m is not None
                }
                lowest += args.planner in means and means[args.planner] <= min(means.values())
            print(f"  {args.planner}'s mean is the lowest on {lowest} of {len(worlds)} worlds")
            for planner in summary.planners:
                if planner == args.planner:
                    continue
                pairs = [
                    (lengths[(w, args.planner, k)], v)
                    for (w, p, k), v in lengths.items()
                    if p == planner
                    and w in worlds
                    and v is not None
                    and lengths.get((w, args.planner, k)) is not None
                ]
                if pairs:
                    ratio = statistics.mean(v for _, v in pairs) / statistics.mean(
                        m for m, _ in pairs
                    )
                    print(
                        f"  {planner} over the {len(pairs)} runs both solved: "
                        f"{ratio:.4f} of {args.planner}'s"
                    )


if __name__ == "__main__":
    main()

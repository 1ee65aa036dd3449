"""The bundled real extract (envs/helsinki/helsinki.yaml, OSM buildings of central Helsinki):
does every preset solve the crossing, and baifr's first-path time against bi-rrt-star's
(issue 22: every uavplan preset and ompl:RRTConnect solve it; baifr's first-path time at most
0.5x bi-rrt-star's, median of 30 runs).

    python scripts/helsinki_presets.py [--seed 22000] [--runs 30]

Part 1: every preset of ``uavplan planners`` that is uavplan's own, and ompl:RRTConnect, once
each with seed SEED, to its first path (``--first-solution``): solved or not, first-path time
and length. Part 2: baifr and bi-rrt-star, RUNS runs each with seeds SEED..SEED+RUNS-1, the
runs interleaved so a change in the machine's load falls on both: the median first-path
time, and the ratio of the medians. Prints the load average first.
"""

from __future__ import annotations

import argparse
import os
import statistics
from pathlib import Path

from uavplan.planning.presets import PRESETS
from uavplan.run import RunSettings, plan_mission
from uavplan.settings import RunChoices
from uavplan.world import load_world

WORLD = Path(__file__).resolve().parent.parent / "envs" / "helsinki" / "helsinki.yaml"


def first_path(world, planner: str, seed: int) -> tuple[bool, float, float]:
    """(solved, first-path seconds, first-path metres) of one run."""
    settings = RunSettings.resolve(
        overrides=RunChoices(planner=planner, seed=seed, first_solution=True)
    )
    result = plan_mission(world, settings).result
    first = result.first_solution
    if first is None:
        return False, result.time_s, float("nan")
    return True, first.time_s, first.length_m


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=22000)
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--skip-presets", action="store_true", help="Part 2 only.")
    args = parser.parse_args()
    print("load average " + " ".join(f"{v:.2f}" for v in os.getloadavg()))
    world = load_world(WORLD)
    print(f"{WORLD.name}: {len(world.prisms)} buildings, scale {world.scale:.0f} m")
    if not args.skip_presets:
        names = [n for n in PRESETS if not n.startswith("ompl:")] + ["ompl:RRTConnect"]
        solved = 0
        for name in names:
            ok, seconds, metres = first_path(world, name, args.seed)
            solved += ok
            state = "solved" if ok else "NOT SOLVED"
            print(f"{name:<26} {state:<10} first path {seconds * 1e3:8.1f} ms {metres:8.1f} m")
        print(f"{solved} of {len(names)} presets solved the crossing (seed {args.seed})")
    times: dict[str, list[float]] = {"baifr": [], "bi-rrt-star": []}
    for run in range(args.runs):
        for name in times:
            ok, seconds, _ = first_path(world, name, args.seed + run)
            times[name].append(seconds if ok else float("inf"))
    medians = {name: statistics.median(values) for name, values in times.items()}
    for name, values in times.items():
        unsolved = sum(v == float("inf") for v in values)
        print(f"{name:<12} median first-path time {medians[name] * 1e3:.1f} ms over {args.runs} "
              f"runs (seeds {args.seed}..{args.seed + args.runs - 1}), {unsolved} unsolved")  # fmt: skip
    print(f"baifr / bi-rrt-star: {medians['baifr'] / medians['bi-rrt-star']:.2f}")


if __name__ == "__main__":
    main()

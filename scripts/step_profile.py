"""Where a growth step's time goes: cProfile of baifr on generated worlds, by part of the step.

    python scripts/step_profile.py [--kind city] [--worlds 3] [--seed 24200] [--runs 3]
        [--iterations 400] [--planner baifr] [--engine numpy|compiled]

Each world is planned ``--runs`` times (planner seeds 0, 1, ...) with ``--iterations`` samples
after an untimed warm-up; the profile splits the search loop (``Search.run``) into the parts it
calls, and the growth step (``Search.grow``), choose-parent (``Search._insert``) and the links
(``Search._link``) into theirs: each part's time as called from there (cProfile's cumulative
time per caller), in µs per sample and as a share of the loop. "own code" is the Python of the
function itself, between its calls. cProfile's own overhead inflates many small calls, so the
shares are a map of the step, not a benchmark (``uavplan bench`` times runs).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

from uavplan.planning.planner import Setup, plan
from uavplan.planning.presets import PlannerParameters, get_preset
from uavplan.planning.problem import Budget
from uavplan.worldgen import generate_world

# (function name, file suffix) of the parts this script splits, in the order printed.
SPLIT = (
    ("run", "planning/search.py"),
    ("grow", "planning/search.py"),
    ("_propose", "planning/search.py"),
    ("_insert", "planning/search.py"),
    ("_link", "planning/search.py"),
)


def _key_name(key: tuple) -> str:
    filename, line, name = key
    module = filename.rsplit("uavplan/", 1)[-1].removesuffix(".py").replace("/", ".")
    return f"{module}.{name}" if "uavplan/" in filename else name


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", default="city")
    parser.add_argument("--worlds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=24_200)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--iterations", type=int, default=400)
    parser.add_argument("--planner", default="baifr")
    parser.add_argument("--engine", choices=("numpy", "compiled"), default="compiled")
    args = parser.parse_args()
    worlds = [
        generate_world(args.kind, args.seed + i).world.with_engine(args.engine)
        for i in range(args.worlds)
    ]
    if args.engine == "compiled":
        from uavplan.engines import load_compiled

        load_compiled(worlds=worlds)
    preset, params = get_preset(args.planner), PlannerParameters()
    setup = Setup.for_preset(preset)
    for world in worlds:  # untimed: lazy set-up, first calls
        plan(world, preset, params, Budget(iterations=20), 0, setup)
    profile = cProfile.Profile()
    samples = 0
    profile.enable()
    for world in worlds:
        for seed in range(args.runs):
            result, _ = plan(world, preset, params, Budget(iterations=args.iterations), seed, setup)
            samples += result.samples
    profile.disable()
    stats = pstats.Stats(profile).stats
    keys = {
        name: next(k for k in stats if k[2] == name and k[0].endswith(suffix))
        for name, suffix in SPLIT
        if any(k[2] == name and k[0].endswith(suffix) for k in stats)
    }
    loop = stats[keys["run"]][3]
    print(
        f"{args.planner}, {args.engine} engine, {args.worlds} {args.kind} worlds (seeds "
        f"{args.seed}-{args.seed + args.worlds - 1}) x {args.runs} runs x {args.iterations} "
        f"samples: {samples} samples, {1e6 * loop / samples:.0f} µs per sample under cProfile"
    )
    for key in keys.values():
        total = stats[key][3]
        parts = [
            (stats[callee][4][key][3], _key_name(callee))
            for callee in stats
            if key in stats[callee][4]
        ]
        parts.append((stats[key][2], "own code"))
        print(f"\n{_key_name(key)}: {1e6 * total / samples:.0f} µs per sample")
        print(f"  {'part':<48} {'µs/sample':>10} {'share of the loop':>18}")
        for seconds, label in sorted(parts, reverse=True):
            if seconds / loop < 0.005:
                continue
            print(f"  {label:<48} {1e6 * seconds / samples:>10.1f} {100 * seconds / loop:>17.1f}%")


if __name__ == "__main__":
    main()

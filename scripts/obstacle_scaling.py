"""Cost of a sample against the number of obstacles (issue 11's target: 1,000 obstacles cost
at most 3× what 10 do, same kind, same scale).

    python scripts/obstacle_scaling.py [--runs 5] [--iterations 500] [--planners baifr,bi-rrt-star]
        [--kind mixed|prism] [--seed 0]

Worlds: a 100 m cube, start (5, 5, 5), goal (95, 95, 95), a sphere of radius 10 m at the centre
(so the straight line is blocked and every run samples), and N = 10, 100, 1,000 obstacles of
1-2.5 m drawn uniformly with ``--seed``, none covering the start or the goal: spheres, capped
cylinders and boxes in turn (``mixed``), or prisms (``prism``: rotated rectangles, L shapes
and square courtyards, half size 1-2.5 m, as tall as wide). Each planner runs ``--iterations`` samples per seed through
the planner (no output files); printed: median CPU µs per sample (process time / samples) over
the runs, and the ratio of 1,000 to 10 obstacles. Runs are interleaved across the worlds.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from uavplan.planning.planner import Setup, plan
from uavplan.planning.presets import PlannerParameters, get_preset
from uavplan.planning.problem import Budget
from uavplan.world import world_from_data

COUNTS = (10, 100, 1000)


def _prism(rng, centre, size: float) -> dict:
    """A rotated rectangle, L shape or courtyard of half size ``size`` around ``centre``."""
    shape = int(rng.integers(3))
    unit = {
        0: [[-1, -0.6], [1, -0.6], [1, 0.6], [-1, 0.6]],
        1: [[-1, -1], [1, -1], [1, -0.2], [-0.2, -0.2], [-0.2, 1], [-1, 1]],
        2: [[-1, -1], [1, -1], [1, 1], [-1, 1]],
    }[shape]
    angle = float(rng.uniform(0, 2 * np.pi))
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])

    def place(ring):
        return np.round(np.asarray(ring, float) @ turn.T * size + centre[:2], 3).tolist()

    body = {
        "footprint": place(unit),
        "z_min": round(float(centre[2]) - size, 3),
        "z_max": round(float(centre[2]) + size, 3),
    }
    if shape == 2:
        body["holes"] = [place([[-0.5, -0.5], [-0.5, 0.5], [0.5, 0.5], [0.5, -0.5]])]
    return {"prism": body}


def world_with(count: int, kind: str = "mixed", seed: int = 0):
    rng = np.random.default_rng(seed)
    start, goal = np.array([5.0, 5, 5]), np.array([95.0, 95, 95])
    obstacles = [{"sphere": {"center": [50.0, 50, 50], "radius": 10.0}}]
    while len(obstacles) < count + 1:
        centre = rng.uniform(0, 100, 3)
        size = float(rng.uniform(1.0, 2.5))
        if min(np.linalg.norm(centre - start), np.linalg.norm(centre - goal)) < 3 * size + 1:
            continue
        c = [round(float(v), 3) for v in centre]
        if kind == "prism":
            obstacles.append(_prism(rng, np.array(c), size))
        elif len(obstacles) % 3 == 0:
            obstacles.append({"sphere": {"center": c, "radius": round(size, 3)}})
        elif len(obstacles) % 3 == 1:
            obstacles.append(
                {
                    "cylinder": {
                        "center": c[:2],
                        "radius": round(size, 3),
                        "z_min": round(c[2] - size, 3),
                        "z_max": round(c[2] + size, 3),
                    }
                }
            )
        else:
            obstacles.append(
                {
                    "box": {
                        "min": [round(v - size, 3) for v in c],
                        "max": [round(v + size, 3) for v in c],
                    }
                }
            )
    data = {
        "name": f"cube-{kind}-{count}",
        "bounds": {"min": [0, 0, 0], "max": [100, 100, 100]},
        "start": start.tolist(),
        "goal": goal.tolist(),
        "obstacles": obstacles,
    }
    return world_from_data(data, source=data["name"])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--iterations", type=int, default=500)
    parser.add_argument("--planners", default="baifr,bi-rrt-star")
    parser.add_argument("--kind", choices=("mixed", "prism"), default="mixed")
    parser.add_argument("--seed", type=int, default=0, help="the worlds' seed")
    parser.add_argument("--engine", choices=("numpy", "compiled"), default="numpy")
    args = parser.parse_args()
    worlds = {
        count: world_with(count, args.kind, args.seed).with_engine(args.engine) for count in COUNTS
    }
    if args.engine == "compiled":
        from uavplan.engines import load_compiled

        load_compiled(worlds=worlds.values())
    for world in worlds.values():  # untimed: each world's arrays and first calls
        for name in args.planners.split(","):
            plan(world, get_preset(name), PlannerParameters(), Budget(20), 0)
    cost: dict[tuple[str, int], list[float]] = {}
    for seed in range(args.runs):
        for name in args.planners.split(","):
            preset = get_preset(name)
            setup = Setup.for_preset(preset)
            for count, world in worlds.items():
                started = time.process_time()
                result, _ = plan(
                    world, preset, PlannerParameters(), Budget(args.iterations), seed, setup
                )
                spent = time.process_time() - started
                cost.setdefault((name, count), []).append(1e6 * spent / max(result.samples, 1))
    for name in args.planners.split(","):
        medians = [float(np.median(cost[(name, count)])) for count in COUNTS]
        shown = ", ".join(f"{count}: {m:.0f} µs" for count, m in zip(COUNTS, medians))
        print(f"{name}: {shown}; 1000/10 = {medians[-1] / medians[0]:.2f}")


if __name__ == "__main__":
    main()

"""The compiled engine's geometry against numpy's: per-call time of the segment test, and the
per-sample time of a search (the same answers; checked here on the paths).

    python scripts/engine_kernels.py free [--calls 2000] [--seed 0]
    python scripts/engine_kernels.py samples [--worlds 3] [--seed 24100] [--runs 3]
        [--iterations 300] [--planners baifr,bi-rrt-star]

``free``: worlds of N = 10, 100, 1,000 spheres, cylinders and boxes in turn (0.3-2 m, as dense
as 10 in a 10 m cube, margin 0.2 m); batches of 1, 8 and 40 segments as a tree's neighbour
tests make them (one shared end, the other ends within 0.5-2 m, the ends' signed distances
given, as ``MotionValidator.free`` passes them); printed: CPU µs per call of
``segment_checker.free`` (the median over rounds of 64 calls, ``--calls`` calls in all), both
engines, the ratio, and whether every answer agreed.

``samples``: the generated city worlds ``--seed``, ``--seed`` + 1, ... (``uavplan bench
--generate city:W --seed S``'s worlds), each planner ``--runs`` runs (run i: seed S + i) of
``--iterations`` samples; printed: median µs per sample (the search's run time over its
samples, as ``uavplan bench`` reports it; and the process time over samples, steadier on a shared
machine), both engines, and whether every run's path has the same bytes in both.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np

from uavplan.geometry import Boxes, Cylinders, Geometry, Spheres

COUNTS = (10, 100, 1000)
BATCHES = (1, 8, 40)


def _geometry(count: int, seed: int) -> Geometry:
    rng = np.random.default_rng(seed)
    side = 10.0 * (count / 10.0) ** (1.0 / 3.0)
    kinds = np.arange(count) % 3
    ns, nc, nb = (int((kinds == k).sum()) for k in range(3))
    z_min = rng.uniform(0, 0.7 * side, nc)
    low = rng.uniform(0, side, (nb, 3))
    return Geometry(
        np.zeros(3),
        np.full(3, side),
        0.2,
        side,
        spheres=Spheres(rng.uniform(0, side, (ns, 3)), rng.uniform(0.3, 1.5, ns)),
        cylinders=Cylinders(
            rng.uniform(0, side, (nc, 2)),
            rng.uniform(0.3, 1.2, nc),
            z_min,
            z_min + rng.uniform(0.5, 5, nc),
        ),
        boxes=Boxes(low, low + rng.uniform(0.3, 2.0, (nb, 3))),
    )


def _batches(geometry: Geometry, size: int, rng, count: int = 64):
    """``count`` batches: (a (size, 3), b (size, 3), distances of a, of b)."""
    field = geometry.point_field
    batches = []
    for _ in range(count):
        a = np.repeat(rng.uniform(0, geometry.scale, (1, 3)), size, axis=0)
        direction = rng.normal(size=(size, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        b = a + direction * rng.uniform(0.5, 2.0, (size, 1))
        batches.append((a, b, field.signed_distances(a[0])[0], field.signed_distances(b)))
    return batches


def _per_call_us(checker, batches, calls: int) -> float:
    """Median CPU µs per call over rounds of one call per batch (process time, and the
    median of the rounds' means: steadier than wall time on a shared machine)."""
    rounds = []
    for _ in range(max(calls // len(batches), 1)):
        started = time.process_time()
        for a, b, da, db in batches:
            checker.free(a, b, da, db)
        rounds.append((time.process_time() - started) / len(batches))
    return 1e6 * float(np.median(rounds))


def free_table(calls: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    print("obstacles  batch  numpy µs  compiled µs  ratio  same answers")
    for count in COUNTS:
        geometry = _geometry(count, seed)
        fast = dataclasses.replace(geometry, engine="compiled")
        checkers = geometry.segment_checker, fast.segment_checker
        for size in BATCHES:
            batches = _batches(geometry, size, rng)
            same = all(
                np.array_equal(checkers[0].free(*batch), checkers[1].free(*batch))
                for batch in batches
            )
            _per_call_us(checkers[1], batches, 10)  # compile or load the kernel first
            numpy_us, compiled_us = (_per_call_us(c, batches, calls) for c in checkers)
            print(
                f"{count:9d}  {size:5d}  {numpy_us:8.1f}  {compiled_us:11.2f}"
                f"  {numpy_us / compiled_us:5.0f}  {same}"
            )


def _with_numpy_kinematics_if_absent() -> None:
    """Until ``uavplan.compiled.kinematics`` lands, the compiled world's kinematic kernels are
    numpy's (same answers): this script measures the geometry."""
    try:
        import uavplan.compiled.kinematics  # noqa: F401
    except ImportError:
        import uavplan.kinematics

        sys.modules["uavplan.compiled.kinematics"] = uavplan.kinematics
        print("(uavplan.compiled.kinematics absent: the kinematic checks are numpy's)")


def samples_table(worlds: int, seed: int, runs: int, iterations: int, planners: str) -> None:
    from uavplan.planning.planner import Setup, plan
    from uavplan.planning.presets import PlannerParameters, get_preset
    from uavplan.planning.problem import Budget
    from uavplan.worldgen import generate_world

    _with_numpy_kinematics_if_absent()
    maps = [generate_world("city", seed + i).world for i in range(worlds)]
    engines = ("numpy", "compiled")
    cost: dict[tuple[str, str], list[float]] = {}
    same = True
    for name in planners.split(","):
        preset = get_preset(name)
        setup = Setup.for_preset(preset)
        for world in maps:
            pair = {engine: world.with_engine(engine) for engine in engines}
            for engine in engines:  # warm up: arrays built, kernels loaded
                plan(pair[engine], preset, PlannerParameters(), Budget(5), 0, setup)
            for run in range(runs):
                paths = {}
                for engine in engines:
                    started = time.process_time()
                    result, _ = plan(
                        pair[engine],
                        preset,
                        PlannerParameters(),
                        Budget(iterations),
                        seed + run,
                        setup,
                    )
                    cpu = time.process_time() - started
                    samples = max(result.samples, 1)
                    cost.setdefault((name, engine), []).append(1e6 * result.time_s / samples)
                    cost.setdefault((name, engine, "cpu"), []).append(1e6 * cpu / samples)
                    paths[engine] = None if result.path is None else result.path.tobytes()
                same &= paths["numpy"] == paths["compiled"]
    print("planner        µs/sample: numpy  compiled  ratio  (CPU: numpy  compiled  ratio)")
    for name in planners.split(","):
        wall = [float(np.median(cost[(name, e)])) for e in engines]
        cpu = [float(np.median(cost[(name, e, "cpu")])) for e in engines]
        print(
            f"{name:14s} {wall[0]:16.0f}  {wall[1]:8.0f}  {wall[0] / wall[1]:5.2f}"
            f"        {cpu[0]:5.0f}  {cpu[1]:8.0f}  {cpu[0] / cpu[1]:5.2f}"
        )
    print(f"same paths, byte for byte: {same}")


def main() -> None:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    free = sub.add_parser("free")
    free.add_argument("--calls", type=int, default=2000)
    free.add_argument("--seed", type=int, default=0)
    samples = sub.add_parser("samples")
    samples.add_argument("--worlds", type=int, default=3)
    samples.add_argument("--seed", type=int, default=24100)
    samples.add_argument("--runs", type=int, default=3)
    samples.add_argument("--iterations", type=int, default=300)
    samples.add_argument("--planners", default="baifr,bi-rrt-star")
    args = parser.parse_args()
    if args.command == "free":
        free_table(args.calls, args.seed)
    else:
        samples_table(args.worlds, args.seed, args.runs, args.iterations, args.planners)


if __name__ == "__main__":
    main()

"""Per-call times of the compiled engine's kinematic checks and near sets against the numpy
engine's, at the batch sizes the search makes (issue 24).

    python scripts/engine_kinematics.py [--calls 10000] [--seed 24000] [--repeats 3]

Rows: ``turn_within`` and ``pitch_within`` on (K, 3) batches of random vertices, K = 1, 2, 5,
10, 20, 40 (the numpy turn check decides up to 10 rows in Python floats); the joins' pairings
(P, 1, 3) × (1, Q, 3); ``Tree.squared_distances`` with the radius filter (``near_within``) and
``Tree.nearest`` on trees of 100, 1,000 and 5,000 nodes. Each figure is the best of
``--repeats`` runs of ``--calls`` calls, in microseconds per call; the answers of both engines
are compared on every input first. Kernels are compiled (or loaded from the cache) before
timing.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from functools import partial

import numpy as np

from uavplan import compiled, kinematics
from uavplan.compiled import kinematics as ckinematics
from uavplan.compiled import trees
from uavplan.kinematics import KinematicLimits
from uavplan.planning.tree import Tree


def per_call_us(call: Callable[[], object], calls: int, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        started = time.perf_counter()
        for _ in range(calls):
            call()
        best = min(best, time.perf_counter() - started)
    return best / calls * 1e6


def same(a, b) -> bool:
    """Equal answers: arrays, numbers, or tuples of them."""
    if isinstance(a, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return np.array_equal(a, b)


def row(name: str, numpy_call, compiled_call, calls: int, repeats: int) -> None:
    """Time both engines' calls (functools.partial of a function and its arguments)."""
    expected, answer = numpy_call(), compiled_call()
    assert same(expected, answer), name
    numpy_us = per_call_us(numpy_call, calls, repeats)
    compiled_us = per_call_us(compiled_call, calls, repeats)
    print(f"{name:<34} {numpy_us:9.2f} {compiled_us:9.2f} {numpy_us / compiled_us:7.1f}x")


def near_set(tree: Tree, point: np.ndarray, radius2: float) -> tuple[np.ndarray, np.ndarray]:
    """The numpy engine's near set and its squared distances, as the search computes them."""
    squared = tree.squared_distances(point)
    near = (squared <= radius2).nonzero()[0]
    return near, squared[near]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=24_000)
    parser.add_argument("--repeats", type=int, default=3)
    options = parser.parse_args()
    compiled.load()
    rng = np.random.default_rng(options.seed)
    limits = KinematicLimits(60.0, 30.0, 30.0)
    calls, repeats = options.calls, options.repeats
    print(f"{'call':<34} {'numpy µs':>9} {'compiled':>9} {'ratio':>8}")
    for k in (1, 2, 5, 10, 20, 40):
        previous, here, following = (rng.normal(size=(k, 3)) * 10 for _ in range(3))
        row(
            f"turn_within K={k}",
            partial(kinematics.turn_within, previous, here, following, limits),
            partial(ckinematics.turn_within, previous, here, following, limits),
            calls,
            repeats,
        )
    for k in (1, 2, 5, 10, 20, 40):
        a, b = (rng.normal(size=(k, 3)) * 10 for _ in range(2))
        row(
            f"pitch_within K={k}",
            partial(kinematics.pitch_within, a, b, limits),
            partial(ckinematics.pitch_within, a, b, limits),
            calls,
            repeats,
        )
    for p, q in ((2, 3), (8, 8)):
        before = rng.normal(size=(p, 1, 3)) * 10
        here = rng.normal(size=(1, 1, 3)) * 10
        after = rng.normal(size=(1, q, 3)) * 10
        row(
            f"turn_within joins P={p} Q={q}",
            partial(kinematics.turn_within, before, here, after, limits),
            partial(ckinematics.turn_within, before, here, after, limits),
            calls,
            repeats,
        )
    for size in (100, 1000, 5000):
        tree = Tree(np.zeros(3), np.zeros(1))
        for _ in range(size - 1):
            tree.add(rng.uniform(0, 100, 3), np.zeros(1), 0, 0.0)
        point = rng.uniform(0, 100, 3)
        radius2 = 15.0**2
        row(
            f"near set N={size}",
            partial(near_set, tree, point, radius2),
            partial(trees.near_within, tree.positions, tree.size, point, radius2),
            calls,
            repeats,
        )
        row(
            f"nearest N={size}",
            partial(tree.nearest, point),
            partial(trees.nearest, tree.positions, tree.size, point),
            calls,
            repeats,
        )


if __name__ == "__main__":
    main()

"""Plan a path: a preset, its parameters, a budget and a seed in; a SearchResult out.

Time is counted from the world in memory to the path. One-time set-up that does not depend on
the world (loading the tabulated fuzzy surface) is timed apart as ``setup_s``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from uavplan.geometry import points_free, segment_free, signed_distances
from uavplan.kinematics import pitch_within
from uavplan.planning.fuzzy import FuzzyStepTable
from uavplan.planning.fuzzy_table import load_fuzzy_step_table
from uavplan.planning.middle import choose_middle_in_sight, choose_middle_point
from uavplan.planning.ompl_planner import plan_ompl
from uavplan.planning.pair import SearchPair
from uavplan.planning.presets import PlannerParameters, Preset, build_strategy
from uavplan.planning.problem import Budget, FirstSolution, PlannerStatus, SearchResult
from uavplan.planning.search import Search
from uavplan.planning.tree import Tree
from uavplan.world import World


@dataclass(frozen=True)
class Setup:
    """World-independent set-up, built once and reusable across runs (e.g. in a benchmark)."""

    fuzzy_table: FuzzyStepTable | None
    setup_s: float

    @classmethod
    def for_preset(cls, preset: Preset) -> Setup:
        started = time.perf_counter()
        table = load_fuzzy_step_table() if preset.fuzzy else None
        return cls(table, time.perf_counter() - started)


def plan(
    world: World,
    preset: Preset,
    params: PlannerParameters,
    budget: Budget,
    seed: int,
    setup: Setup | None = None,
) -> tuple[SearchResult, float]:
    """Run ``preset`` on ``world``. Returns (result, setup_s)."""
    setup = setup or Setup.for_preset(preset)
    rng = np.random.default_rng(seed)
    started = time.perf_counter()
    ends_free = points_free(world, np.vstack([world.start, world.goal]))
    for name, free, status in (
        ("start", ends_free[0], PlannerStatus.INVALID_START),
        ("goal", ends_free[1], PlannerStatus.INVALID_GOAL),
    ):
        if not free:
            return _unsolved(status, started, notes=(f"{name} is not free",)), setup.setup_s
    if preset.ompl is not None:
        return plan_ompl(world, preset.ompl, budget, seed)
    resolved = params.resolved(world)
    strategy = build_strategy(preset, resolved, world, setup.fuzzy_table)
    # A visible goal needs no tree: the straight line is optimal, whatever the preset.
    if (
        segment_free(world, world.start, world.goal)
        and pitch_within(world.start[None], world.goal[None], strategy.limits)[0]
    ):
        path = np.vstack([world.start, world.goal])
        length = float(np.linalg.norm(world.goal - world.start))
        elapsed = time.perf_counter() - started
        result = SearchResult(
            status=PlannerStatus.SOLVED,
            path=path,
            length_m=length,
            samples=0,
            time_s=elapsed,
            first_solution=FirstSolution(0, elapsed, length),
            nodes=2,
            trees=(),
            notes=("the goal is in plain sight of the start",),
            history=((0, elapsed, length),),
        )
        return result, setup.setup_s
    notes: list[str] = []
    middle = None
    if strategy.trees == 4:
        if preset.middle in ("sight", "sight-or-none"):
            middle, note = choose_middle_in_sight(
                world,
                resolved.middle_clearance,
                strategy.limits,
                drop_blind=preset.middle == "sight-or-none",
                march=preset.sight_march,
            )
        else:
            middle, note = choose_middle_point(
                world, resolved.middle_clearance, paper_rule=preset.middle == "paper"
            )
        notes.append(note)
        if middle is None:
            strategy = dataclasses.replace(strategy, trees=2)
    if middle is not None:
        pairs = _halves(world, middle)
    else:
        pairs = [SearchPair(world, world.start, world.goal, ("T_s", "T_g"))]
    search = Search(world, strategy, pairs, rng)
    samples, first, history = search.run(budget, started)
    elapsed = time.perf_counter() - started
    trees = tuple(
        (name, tree.edges()) for pair in pairs for name, tree in zip(pair.names, pair.trees)
    )
    nodes = sum(tree.size for pair in pairs for tree in pair.trees)
    # Both halves joined is not enough: their turn at the middle point must be flyable too.
    solved = search.solved
    path = search.best_path() if solved else None
    result = SearchResult(
        status=PlannerStatus.SOLVED if solved else PlannerStatus.NO_PATH,
        path=path,
        length_m=float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if solved else math.inf,
        samples=samples,
        time_s=elapsed,
        first_solution=first,
        nodes=nodes,
        trees=trees,
        middle=middle,
        notes=tuple(notes),
        history=tuple(history),
    )
    return result, setup.setup_s


def _halves(world: World, middle: np.ndarray) -> list[SearchPair]:
    """The four-tree search's pairs (T_s, T_m1) and (T_m2, T_g): the three roots' signed
    distances in one call (a first path with no sample is mostly such fixed costs)."""
    roots = np.vstack([world.start, middle, world.goal])
    distances = signed_distances(world, roots)
    trees = [
        Tree(root, row, engine=world.engine)
        for root, row in zip(roots[[0, 1, 1, 2]], distances[[0, 1, 1, 2]])
    ]
    return [
        SearchPair(world, world.start, middle, ("T_s", "T_m1"), trees=(trees[0], trees[1])),
        SearchPair(world, middle, world.goal, ("T_m2", "T_g"), trees=(trees[2], trees[3])),
    ]


def _unsolved(status: PlannerStatus, started: float, notes: tuple[str, ...]) -> SearchResult:
    return SearchResult(
        status, None, math.inf, 0, time.perf_counter() - started, None, 0, (), None, notes
    )

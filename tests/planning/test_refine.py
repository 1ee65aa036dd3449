"""The refiner (``refine.Incumbent``) and what the search offers it: taut rounds, and the trees'
own best path offered whatever the incumbent."""

from __future__ import annotations

import dataclasses
import glob
import math

import numpy as np
import pytest
from support import dense_path_clearance

from uavplan.kinematics import KinematicLimits, path_within
from uavplan.planning.join import Join
from uavplan.planning.middle import choose_middle_in_sight
from uavplan.planning.pair import SearchPair
from uavplan.planning.parts import Joiner
from uavplan.planning.planner import Setup
from uavplan.planning.presets import PlannerParameters, build_strategy, get_preset
from uavplan.planning.refine import Incumbent
from uavplan.planning.validator import MotionValidator
from uavplan.polyline import path_length
from uavplan.world import load_world

BAIFR = get_preset("baifr")
SETUP = Setup.for_preset(BAIFR)
PAPER_LIKE = sorted(glob.glob("envs/paper-like/*.yaml"))


def _refined(world, strategy, path, rounds):
    """The two-leg ``path`` offered as a first path, then pulled taut in ``rounds`` rounds."""
    refiner = dataclasses.replace(strategy.refiner, taut_rounds=rounds)
    motion = MotionValidator.for_world(world, strategy.limits)
    incumbent = Incumbent(refiner, world, motion, strategy.limits)
    assert incumbent.offer(path_length(path), lambda: path)
    incumbent.start_refining()
    return incumbent


def test_taut_rounds_shorten_further_and_keep_the_path_clear_and_flyable():
    # The first path through a middle point in sight of both ends, pulled taut by one round and
    # by up to eight: more rounds never lengthen it, shorten most, and every result is clear.
    gains = []
    for name in PAPER_LIKE:
        world = load_world(name)
        params = PlannerParameters().resolved(world)
        strategy = build_strategy(BAIFR, params, world, SETUP.fuzzy_table)
        middle, _ = choose_middle_in_sight(
            world, params.middle_clearance, strategy.limits, drop_blind=True, march=False
        )
        path = np.vstack([world.start, middle, world.goal])
        one, more = (_refined(world, strategy, path, rounds) for rounds in (1, 8))
        for incumbent in (one, more):
            assert np.array_equal(incumbent.path[0], world.start)
            assert np.array_equal(incumbent.path[-1], world.goal)
            assert dense_path_clearance(world, incumbent.path) >= -1e-9
            assert path_within(incumbent.path, strategy.limits)
            assert incumbent.cost == pytest.approx(path_length(incumbent.path), abs=0.0)
        assert more.cost <= one.cost
        gains.append(one.cost - more.cost)
    assert sum(gain > 1e-6 for gain in gains) >= len(gains) // 2


def test_the_trees_own_best_path_is_offered_whatever_the_bound():
    # The search offers the refiner Join.link_cost: a bound (the incumbent) lowers C_best
    # (tree_cost) but not the cost of the path the trees hold, which may still refine shorter.
    world = load_world("envs/A.yaml")
    pair = SearchPair(world, world.start, world.goal, ("T_s", "T_g"))
    limits = KinematicLimits()
    join = Join([pair], Joiner(), MotionValidator.for_world(world, limits), limits)
    assert join.link_cost == math.inf
    pair.add_link(0, 0, pair.c_min)
    pair.refresh_best()
    assert join.link_cost == join.tree_cost == pair.c_min
    join.bound_by(0.9 * pair.c_min)
    assert join.tree_cost == 0.9 * pair.c_min
    assert join.link_cost == pair.c_min

"""The compiled proposal (guidance, nearest node, step and X_new's tests in one kernel) against
numpy's ``Search._steer``, the specification: the same nearest node, X_new and distances bit
for bit, or the same rejection, for APF and no guidance, the fuzzy and the fixed step, over
many seeds and worlds; and whole searches of both engines giving the same paths."""

from __future__ import annotations

import numpy as np
import pytest
from sampling_worlds import KINDS, SIDE, pairs, random_world

from uavplan.planning.fuzzy_table import load_fuzzy_step_table
from uavplan.planning.guidance import APFGuidance, NoGuidance
from uavplan.planning.samplers import UniformSampler
from uavplan.planning.search import Search, Strategy
from uavplan.planning.steps import FixedStep, FuzzyStep

pytest.importorskip("numba")

TABLE = load_fuzzy_step_table()


def _strategy(rng, apf: bool, fuzzy: bool) -> Strategy:
    guidance = (
        APFGuidance(influence=float(rng.uniform(0.3, 3.0)), max_shift=float(rng.uniform(0.3, 3)))
        if apf
        else NoGuidance()
    )
    step = FuzzyStep(TABLE, 0.2, 1.5, 1.5) if fuzzy else FixedStep(float(rng.uniform(0.3, 2)))
    return Strategy(trees=2, sampler=UniformSampler(), guidance=guidance, step=step, rewire_radius=2)


def _grow_alike(rng, numpy_pair, compiled_pair) -> None:
    """The same random nodes in both pairs' trees."""
    field = numpy_pair.world.point_field
    for numpy_tree, compiled_tree in zip(numpy_pair.trees, compiled_pair.trees):
        for _ in range(int(rng.integers(0, 40))):
            point = rng.uniform(0, SIDE, 3)
            parent = int(rng.integers(0, numpy_tree.size))
            distances = field.signed_distances(point)[0]
            numpy_tree.add(point, distances, parent, 1.0)
            compiled_tree.add(point, distances, parent, 1.0)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(("apf", "fuzzy"), [(True, True), (True, False), (False, True)])
def test_the_proposal_is_numpys(kind, apf, fuzzy):
    outcomes = set()
    for seed in range(40):
        rng = np.random.default_rng(seed)
        count = int(rng.choice([0, 1, 5, 30, 120]))
        numpy_pair, compiled_pair = pairs(rng, random_world(rng, kind, count))
        strategy = _strategy(rng, apf, fuzzy)
        numpy_search = Search(numpy_pair.world, strategy, [numpy_pair], np.random.default_rng())
        compiled_search = Search(
            compiled_pair.world, strategy, [compiled_pair], np.random.default_rng()
        )
        assert numpy_search.proposer is None and compiled_search.proposer is not None
        _grow_alike(rng, numpy_pair, compiled_pair)
        target = numpy_pair.root_b
        for trial in range(15):
            is_target = trial % 5 == 0
            # X_rand inside the bounds or just outside (the clip), or the target itself.
            point = target.copy() if is_target else rng.uniform(-0.5, SIDE + 0.5, 3)
            if trial % 7 == 3:  # X_rand on a node: a zero step
                point = numpy_pair.trees[0].positions[0].copy()
            field = numpy_pair.world.point_field
            distances = field.signed_distances(point)[0] if rng.random() < 0.5 else None
            guided = not is_target and rng.random() < 0.8
            nearest = None if rng.random() < 0.7 else int(rng.integers(numpy_pair.trees[0].size))
            expected = numpy_search._steer(
                numpy_pair.trees[0], point, distances, guided, is_target, target, nearest, 7.0
            )
            got = compiled_search.proposer.propose(
                compiled_pair.trees[0], point, distances, guided, is_target, target, nearest, 7.0
            )
            assert expected[0] == got[0], (seed, trial)
            if expected[1] is None:
                assert got[1] is None, (seed, trial)
                outcomes.add("rejected")
            else:
                assert np.array_equal(expected[1], got[1]), (seed, trial)
                assert np.array_equal(expected[2], got[2]), (seed, trial)
                outcomes.add("proposed")
    assert outcomes == {"rejected", "proposed"}


@pytest.mark.parametrize("preset", ["baifr", "baifr-paper", "bi-rrt-star", "informed-rrt-star"])
def test_searches_of_both_engines_find_the_same_paths(preset):
    from uavplan.planning.planner import plan
    from uavplan.planning.presets import PlannerParameters, get_preset
    from uavplan.planning.problem import Budget

    for seed in range(3):
        world = random_world(np.random.default_rng(seed), "mixed", 25)
        results = [
            plan(
                world.with_engine(engine),
                get_preset(preset),
                PlannerParameters(),
                Budget(iterations=150),
                seed,
            )[0]
            for engine in ("numpy", "compiled")
        ]
        assert results[0].status == results[1].status
        assert results[0].samples == results[1].samples
        if results[0].path is not None:
            assert np.array_equal(results[0].path, results[1].path)

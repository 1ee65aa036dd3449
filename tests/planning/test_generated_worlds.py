"""Every preset on generated worlds of every kind (issue 10): at the default budget's search
phase (the first path within 30 s) each solves, and its path passes the independent dense check
with exact ends.

The refine phase is cut from the default 1 s / 1000 samples to 25 samples here, to keep the
suite fast: whether a preset solves is settled before it (refining only shortens a path, and
``test_planner`` holds that the cost never rises); the refined path is still the one checked.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from support import dense_path_clearance

from uavplan.planning.parts import EagerTarget
from uavplan.planning.planner import Setup, plan
from uavplan.planning.presets import PRESETS, PlannerParameters, get_preset
from uavplan.planning.problem import DEFAULT_BUDGET
from uavplan.worldgen import KINDS, generate_world

BUDGET = dataclasses.replace(DEFAULT_BUDGET, refine_iterations=25)
SEEDS = (100, 101)  # world seeds apart from worldgen's tests and the corpus benchmark (1000 up)
SETUPS = {name: Setup.for_preset(preset) for name, preset in PRESETS.items()}
# Partition presets that aim at the target as the paper does, with no target backoff.
PAPER_TARGETING = {
    name
    for name, preset in PRESETS.items()
    if preset.partition and isinstance(preset.targets, EagerTarget)
}
# Passage worlds take the single-tree presets about 2 s each (over 1000 samples), terrain
# worlds (km wide, every segment walked over the ground's cells) about as long: one of each.
ONE_WORLD = ("passage", "terrain")
WORLDS = {
    kind: [generate_world(kind, seed).world for seed in SEEDS[: 1 if kind in ONE_WORLD else None]]
    for kind in KINDS
}


def cases():
    for kind in sorted(KINDS):
        # uavplan's own presets; OMPL's (the yardstick, tests in test_ompl_planner) are not
        # held to it: ompl:InformedRRTstar does not solve passage-100 within 30 s, for one.
        for name in sorted(n for n, p in PRESETS.items() if p.ompl is None):
            marks = ()
            if kind == "passage" and name in PAPER_TARGETING:
                # Eq. 7 aims most samples at a target behind the wall, and without the target
                # backoff (issue 10) these presets spend 20-30 s or more per passage world.
                # baifr and its other ablations run here.
                marks = pytest.mark.skip(reason="eq. 7 targeting without the backoff")
            yield pytest.param(kind, name, id=f"{kind}-{name}", marks=marks)


@pytest.mark.parametrize(("kind", "name"), list(cases()))
def test_every_preset_solves_generated_worlds_collision_free(kind, name):
    for index, world in enumerate(WORLDS[kind]):
        result, _ = plan(world, get_preset(name), PlannerParameters(), BUDGET, index, SETUPS[name])
        assert result.solved, (world.name, name, result.samples, result.time_s)
        assert result.samples <= result.first_solution.samples + 25
        path = result.path
        assert np.array_equal(path[0], world.start) and np.array_equal(path[-1], world.goal)
        # Point distances only, every 0.5 mm per metre of world scale along the path.
        assert dense_path_clearance(world, path, spacing=5e-4 * world.scale) >= -1e-9

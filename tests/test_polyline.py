"""Polyline pruning: the one-call path (short paths) and the per-point path (long paths) agree."""

from __future__ import annotations

import numpy as np
import pytest
from support import random_world

from uavplan import polyline
from uavplan.geometry import segments_free


def _random_free_path(world, rng, count):
    """A free (count, 3) polyline from the start (kept clear): a random walk of visible steps."""
    path = [world.start]
    while len(path) < count:
        step = path[-1] + rng.normal(0, 1.2, 3)
        if world.contains(step) and segments_free(world, path[-1][None], step[None])[0]:
            path.append(step)
    return np.array(path)


@pytest.mark.parametrize("seed", range(12))
def test_short_and_long_pruning_take_the_same_jumps(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    world = random_world(rng)
    for count in (5, 9, 12):
        path = _random_free_path(world, rng, count)
        all_pairs = polyline.prune_path(world, path)
        monkeypatch.setattr(polyline, "_ALL_PAIRS_LIMIT", 0)  # force one call per kept point
        per_point = polyline.prune_path(world, path)
        monkeypatch.undo()
        assert np.array_equal(all_pairs, per_point)
        assert polyline.path_length(all_pairs) <= polyline.path_length(path) + 1e-9

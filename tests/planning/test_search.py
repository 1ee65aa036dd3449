"""The engine's bookkeeping by property: batched links are the links added one by one."""

from __future__ import annotations

import numpy as np
import pytest
from support import random_world

from uavplan.geometry import signed_distances
from uavplan.planning.search import SearchPair


def _grown_pair(world, rng, nodes=40):
    pair = SearchPair(world, world.start, world.goal, ("a", "b"))
    for tree in pair.trees:
        for _ in range(nodes):
            point = rng.uniform(world.bounds_min, world.bounds_max)
            parent = int(rng.integers(tree.size))
            tree.add(point, signed_distances(world, point)[0], parent, float(rng.uniform(0, 9)))
    return pair


@pytest.mark.parametrize("seed", range(5))
def test_add_links_is_add_link_in_turn(seed):
    rng = np.random.default_rng(700 + seed)
    world = random_world(rng)
    one = _grown_pair(world, np.random.default_rng(seed))
    batch = _grown_pair(world, np.random.default_rng(seed))
    for _ in range(30):  # enough links to grow the arrays past their first 64
        side = int(rng.integers(2))
        node = int(rng.integers(one.trees[side].size))
        ends = rng.choice(one.trees[1 - side].size, size=int(rng.integers(0, 9)), replace=False)
        lengths = rng.uniform(0, 3, len(ends))
        for end, length in zip(ends.tolist(), lengths.tolist()):
            if side == 0:
                one.add_link(node, end, length)
            else:
                one.add_link(end, node, length)
        batch.add_links(side, node, ends.astype(np.int64), lengths)
    count = one.link_count
    assert count == batch.link_count > 64
    for name in ("_link_a", "_link_b", "_link_length"):
        assert np.array_equal(getattr(one, name)[:count], getattr(batch, name)[:count])
    for tree_one, tree_batch in zip(one.trees, batch.trees):
        assert tree_one.partners.keys() == tree_batch.partners.keys()
        for node, positions in tree_one.partners.items():
            assert np.array_equal(np.array(positions), np.array(tree_batch.partners[node]))
    one.refresh_best()
    batch.refresh_best()
    assert (one.link_cost, one._best_link) == (batch.link_cost, batch._best_link)

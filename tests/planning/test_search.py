"""The engine's bookkeeping by property: batched links are the links added one by one."""

from __future__ import annotations

import numpy as np
import pytest
from support import random_world

from uavplan.geometry import signed_distances
from uavplan.kinematics import turn_angles
from uavplan.planning.join import cheapest
from uavplan.planning.pair import SearchPair
from uavplan.planning.planner import Setup
from uavplan.planning.presets import PlannerParameters, build_strategy, get_preset
from uavplan.planning.search import Search
from uavplan.world import world_from_data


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
        assert tree_one.partner_count == tree_batch.partner_count > 0
        for node in range(tree_one.size):
            assert np.array_equal(tree_one.partners_of(node), tree_batch.partners_of(node))
    one.refresh_best()
    batch.refresh_best()
    assert (one.link_cost, one.best_link) == (batch.link_cost, batch.best_link)


def _walk_to_root_child(tree, node: int) -> int:
    while node > 0 and tree.parent[node] > 0:
        node = int(tree.parent[node])
    return node


@pytest.mark.parametrize("seed", range(5))
def test_a_nodes_branch_is_its_ancestor_next_to_the_root_through_rewires(seed):
    rng = np.random.default_rng(800 + seed)
    world = random_world(rng)
    tree = SearchPair(world, world.start, world.goal, ("a", "b")).trees[0]
    for _ in range(300):  # past the first capacity, so the arrays grow
        if tree.size > 3 and rng.random() < 0.3:
            node = int(rng.integers(1, tree.size))
            below = {node}
            stack = [node]
            while stack:
                below.update(tree.children_of(stack[-1]))
                stack.extend(tree.children_of(stack.pop()))
            allowed = [n for n in range(tree.size) if n not in below]
            tree.rewire(node, int(rng.choice(allowed)), float(rng.uniform(0, 9)))
        else:
            point = rng.uniform(world.bounds_min, world.bounds_max)
            parent = int(rng.integers(tree.size))
            tree.add(point, signed_distances(world, point)[0], parent, float(rng.uniform(0, 9)))
    assert tree.rewires > 0
    walked = [_walk_to_root_child(tree, node) for node in range(tree.size)]
    assert tree.branch[: tree.size].tolist() == walked


@pytest.mark.parametrize("seed", range(5))
def test_cheapest_is_the_head_of_a_stable_sort(seed):
    rng = np.random.default_rng(seed)
    for count in (1, 5, 64):
        for size in (1, 10, 64, 65, 500):
            costs = rng.integers(0, 7, size).astype(float)  # many ties
            costs[rng.random(size) < 0.1] = np.inf
            assert np.array_equal(cheapest(costs, count), np.argsort(costs, kind="stable")[:count])


def test_the_chain_finds_a_flyable_join_behind_many_cheaper_unflyable_ones():
    """Half one's 100 cheapest links arrive at the middle point heading +y, half two's only
    link leaves it heading about -76°: a 166° turn. One dearer link of half one arrives
    heading +x (a 76° turn): the join must be found, however many cheaper links precede it."""
    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 5, 5],
            "goal": [10, 5, 5],
            "obstacles": [{"sphere": {"center": [9, 9, 9], "radius": 0.5}}],
        }
    )
    middle = np.array([5.0, 5, 5])
    params = PlannerParameters(max_yaw_deg=90.0).resolved(world)
    baifr = get_preset("baifr")
    strategy = build_strategy(baifr, params, world, Setup.for_preset(baifr).fuzzy_table)
    first = SearchPair(world, world.start, middle, ("T_s", "T_m1"))
    second = SearchPair(world, middle, world.goal, ("T_m2", "T_g"))
    search = Search(world, strategy, [first, second], np.random.default_rng(0))

    def add(tree, point, parent):
        point = np.asarray(point, dtype=float)
        cost = tree.cost[parent] + float(np.linalg.norm(point - tree.positions[parent]))
        return tree.add(point, signed_distances(world, point)[0], parent, cost)

    t_s, t_m1 = first.trees
    south = add(t_m1, [5, 3, 5], 0)  # arriving from here: heading +y at the middle point
    for k in range(100):
        node = add(t_s, [1 + 0.02 * k, 4, 5], 0)
        first.add_link(node, south, float(np.linalg.norm(t_s.positions[node] - [5, 3, 5])))
    west = add(t_m1, [4, 5, 5], 0)  # heading +x at the middle point
    detour = add(t_s, [2, 8, 5], 0)
    first.add_link(detour, west, float(np.linalg.norm(t_s.positions[detour] - [4, 5, 5])))
    t_m2, t_g = second.trees
    away = add(t_m2, [5.5, 3, 5], 0)
    second.add_link(away, 0, float(np.linalg.norm(t_m2.positions[away] - world.goal)))
    for pair in (first, second):
        pair.refresh_best()
    via_west = first.link_costs()[-1] + second.link_cost
    assert first.link_cost < first.link_costs()[-1]  # the flyable join is not the cheapest
    assert search.join.chained_cost == pytest.approx(via_west)
    path = search.join.tree_path()  # the hand-made branches' own turns are not the point here
    at = next(i for i, point in enumerate(path) if np.array_equal(point, middle))
    assert turn_angles(path[at - 1], path[at], path[at + 1]) <= 90.0

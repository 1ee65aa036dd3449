"""The compiled growth step against numpy's: the same trees (every array), links and validator
counts after whole searches over many seeds and world kinds (prisms, terrain, binding turn
limits), the same insert on grazing margins, and numpy's code taking over where only numpy can
answer (a rim torus, an angle at the kinematic kernels' band)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

pytest.importorskip("numba")

from uavplan.compiled import growth  # noqa: E402
from uavplan.compiled.growth import CompiledGrowth  # noqa: E402
from uavplan.planning.pair import SearchPair  # noqa: E402
from uavplan.planning.planner import Setup  # noqa: E402
from uavplan.planning.presets import PlannerParameters, build_strategy, get_preset  # noqa: E402
from uavplan.planning.problem import Budget  # noqa: E402
from uavplan.planning.search import Search  # noqa: E402
from uavplan.planning.tree import Tree  # noqa: E402
from uavplan.world import world_from_data  # noqa: E402
from uavplan.worldgen import generate_world  # noqa: E402

TREE_ARRAYS = (
    "positions", "distances", "parent", "branch", "cost", "first_child", "last_child",
    "next_sibling", "partner_first", "partner_last",
)  # fmt: skip


def bits(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values)
    return values.view(np.int64) if values.dtype == np.float64 else values


def assert_same_tree(tree: Tree, twin: Tree) -> None:
    assert (tree.size, tree.rewires, tree.partner_count) == (
        twin.size,
        twin.rewires,
        twin.partner_count,
    )
    for name in TREE_ARRAYS:
        np.testing.assert_array_equal(
            bits(getattr(tree, name)[: tree.size]), bits(getattr(twin, name)[: twin.size]), name
        )
    count = tree.partner_count
    np.testing.assert_array_equal(bits(tree.partner_rows[:count]), bits(twin.partner_rows[:count]))
    np.testing.assert_array_equal(tree.partner_next[:count], twin.partner_next[:count])


def assert_same_pair(pair: SearchPair, twin: SearchPair) -> None:
    for tree, other in zip(pair.trees, twin.trees):
        assert_same_tree(tree, other)
    count = pair.link_count
    assert count == twin.link_count
    for name in ("_link_a", "_link_b", "_link_length"):
        np.testing.assert_array_equal(
            bits(getattr(pair, name)[:count]), bits(getattr(twin, name)[:count]), name
        )
    assert math.isclose(pair.link_cost, twin.link_cost, rel_tol=0, abs_tol=0) or (
        pair.link_cost == twin.link_cost
    )


def searched(world, planner: str, yaw: float, seed: int, iterations: int) -> Search:
    """A search of ``planner`` on ``world`` (one pair, start to goal) after ``iterations``."""
    preset = get_preset(planner)
    params = PlannerParameters(max_yaw_deg=yaw).resolved(world)
    strategy = build_strategy(preset, params, world, Setup.for_preset(preset).fuzzy_table)
    pairs = [SearchPair(world, world.start, world.goal, ("T_s", "T_g"))]
    search = Search(world, strategy, pairs, np.random.default_rng(seed))
    search.run(Budget(iterations=iterations), time.perf_counter())
    return search


@pytest.mark.parametrize(
    ("kind", "planner", "yaw"),
    [
        ("paper", "rrt-star", 180.0),
        ("clutter", "bi-rrt-star", 60.0),
        ("forest", "baifr", 45.0),
        ("city", "bi-rrt-star", 90.0),
        ("overhang", "rrt-star", 60.0),
        ("buildings", "bi-rrt-star", 60.0),  # prisms
        ("terrain", "bi-rrt-star", 60.0),  # the ground
        ("passage", "baifr", 30.0),
    ],
)
@pytest.mark.parametrize("seed", range(3))
def test_searches_grow_the_same_trees_links_and_counts(kind, planner, yaw, seed):
    world = generate_world(kind, 24_600 + seed).world
    numpy_search = searched(world, planner, yaw, seed, 120)
    compiled_search = searched(world.with_engine("compiled"), planner, yaw, seed, 120)
    assert compiled_search.growth is not None and numpy_search.growth is None
    for pair, twin in zip(compiled_search.pairs, numpy_search.pairs):
        assert_same_pair(pair, twin)
    assert compiled_search.motion.counts == numpy_search.motion.counts
    assert numpy_search.motion.counts.segment_calls > 0
    # Every call had the declared argument types: no second version compiled mid-search.
    assert len(growth.insert_kernel.signatures) == len(growth.link_kernel.signatures) == 1


def sphere_world(margin: float, engine: str, yaw: float = 180.0):
    world = world_from_data(
        {
            "bounds": {"min": [-10, -10, -10], "max": [10, 10, 10]},
            "start": [-9, -9, -9],
            "goal": [9, 9, 9],
            "safety_margin": margin,
            "obstacles": [{"sphere": {"center": [0, 0, 0], "radius": 1.0}}],
        },
        source="test",
    )
    return world.with_engine(engine)


def search_on(world, yaw: float = 180.0) -> Search:
    preset = get_preset("rrt-star")
    params = PlannerParameters(max_yaw_deg=yaw).resolved(world)
    strategy = build_strategy(preset, params, world, Setup.for_preset(preset).fuzzy_table)
    pair = SearchPair(world, world.start, world.goal, ("T_s", "T_g"))
    return Search(world, strategy, [pair], np.random.default_rng(0))


def twins(world_of, nodes, yaw: float = 180.0, nodes_b=()) -> list[tuple[Search, Tree]]:
    """A numpy and a compiled search on the worlds ``world_of(engine)``, each with tree a made
    by the same ``Tree.add`` calls (``nodes``: (point, parent, cost) rows after the root; tree
    b's: ``nodes_b``)."""
    made = []
    for engine in ("numpy", "compiled"):
        world = world_of(engine)
        search = search_on(world, yaw)
        for tree, added in zip(search.pairs[0].trees, (nodes[1:], nodes_b)):
            for point, parent, cost in added:
                distances = world.point_field.signed_distances(np.array([point]))[0]
                tree.add(np.array(point, float), distances, parent, cost)
        made.append((search, search.pairs[0].trees[0]))
    return made


def insert_both(made, x_new, nearest: int) -> list:
    answers = []
    for search, tree in made:
        world = search.world
        x_new = np.asarray(x_new, float)
        distances = world.point_field.signed_distances(x_new[None])[0]
        other = search.pairs[0].trees[1]
        also = other.positions[:1].copy()
        new, also_free = search._insert(
            tree, 0, x_new, distances, nearest, also, other.distances[:1].copy()
        )
        answers.append((new, also_free.tolist(), search.motion.counts))
    assert answers[0] == answers[1]
    assert_same_tree(made[0][1], made[1][1])
    return answers


@pytest.mark.parametrize("seed", range(12))
def test_inserts_on_grazing_margins_match(seed):
    """Edges that pass the inflated sphere within ±1e-6 of the margin, and nodes costed so that
    choose-parent and rewiring both have work."""
    rng = np.random.default_rng(seed)
    margin = 0.5
    reach = 1.0 + margin
    offsets = [-1e-6, -1e-9, 0.0, 1e-9, 1e-6, 0.3, -0.3]
    nodes = [((-9.0, -9.0, -9.0), -1, 0.0)]
    for _ in range(25):
        point = (
            float(rng.uniform(1.5, 3.0)),
            reach + float(rng.choice(offsets)),
            float(rng.normal() * 1e-3),
        )
        # Costs at least the path length (as the search's), some well above: rewiring work.
        parent = int(rng.integers(len(nodes)))
        step = float(np.linalg.norm(np.subtract(point, nodes[parent][0])))
        nodes.append((point, parent, nodes[parent][2] + step * float(rng.choice([1.0, 3.0]))))
    made = twins(lambda engine: sphere_world(margin, engine), nodes)
    for _ in range(8):
        x_new = (-float(rng.uniform(1.5, 3.0)), reach + float(rng.choice(offsets[:5])), 0.0)
        insert_both(made, x_new, int(rng.integers(1, len(nodes))))
    assert made[1][0].growth.asked == 0


def cylinder_world(engine: str):
    world = world_from_data(
        {
            "bounds": {"min": [-5, -5, -5], "max": [5, 5, 5]},
            "start": [-4, -4, -4],
            "goal": [4, 4, 4],
            "safety_margin": 0.3,
            "obstacles": [{"cylinder": {"center": [0, 0], "radius": 1.0, "z_min": 0, "z_max": 2}}],
        },
        source="test",
    )
    return world.with_engine(engine)


def test_a_rim_torus_leaves_the_insert_to_numpy():
    """A segment past the cylinder's top rim, within the margin of its corner only: the rim
    torus decides it, which only numpy's quartic does."""
    made = twins(cylinder_world, [((-4.0, -4.0, -4.0), -1, 0.0), ((2.0, 1.2, 2.2), 0, 1.0)])
    insert_both(made, (-2.0, 1.2, 2.2), 1)
    growth = made[1][0].growth
    assert growth.asked >= 1


def test_a_rim_torus_on_the_way_back_leaves_those_links_to_numpy():
    """X_new links to tree b's node B; B's links back into tree a include the segment past the
    rim: numpy's code makes those."""
    nodes = [((-4.0, -4.0, -4.0), -1, 0.0), ((-2.0, 1.2, 2.2), 0, 9.0), ((2.5, 2.0, 2.2), 0, 9.0)]
    nodes_b = [((2.0, 1.2, 2.2), 0, 1.0)]
    made = twins(cylinder_world, nodes, nodes_b=nodes_b)
    for search, _ in made:
        search.connect_distance = 5.0
        search._link(search.pairs[0], 0, 2, None)
    assert_same_pair(made[0][0].pairs[0], made[1][0].pairs[0])
    assert made[0][0].motion.counts == made[1][0].motion.counts
    assert made[1][0].growth.resumed == 1
    assert made[1][0].pairs[0].link_count >= 2


def test_a_rim_torus_among_the_links_from_x_new_leaves_them_all_to_numpy():
    nodes = [((-4.0, -4.0, -4.0), -1, 0.0), ((-2.0, 1.2, 2.2), 0, 9.0)]
    nodes_b = [((2.0, 1.2, 2.2), 0, 1.0)]
    made = twins(cylinder_world, nodes, nodes_b=nodes_b)
    for search, _ in made:
        search.connect_distance = 5.0
        search._link(search.pairs[0], 1, 1, None)  # from tree b's node past the rim
    assert_same_pair(made[0][0].pairs[0], made[1][0].pairs[0])
    assert made[0][0].motion.counts == made[1][0].motion.counts
    assert made[1][0].growth.asked == 1 and made[1][0].growth.resumed == 0


# A turn this far (radians) past 90° is within the kinematic kernels' band of a 90° limit.
AT_THE_BAND = math.radians(1e-9)


def small_world(engine: str):
    """A 10 m cube with one sphere out of the way."""
    return world_from_data(
        {
            "bounds": {"min": [-5, -5, -5], "max": [5, 5, 5]},
            "start": [0, -1, 0],
            "goal": [4, 4, 4],
            "safety_margin": 0.1,
            "obstacles": [{"sphere": {"center": [3, 3, -3], "radius": 0.5}}],
        },
        source="test",
    ).with_engine(engine)


def test_an_onward_turn_at_the_band_leaves_the_rest_of_the_rewiring_to_numpy():
    nodes = [
        ((0.0, -1.0, 0.0), -1, 0.0),
        ((1.0, 0.0, 0.0), 0, 10.0),  # cheaper through X_new: rewired
        ((1.0 - AT_THE_BAND, 1.0, 0.0), 1, 11.0),  # its child: the turn at the band
        ((-1.0, 0.0, 0.0), 0, 10.0),  # rewired after it, by numpy's loop
    ]
    made = twins(small_world, nodes, yaw=90.0)
    insert_both(made, (0.0, 0.0, 0.0), 0)
    growth = made[1][0].growth
    assert growth.resumed == 1 and growth.asked == 0
    assert made[1][1].rewires >= 2


def test_a_choose_parent_turn_at_the_band_leaves_the_insert_to_numpy():
    nodes = [((0.0, -1.0, 0.0), -1, 0.0), ((0.0, 0.0, 0.0), 0, 1.0)]
    made = twins(small_world, nodes, yaw=90.0)
    insert_both(made, (1.0, -AT_THE_BAND, 0.0), 1)
    assert made[1][0].growth.asked == 1


def test_the_compiled_growth_is_used_only_where_every_part_is_compiled():
    assert search_on(small_world("compiled")).growth is not None
    numpy_search = search_on(small_world("numpy"))
    assert numpy_search.growth is None
    assert CompiledGrowth.of(numpy_search.motion, 1e-9) is None

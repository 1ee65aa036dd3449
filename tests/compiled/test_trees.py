"""The compiled near sets against ``Tree``: the same squared distances bit for bit, the same
near sets at the radius (exactly at it, too) and the same nearest node (ties: the first), over
many seeds, tree sizes and coordinate scales."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from uavplan.compiled import trees  # noqa: E402
from uavplan.planning.tree import Tree  # noqa: E402


def grown(rng: np.random.Generator, size: int) -> Tree:
    """A tree of ``size`` random nodes (some repeated, some on a grid), with spare capacity."""
    tree = Tree(rng.normal(size=3), np.zeros(2), capacity=4)
    scale = 10.0 ** rng.uniform(-3, 4)
    for _ in range(size - 1):
        point = rng.normal(size=3) * scale
        if rng.random() < 0.2:
            point = np.round(point)
        if rng.random() < 0.1:
            point = tree.positions[rng.integers(tree.size)].copy()
        tree.add(point, np.zeros(2), 0, 0.0)
    return tree


def bits(values: np.ndarray) -> np.ndarray:
    return np.asarray(values, np.float64).view(np.int64)


@pytest.mark.parametrize("seed", range(40))
def test_near_sets_and_the_nearest_node_match_the_tree(seed):
    rng = np.random.default_rng(seed)
    for size in (1, 2, 3, 7, 40, 257, 1500):
        tree = grown(rng, size)
        for _ in range(5):
            point = tree.positions[rng.integers(size)] + rng.normal(size=3) * rng.choice([0, 1e-3, 1, 1e3])
            expected = tree.squared_distances(point)
            squared = trees.squared_distances(tree.positions, tree.size, point)
            np.testing.assert_array_equal(bits(squared), bits(expected))
            assert trees.nearest(tree.positions, tree.size, point) == tree.nearest(point)
            # radii: none, some, every node, and exactly at a node's squared distance
            for radius2 in (0.0, float(np.median(expected)), float(expected.max()), np.inf, -1.0):
                near, squared = trees.near_within(tree.positions, tree.size, point, radius2)
                assert near.dtype == np.int64
                np.testing.assert_array_equal(near, (expected <= radius2).nonzero()[0])
                np.testing.assert_array_equal(bits(squared), bits(expected[near]))


@pytest.mark.parametrize("order", range(len(trees.ORDERS)))
def test_every_order_of_the_squares_adds_as_written(order):
    rng = np.random.default_rng(order)
    positions = rng.normal(size=(300, 3)) * 10.0 ** rng.uniform(-4, 4, (300, 3))
    point = rng.normal(size=3)
    squares = (positions - point) ** 2
    a, b, c = trees.ORDERS[order]
    expected = (squares[:, a] + squares[:, b]) + squares[:, c]
    squared = np.empty(300)
    trees.squared_kernel(positions, 300, point, order, squared)
    np.testing.assert_array_equal(bits(squared), bits(expected))
    near, near_squared = np.empty(300, np.int64), np.empty(300)
    radius2 = float(np.median(expected))
    count = trees.near_kernel(positions, 300, point, radius2, order, near, near_squared)
    np.testing.assert_array_equal(near[:count], (expected <= radius2).nonzero()[0])
    np.testing.assert_array_equal(bits(near_squared[:count]), bits(expected[near[:count]]))
    assert trees.nearest_kernel(positions, 300, point, order) == expected.argmin()


def test_ties_nan_and_other_inputs():
    positions = np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0], [np.nan, 0, 0], [0, 0, 0]])
    origin = np.zeros(3)
    for size in range(1, 7):
        offset = positions[:size] - origin
        expected = np.einsum("ij,ij->i", offset, offset)
        assert trees.nearest(positions, size, origin) == int(expected.argmin())
        np.testing.assert_array_equal(
            trees.near_within(positions, size, origin, 1.0)[0], (expected <= 1.0).nonzero()[0]
        )
    # a read-only buffer, a list point, integer coordinates: converted, the same answers
    frozen = positions[:4].copy()
    frozen.setflags(write=False)
    assert trees.nearest(frozen, 4, [0, 0, 0]) == 0
    np.testing.assert_array_equal(trees.near_within(frozen.astype(int), 4, [1, 0, 0], 0.0)[0], [0, 3])
    assert len(trees.squared_distances(positions, 0, origin)) == 0
    with pytest.raises(ValueError):
        trees.nearest(positions, 0, origin)

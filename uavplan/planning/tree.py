"""A search tree held in preallocated arrays: positions, parent, cost, children
and each node's distances to the obstacles."""

from __future__ import annotations

import numpy as np


class Tree:
    """An RRT* tree rooted at ``root``.

    ``positions`` (capacity, 3), ``parent`` (capacity,) with -1 at the root, ``cost``
    (capacity,) = path length from the root. Only the first ``size`` rows are live; the
    arrays double when full. Children are kept as lists so a rewire can push its cost change
    down the subtree.
    """

    def __init__(
        self,
        root: np.ndarray,
        root_distances: np.ndarray,
        capacity: int = 256,
        engine: str = "numpy",
    ):
        # The compiled engine's near sets (uavplan.compiled.trees): the same squared
        # distances, bit for bit, without numpy's per-call cost.
        self._kernels = None
        if engine == "compiled":
            from uavplan.compiled import trees

            self._kernels = trees
        self.positions = np.empty((capacity, 3))
        # (capacity, M) each node's signed distance to every obstacle, computed once when the
        # node's freedom is checked and reused by strategies (the fuzzy step's ObsDensity).
        self.distances = np.empty((capacity, len(root_distances)))
        self.distances[0] = root_distances
        self.parent = np.full(capacity, -1, dtype=np.int64)
        # (capacity,) each node's ancestor that is a child of the root (the root: 0): the
        # branch a path from the root to the node leaves the root by.
        self.branch = np.zeros(capacity, dtype=np.int64)
        self.cost = np.zeros(capacity)
        self.children: list[list[int]] = [[]]
        # Positions each node is linked to in an opposite tree: a rewire must keep those
        # turns flyable too.
        self.partners: dict[int, list[np.ndarray]] = {}
        # Nodes whose step toward the tree's target lands in an obstacle (it always will).
        self.blocked_toward_target: set[int] = set()
        # Steps toward the target that failed in a row (counted by parts.TargetBackoff).
        self.target_failures = 0
        # How many rewires changed costs: the links' costs need recomputing only after one.
        self.rewires = 0
        self.positions[0] = root
        self.size = 1

    @property
    def root(self) -> np.ndarray:
        return self.positions[0]

    def retarget(self) -> None:
        """The tree's target changed (a pair of other roots): what was known of the way to
        the old one no longer holds."""
        self.blocked_toward_target.clear()
        self.target_failures = 0

    @property
    def live(self) -> np.ndarray:
        """(size, 3) positions of the live nodes (a view)."""
        return self.positions[: self.size]

    def squared_distances(self, point: np.ndarray) -> np.ndarray:
        """(size,) squared distance from every node to ``point``."""
        if self._kernels is not None:
            return self._kernels.squared_distances(self.positions, self.size, point)
        offset = self.positions[: self.size] - point
        return np.einsum("ij,ij->i", offset, offset)

    def nearest(self, point: np.ndarray) -> int:
        if self._kernels is not None:
            return self._kernels.nearest(self.positions, self.size, point)
        return int(self.squared_distances(point).argmin())

    def add(self, point: np.ndarray, distances: np.ndarray, parent: int, cost: float) -> int:
        if self.size == len(self.cost):
            self._grow()
        index = self.size
        self.positions[index] = point
        self.distances[index] = distances
        self.parent[index] = parent
        self.branch[index] = index if parent == 0 else self.branch[parent]
        self.cost[index] = cost
        self.children.append([])
        self.children[parent].append(index)
        self.size += 1
        return index

    def rewire(self, node: int, new_parent: int, new_cost: float) -> None:
        """Give ``node`` a new parent and cost; its whole subtree's costs follow."""
        self.children[int(self.parent[node])].remove(node)
        self.children[new_parent].append(node)
        self.parent[node] = new_parent
        change = new_cost - self.cost[node]
        branch = node if new_parent == 0 else int(self.branch[new_parent])
        self.rewires += 1
        stack = [node]
        while stack:
            current = stack.pop()
            self.cost[current] += change
            self.branch[current] = branch
            stack.extend(self.children[current])

    def path_from_root(self, node: int) -> np.ndarray:
        """(K, 3) positions from the root to ``node``."""
        chain = []
        while node >= 0:
            chain.append(node)
            node = int(self.parent[node])
        return self.positions[chain[::-1]].copy()

    def edges(self) -> np.ndarray:
        """(size - 1, 2, 3) every branch as (parent position, child position)."""
        nodes = np.arange(1, self.size)
        return np.stack([self.positions[self.parent[nodes]], self.positions[nodes]], axis=1)

    def _grow(self) -> None:
        capacity = 2 * len(self.cost)
        positions = np.empty((capacity, 3))
        positions[: self.size] = self.positions[: self.size]
        parent = np.full(capacity, -1, dtype=np.int64)
        parent[: self.size] = self.parent[: self.size]
        branch = np.zeros(capacity, dtype=np.int64)
        branch[: self.size] = self.branch[: self.size]
        cost = np.zeros(capacity)
        cost[: self.size] = self.cost[: self.size]
        distances = np.empty((capacity, self.distances.shape[1]))
        distances[: self.size] = self.distances[: self.size]
        self.positions, self.parent, self.branch, self.cost = positions, parent, branch, cost
        self.distances = distances

"""A search tree held in preallocated arrays: positions, parent, cost, children, the
positions each node is linked to, and each node's distances to the obstacles.

Every part of the tree is a numpy array (children and partners as linked lists over arrays),
so that the compiled engine's growth step can read and write it as numpy's does."""

from __future__ import annotations

import numpy as np


class Tree:
    """An RRT* tree rooted at ``root``.

    ``positions`` (capacity, 3), ``parent`` (capacity,) with -1 at the root, ``cost``
    (capacity,) = path length from the root. Only the first ``size`` rows are live; the
    arrays double when full. Children are linked lists over ``first_child``, ``last_child``
    and ``next_sibling`` (capacity,) (-1: none), in the order they were hung, so a rewire can
    push its cost change down the subtree. Partners (the positions a node is linked to in an
    opposite tree) are linked lists over ``partner_first``, ``partner_last`` (capacity,) and
    ``partner_next`` (P,), their positions ``partner_rows`` (P, 3).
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
        self.first_child = np.full(capacity, -1, dtype=np.int64)
        self.last_child = np.full(capacity, -1, dtype=np.int64)
        self.next_sibling = np.full(capacity, -1, dtype=np.int64)
        # Positions each node is linked to in an opposite tree: a rewire must keep those
        # turns flyable too.
        self.partner_first = np.full(capacity, -1, dtype=np.int64)
        self.partner_last = np.full(capacity, -1, dtype=np.int64)
        self.partner_next = np.full(64, -1, dtype=np.int64)
        self.partner_rows = np.empty((64, 3))
        self.partner_count = 0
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

    def make_room(self) -> None:
        """Room for one more node: the arrays double when full."""
        if self.size == len(self.cost):
            self._grow()

    def add(self, point: np.ndarray, distances: np.ndarray, parent: int, cost: float) -> int:
        self.make_room()
        index = self.size
        self.positions[index] = point
        self.distances[index] = distances
        self.parent[index] = parent
        self.branch[index] = index if parent == 0 else self.branch[parent]
        self.cost[index] = cost
        self._hang(index, parent)
        self.size += 1
        return index

    def children_of(self, node: int) -> list[int]:
        """The children of ``node``, in the order they were hung below it."""
        children = []
        child = int(self.first_child[node])
        while child >= 0:
            children.append(child)
            child = int(self.next_sibling[child])
        return children

    def _hang(self, node: int, parent: int) -> None:
        """Append ``node`` to ``parent``'s children."""
        _append(self.first_child, self.last_child, self.next_sibling, parent, node)

    def _unhang(self, node: int, parent: int) -> None:
        """Remove ``node`` from ``parent``'s children."""
        previous, child = -1, int(self.first_child[parent])
        while child != node:
            previous, child = child, int(self.next_sibling[child])
        following = int(self.next_sibling[node])
        if previous < 0:
            self.first_child[parent] = following
        else:
            self.next_sibling[previous] = following
        if following < 0:
            self.last_child[parent] = previous

    def rewire(self, node: int, new_parent: int, new_cost: float) -> None:
        """Give ``node`` a new parent and cost; its whole subtree's costs follow."""
        self._unhang(node, int(self.parent[node]))
        self._hang(node, new_parent)
        self.parent[node] = new_parent
        change = new_cost - self.cost[node]
        branch = node if new_parent == 0 else int(self.branch[new_parent])
        self.rewires += 1
        stack = [node]
        while stack:
            current = stack.pop()
            self.cost[current] += change
            self.branch[current] = branch
            stack.extend(self.children_of(current))

    def add_partners(self, node: int, rows: np.ndarray) -> None:
        """``node`` is linked to the positions ``rows`` (L, 3) of an opposite tree."""
        if len(rows) == 0:
            return
        entries = self._new_entries(rows)
        # The first new entry hangs after the node's last, the others follow it in turn.
        _append(self.partner_first, self.partner_last, self.partner_next, node, int(entries[0]))
        self.partner_next[entries[:-1]] = entries[1:]
        self.partner_last[node] = entries[-1]

    def add_partner_of_each(self, nodes: np.ndarray, row: np.ndarray) -> None:
        """Each of ``nodes`` (L,), all different, is linked to the position ``row`` (3,) of an
        opposite tree."""
        if len(nodes) == 0:
            return
        entries = self._new_entries(np.broadcast_to(row, (len(nodes), 3)))
        tails = self.partner_last[nodes]
        first = tails < 0
        self.partner_first[nodes[first]] = entries[first]
        self.partner_next[tails[~first]] = entries[~first]
        self.partner_last[nodes] = entries

    def partners_of(self, node: int) -> np.ndarray:
        """(K, 3) the positions ``node`` is linked to, in the order they were linked."""
        entries = []
        entry = int(self.partner_first[node])
        while entry >= 0:
            entries.append(entry)
            entry = int(self.partner_next[entry])
        return self.partner_rows[entries]

    def onward(self, node: int) -> np.ndarray:
        """(K, 3) where a path through ``node`` may go on to: its children's positions, then
        its partners'."""
        return np.concatenate([self.positions[self.children_of(node)], self.partners_of(node)])

    def _new_entries(self, rows: np.ndarray) -> np.ndarray:
        """(L,) new partner entries holding ``rows`` (L, 3), each the end of a list so far."""
        self.reserve_partners(len(rows))
        entries = np.arange(self.partner_count, self.partner_count + len(rows))
        self.partner_rows[entries] = rows
        self.partner_next[entries] = -1
        self.partner_count += len(rows)
        return entries

    def reserve_partners(self, added: int) -> None:
        """Room for ``added`` more partners: the arrays double until they fit."""
        needed = self.partner_count + added
        if needed <= len(self.partner_next):
            return
        capacity = len(self.partner_next)
        while capacity < needed:
            capacity *= 2
        rows = np.empty((capacity, 3))
        rows[: self.partner_count] = self.partner_rows[: self.partner_count]
        following = np.full(capacity, -1, dtype=np.int64)
        following[: self.partner_count] = self.partner_next[: self.partner_count]
        self.partner_rows, self.partner_next = rows, following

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
        for name in ("first_child", "last_child", "next_sibling", "partner_first", "partner_last"):
            links = np.full(capacity, -1, dtype=np.int64)
            links[: self.size] = getattr(self, name)[: self.size]
            setattr(self, name, links)


def _append(first: np.ndarray, last: np.ndarray, following: np.ndarray, owner: int, item: int):
    """Append ``item`` to ``owner``'s linked list over ``first``, ``last`` (by owner) and
    ``following`` (by item), -1 marking an end."""
    following[item] = -1
    tail = int(last[owner])
    if tail < 0:
        first[owner] = item
    else:
        following[tail] = item
    last[owner] = item

"""A pair of trees: the bidirectional search between two roots (section 3.2).

Tree a grows from root a toward root b and tree b the other way; a link is a collision-free
segment joining them, and the pair's best path runs over its cheapest link. A single-tree RRT*
(section 3.1) is a pair whose tree b is the lone root b, never grown. The pair also carries what
the samplers read: the roots, C_min, C_best and the informed ellipsoid's frame.
"""

from __future__ import annotations

import math

import numpy as np

from uavplan.geometry import orthonormal_frame, signed_distances
from uavplan.planning.tree import Tree
from uavplan.world import World


class SearchPair:
    """Two trees between ``root_a`` and ``root_b``, their links, and the informed frame."""

    def __init__(
        self,
        world: World,
        root_a: np.ndarray,
        root_b: np.ndarray,
        names: tuple[str, str],
        trees: tuple[Tree, Tree] | None = None,
    ):
        self.world = world
        self.root_a = np.asarray(root_a, float)
        self.root_b = np.asarray(root_b, float)
        self.names = names
        if trees is None:
            distances = signed_distances(world, np.vstack([self.root_a, self.root_b]))
            engine = world.engine
            trees = (
                Tree(self.root_a, distances[0], engine=engine),
                Tree(self.root_b, distances[1], engine=engine),
            )
        self.trees = trees
        axis = self.root_b - self.root_a
        self.c_min = float(np.linalg.norm(axis))
        self.centre = 0.5 * (self.root_a + self.root_b)
        self.frame = orthonormal_frame(axis / self.c_min)  # the informed ellipsoid's frame
        # Links as growing arrays: node in tree a, node in tree b, segment length.
        self._link_a = np.empty(64, dtype=np.int64)
        self._link_b = np.empty(64, dtype=np.int64)
        self._link_length = np.empty(64)
        self.link_count = 0
        self.link_cost = math.inf  # the cheapest path over this pair's own links
        self._refreshed_stamp: tuple[int, int] | None = None  # trees' rewires at the refresh
        self._refreshed_count = 0  # links costed by then
        self._best_value = math.inf  # the cost of _best_link at the last refresh
        self.bound = math.inf  # a path found otherwise (the four-tree incumbent), for C_best

    @property
    def best_cost(self) -> float:
        """C_best: the cheapest known path between the roots."""
        return min(self.link_cost, self.bound)

    @property
    def solved(self) -> bool:
        return self.best_cost < math.inf

    def _reserve(self, added: int) -> None:
        """Room for ``added`` more links: the link arrays double until they fit."""
        while self.link_count + added > len(self._link_length):
            grow = len(self._link_length)
            self._link_a = np.concatenate([self._link_a, np.empty(grow, dtype=np.int64)])
            self._link_b = np.concatenate([self._link_b, np.empty(grow, dtype=np.int64)])
            self._link_length = np.concatenate([self._link_length, np.empty(grow)])

    def add_link(self, index_a: int, index_b: int, length: float) -> None:
        self._reserve(1)
        count = self.link_count
        self._link_a[count], self._link_b[count], self._link_length[count] = (
            index_a,
            index_b,
            length,
        )
        self.link_count += 1
        tree_a, tree_b = self.trees
        tree_a.add_partners(index_a, tree_b.positions[index_b][None])
        tree_b.add_partners(index_b, tree_a.positions[index_a][None])

    def add_links(self, side: int, node: int, ends: np.ndarray, lengths: np.ndarray) -> None:
        """Links from ``node`` of tree ``side`` to each of ``ends`` (L,) of the other tree, of
        ``lengths`` (L,): ``add_link`` for each in turn, in one batch."""
        count, added = self.link_count, len(ends)
        if added == 0:
            return
        self._reserve(added)
        own, far = (self._link_a, self._link_b) if side == 0 else (self._link_b, self._link_a)
        own[count : count + added] = node
        far[count : count + added] = ends
        self._link_length[count : count + added] = lengths
        self.link_count += added
        tree, other = self.trees[side], self.trees[1 - side]
        tree.add_partners(node, other.positions[ends])
        other.add_partner_of_each(ends, tree.positions[node])

    def refresh_best(self) -> None:
        """Recompute C_best over the links (rewiring lowers tree costs, never raises them).

        Only the links added since the last refresh are costed unless a tree was rewired since:
        the others' costs are unchanged then. A tie keeps the earlier link, as an argmin over
        all links would, so the answer is the same as a full recompute."""
        count = self.link_count
        if count == 0:
            return
        stamp = (self.trees[0].rewires, self.trees[1].rewires)
        if stamp == self._refreshed_stamp:
            if count == self._refreshed_count:
                return
            fresh = self.link_costs(self._refreshed_count)
            newest = int(np.argmin(fresh))
            if fresh[newest] < self._best_value:
                self._best_link = self._refreshed_count + newest
                self._best_value = float(fresh[newest])
        else:
            costs = self.link_costs()
            self._best_link = int(np.argmin(costs))
            self._best_value = float(costs[self._best_link])
        self._refreshed_stamp, self._refreshed_count = stamp, count
        self.link_cost = min(self.link_cost, self._best_value)

    @property
    def best_link(self) -> int:
        """The number of the cheapest link at the last refresh (there must be a link)."""
        return self._best_link

    def best_path(self) -> np.ndarray:
        """(K, 3) from root a to root b over the cheapest link."""
        return self.path_over(self._best_link)

    def path_over(self, link: int) -> np.ndarray:
        """(K, 3) from root a to root b over link number ``link``."""
        tree_a, tree_b = self.trees
        a_side = tree_a.path_from_root(self._link_a[link])
        b_side = tree_b.path_from_root(self._link_b[link])[::-1]
        return np.vstack([a_side, b_side])

    def link_costs(self, start: int = 0) -> np.ndarray:
        """(L - start,) the length of the path from root a to root b over each link from
        number ``start`` on."""
        count = self.link_count
        tree_a, tree_b = self.trees
        return (
            tree_a.cost[self._link_a[start:count]]
            + self._link_length[start:count]
            + tree_b.cost[self._link_b[start:count]]
        )

    def next_to_root(self, links: np.ndarray, side: int) -> np.ndarray:
        """(L, 3) the point that the path over each of ``links`` visits right after root a
        (``side`` 0) or right before root b (``side`` 1): where it turns at that root."""
        tree, other = self.trees[side], self.trees[1 - side]
        own = (self._link_a, self._link_b)[side][links]
        far = (self._link_b, self._link_a)[side][links]
        # A link that leaves the root itself turns there toward its node in the other tree.
        return np.where((own == 0)[:, None], other.positions[far], tree.positions[tree.branch[own]])


def tree_pair(first: SearchPair, side_a: int, second: SearchPair, side_b: int) -> SearchPair:
    """A pair of existing trees: tree ``side_a`` of ``first`` as its tree a (flown from its
    root), tree ``side_b`` of ``second`` as its tree b (flown toward its root)."""
    tree_a, tree_b = first.trees[side_a], second.trees[side_b]
    return SearchPair(
        first.world,
        tree_a.root.copy(),
        tree_b.root.copy(),
        (first.names[side_a], second.names[side_b]),
        trees=(tree_a, tree_b),
    )

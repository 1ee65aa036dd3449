"""How the pairs of one search make start-goal paths: the legs, and their join at the middle point.

One or two trees: one pair, whose best link is the path. Four trees (section 4.1): two halves
through the middle point, (T_s, T_m1) and (T_m2, T_g); a path is a link of each, joined at the
middle point by a turn within the yaw limit like every other turn. The ``Joiner``'s deviations
from the paper (``parts.Joiner``) act here: the halves in plain sight linked before any sample,
the middle point released after the first path (T_s and T_g optimise as one start-goal pair),
and links between any start-side and goal-side tree.
"""

from __future__ import annotations

import math

import numpy as np

from uavplan.kinematics import KinematicLimits
from uavplan.planning.pair import SearchPair, tree_pair
from uavplan.planning.parts import Joiner
from uavplan.planning.tree import Tree
from uavplan.planning.validator import MotionValidator

# Links of each half of the four-tree search paired when their cheapest ones turn too sharply
# at the middle point.
CHAIN_CANDIDATES = 64
# Sectors of heading at the middle point in which the cheapest link is also tried at a join.
HEADING_BINS = 72


class Join:
    """The pairs of one search, the legs they solve and the cheapest flyable path through them.

    ``legs``: the pairs whose best link solves each leg (the halves, or the whole for one
    pair); ``direct``: the start-goal pair of the four trees' T_s and T_g (cross links or the
    released middle point); ``cross``: that pair once the middle point is released.
    """

    def __init__(
        self,
        pairs: list[SearchPair],
        joiner: Joiner,
        motion: MotionValidator,
        limits: KinematicLimits,
    ):
        self.pairs = pairs
        self.joiner = joiner
        self.motion = motion
        self.legs: list[list[SearchPair]] = [[pair] for pair in pairs]
        self.direct: SearchPair | None = None
        self.cross: SearchPair | None = None
        four = len(pairs) == 2
        if four and (joiner.cross_links or joiner.release_middle):
            self.direct = tree_pair(pairs[0], 0, pairs[1], 1)
        # The cross pairs each tree also links in (id of the tree -> (pair, side)).
        self._links_of: dict[int, list[tuple[SearchPair, int]]] = {}
        if four and joiner.cross_links and self.direct is not None:
            self._add_cross_pairs(limits, self.direct)
        self._chain_key: tuple | None = None
        self._chain_value: tuple[float, tuple | None] = (math.inf, None)

    def _add_cross_pairs(self, limits: KinematicLimits, direct: SearchPair) -> None:
        """Links between any start-side and any goal-side tree count (cross_links).

        T_m1 and T_m2 share the middle point as their root, so T_s-T_m2 joins the start to the
        middle as T_s-T_m1 does, T_m1-T_g the middle to the goal, and T_s-T_g the start to the
        goal without the middle point: a poor middle point then costs little. In T_s-T_m2 and
        T_m1-T_g a middle tree is flown the other way than it grew, so its edges' climbs become
        descents: those pairs are used only when the climb and descent limits are equal.
        """
        first, last = self.pairs
        if limits.max_climb_deg == limits.max_descent_deg:
            self.legs[0].append(tree_pair(first, 0, last, 0))  # T_s - T_m2
            self.legs[1].append(tree_pair(first, 1, last, 1))  # T_m1 - T_g
        crossing = [pair for leg in self.legs for pair in leg[1:]] + [direct]
        for pair in crossing:
            for side, tree in enumerate(pair.trees):
                self._links_of.setdefault(id(tree), []).append((pair, side))

    def cross_pairs_of(self, tree: Tree) -> list[tuple[SearchPair, int]]:
        """(pair, side) of every cross pair that ``tree`` also links in (cross_links)."""
        return self._links_of.get(id(tree), [])

    @property
    def all_pairs(self) -> list[SearchPair]:
        """Every pair that holds links: the legs' pairs and the start-goal pair."""
        pairs = [pair for leg in self.legs for pair in leg]
        return pairs + [self.direct] if self.direct is not None else pairs

    def link_visible_roots(self) -> None:
        """Solve every half whose roots see each other by the straight link between them,
        before any sample (straight_halves): a half of the four-tree search may lie in plain
        sight, as the whole start-goal line may (which ``plan`` answers without any tree)."""
        if len(self.pairs) < 2 or not self.joiner.straight_halves:
            return
        a = np.vstack([pair.root_a for pair in self.pairs])
        b = np.vstack([pair.root_b for pair in self.pairs])
        visible = self.motion.free(a, b) & self.motion.pitch_ok(0, a, b)
        for pair, seen in zip(self.pairs, visible):
            if seen:
                pair.add_link(0, 0, pair.c_min)
                pair.refresh_best()

    def release(self, bound: float) -> SearchPair | None:
        """Optimise the four-tree path without its middle point (release_middle), once both
        halves are joined: returns the start-goal pair that grows from now on, or None.

        The middle point only serves to find a first path fast (section 4.1); kept as a waypoint
        it caps how short the path can get (docs/baifr.md measures the ablation,
        ``baifr-no-release``). So T_s and T_g continue as one bidirectional, informed pair between start and
        goal — the ellipsoid and the partition cylinder now span start-goal, bounded by the path
        through the middle and by ``bound`` (the incumbent's cost) — and links between them may
        bypass the middle. T_m1 and T_m2 stop growing; the incumbent stays, so the cost never
        rises.
        """
        if not self.joiner.release_middle or self.direct is None:
            return None
        self.cross = self.direct
        self.cross.bound = min(self.chained_cost, bound)
        return self.cross

    def bound_by(self, cost: float) -> None:
        """A path of length ``cost`` was found otherwise (the incumbent): it bounds C_best of
        the pair now growing. The four-tree halves keep their own C_best until the cross pair
        opens."""
        if self.cross is not None:
            self.cross.bound = min(self.cross.bound, cost)
        elif len(self.pairs) == 1:
            self.pairs[0].bound = min(self.pairs[0].bound, cost)

    def refresh(self, grown: Tree) -> None:
        """Only ``grown`` changed (a new node, rewires): refresh the pairs that hold it."""
        for pair in self.all_pairs:
            if grown in pair.trees:
                pair.refresh_best()
        if self.cross is not None:
            self.cross.bound = min(self.cross.bound, self.chained_cost)
            self.cross.refresh_best()

    def leg_solved(self, pair: SearchPair) -> bool:
        """Is the leg that ``pair`` searches for solved (by any of its pairs)?"""
        for leg in self.legs:
            if pair in leg:
                return any(p.solved for p in leg)
        return pair.solved

    @property
    def tree_cost(self) -> float:
        """The cheapest path held in the trees."""
        if self.cross is not None:
            return self.cross.best_cost
        if self.joiner.cross_links and self.direct is not None:
            return min(self.chained_cost, self.direct.best_cost)
        return self.chained_cost

    @property
    def link_cost(self) -> float:
        """The cheapest path over the trees' own links, no bound taken into account: a path
        the refiner may still shorten below the incumbent."""
        if self.cross is not None:
            return self.cross.link_cost
        if len(self.pairs) == 1:
            return self.pairs[0].link_cost
        if self.joiner.cross_links and self.direct is not None:
            return min(self.chained_cost, self.direct.link_cost)
        return self.chained_cost

    def tree_path(self) -> np.ndarray:
        """(K, 3) the cheapest path held in the trees, start to goal."""
        direct = self.cross if self.cross is not None else self.direct
        if direct is not None and direct.link_cost < self.chained_cost:
            return direct.best_path()
        _, links = self.chain()
        if links is None:
            return self.pairs[0].best_path()
        first, second = (pair.path_over(link) for pair, link in links)
        return np.vstack([first, second[1:]])

    @property
    def chained_cost(self) -> float:
        """The best flyable path through the legs in turn (through the middle point for four
        trees): its turn at each join must be within the yaw limit, like every other turn."""
        return self.chain()[0]

    def chain(self) -> tuple[float, tuple | None]:
        """(cost, (pair, link) of each leg) of the cheapest path through the legs whose turn
        at the join is within the limit; (inf, None) when there is none yet, and (its best,
        None) for a single pair (which may be a bound, not a link)."""
        if len(self.pairs) == 1:
            return self.pairs[0].best_cost, None
        if not all(any(pair.link_count for pair in leg) for leg in self.legs):
            return math.inf, None
        # Only a new link or a rewire changes the answer: a new node alone changes neither a
        # link's cost nor the branch it runs along.
        key = tuple(
            (p.link_count, p.trees[0].rewires, p.trees[1].rewires) for leg in self.legs for p in leg
        )
        if key != self._chain_key:
            best: tuple[float, tuple | None] = (math.inf, None)
            for first in self.legs[0]:
                for second in self.legs[1]:
                    if first.link_count and second.link_count:
                        cost, links = self._best_chain(first, second)
                        if cost < best[0]:
                            best = (cost, ((first, links[0]), (second, links[1])))
            self._chain_key, self._chain_value = key, best
        return self._chain_value

    def _best_chain(self, first: SearchPair, second: SearchPair) -> tuple[float, tuple]:
        """The cheapest flyable join of a pair of the first half and one of the second at the
        middle point. The cheapest link of each is tried first; if they turn too sharply at
        the middle point, ``join_candidates`` of each are paired (a conservative search: a
        join it misses is only a longer path found later, never an unflyable one)."""
        best = (first.best_link, second.best_link)
        if self.motion.any_turn:
            return first.link_cost + second.link_cost, best
        costs = (first.link_costs(), second.link_costs())
        links = (np.array([best[0]]), np.array([best[1]]))
        if self._joins_ok(first, second, links)[0, 0]:
            return float(costs[0][best[0]] + costs[1][best[1]]), best
        links = (
            join_candidates(first, costs[0], side=1),
            join_candidates(second, costs[1], side=0),
        )
        ok = self._joins_ok(first, second, links)
        total = np.where(ok, costs[0][links[0]][:, None] + costs[1][links[1]][None, :], np.inf)
        row, column = np.unravel_index(int(np.argmin(total)), total.shape)
        if np.isfinite(total[row, column]):
            return float(total[row, column]), (int(links[0][row]), int(links[1][column]))
        return math.inf, (None, None)

    def _joins_ok(self, first: SearchPair, second: SearchPair, links: tuple) -> np.ndarray:
        """(P, Q) may the path over link links[0][p] of ``first`` go on at the middle point
        over link links[1][q] of ``second``?"""
        before = first.next_to_root(links[0], side=1)
        after = second.next_to_root(links[1], side=0)
        return self.motion.joins_ok(before, first.root_b, after)


def join_candidates(pair: SearchPair, costs: np.ndarray, side: int) -> np.ndarray:
    """Links of ``pair`` worth trying at a join at its root on ``side`` (the middle point):
    the ``CHAIN_CANDIDATES`` cheapest, and the cheapest of each heading its path flies at
    the root (``HEADING_BINS`` sectors, and one for a vertical leg). The turn at a join
    depends on those headings alone, so when the cheapest links all turn too sharply (their
    branches all leave the middle point one way) a dearer branch that leaves it another way
    is still tried; the cheapest links alone miss it however many links pile up."""
    count = len(costs)
    head = cheapest(costs, CHAIN_CANDIDATES)
    if count <= CHAIN_CANDIDATES:
        return head
    links = np.arange(count)
    root = (pair.root_a, pair.root_b)[side]
    beside = pair.next_to_root(links, side)
    # The leg's heading toward the root (side 1: arriving) or away from it (side 0): a sector
    # of either works, since only equal headings share one.
    leg = (beside - root)[:, :2]
    heading = np.arctan2(leg[:, 1], leg[:, 0])
    sector = np.minimum((heading + np.pi) * (HEADING_BINS / (2.0 * np.pi)), HEADING_BINS - 1)
    sector = sector.astype(np.int64)
    sector[np.hypot(leg[:, 0], leg[:, 1]) <= 1e-9 * pair.c_min] = HEADING_BINS
    # The first link (in link order) at each sector's least cost: O(L), no sort of all links.
    least = np.full(HEADING_BINS + 1, np.inf)
    np.minimum.at(least, sector, costs)
    at_least = np.flatnonzero(costs == least[sector])
    _, first = np.unique(sector[at_least], return_index=True)
    # The cheapest first, in their order: a tie between joins goes to them, as before sectors.
    extra = at_least[first]
    return np.concatenate([head, extra[~np.isin(extra, head)]])


def cheapest(costs: np.ndarray, count: int) -> np.ndarray:
    """The indices of the ``count`` smallest of ``costs`` (L,), cheapest first, ties in index
    order: ``np.argsort(costs, kind="stable")[:count]``, without sorting all L (links pile up
    by the hundred thousand while no join at the middle point is flyable)."""
    if len(costs) <= count:
        return np.argsort(costs, kind="stable")
    # Every one of the first ``count`` is at most the count-th smallest value; the stable sort
    # of those candidates, taken in index order, orders them as the full stable sort does.
    threshold = np.partition(costs, count - 1)[count - 1]
    candidates = np.flatnonzero(costs <= threshold)
    return candidates[np.argsort(costs[candidates], kind="stable")[:count]]

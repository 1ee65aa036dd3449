"""The RRT* engine: one loop that grows one, two or four trees, composed of strategies.

A *pair* is a bidirectional search between two roots (section 3.2): tree a grows from root a
toward root b and tree b the other way; a link is a collision-free segment joining them, and
the pair's best path runs over its cheapest link. A single-tree RRT* (section 3.1) is a pair
whose tree b is the lone root b, never grown. The four-tree search of section 4.1 is two
pairs through a middle point: (T_s, T_m1) and (T_m2, T_g).

Each growth step (one sample drawn, counted the same way for every preset):
X_rand from the sampler → X_guided by the guidance (not when X_rand is the target) → X_new by
the step from X_nearest → choose-parent among the neighbours within the RRT* radius
r = min(γ (log n / n)^(1/3), r_max) → rewire → try to link X_new to the opposite tree.
Yaw and pitch limits (eq. 3-6) are enforced on every edge chosen or rewired, and on links.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from uavplan.geometry import points_free
from uavplan.kinematics import KinematicLimits, pitch_within, turn_within
from uavplan.planning.tree import Tree
from uavplan.world import World


class PlannerStatus(str, Enum):
    """How a search ended (after OMPL's PlannerStatus)."""

    SOLVED = "solved"
    NO_PATH = "no path within the budget"
    INVALID_START = "invalid start"
    INVALID_GOAL = "invalid goal"


@dataclass(frozen=True)
class Budget:
    """When to stop: after ``iterations`` samples, after ``time_s`` seconds, or at the first
    path if ``first_solution`` — whichever comes first."""

    iterations: int | None = None
    time_s: float | None = None
    first_solution: bool = False


@dataclass(frozen=True)
class Strategy:
    """A planner as a composition: how many trees, and the sampler, guidance and step."""

    trees: int  # 1, 2 or 4
    sampler: object
    guidance: object
    step: object
    rewire_radius: float  # r_max
    limits: KinematicLimits = KinematicLimits()


@dataclass(frozen=True)
class FirstSolution:
    samples: int
    time_s: float
    length_m: float


@dataclass(frozen=True)
class SearchResult:
    """What a search produced. ``path`` is (N, 3) from start to goal, or None."""

    status: PlannerStatus
    path: np.ndarray | None
    length_m: float
    samples: int
    time_s: float
    first_solution: FirstSolution | None
    nodes: int
    trees: tuple[tuple[str, np.ndarray], ...]  # (name, edges (E, 2, 3))
    middle: np.ndarray | None = None
    notes: tuple[str, ...] = ()
    history: tuple[tuple[int, float, float], ...] = field(default=())  # (samples, time, length)

    @property
    def solved(self) -> bool:
        return self.status is PlannerStatus.SOLVED


class SearchPair:
    """Two trees between ``root_a`` and ``root_b``, their links, and the informed frame."""

    def __init__(
        self, world: World, root_a: np.ndarray, root_b: np.ndarray, names: tuple[str, str]
    ):
        self.world = world
        self.root_a = np.asarray(root_a, float)
        self.root_b = np.asarray(root_b, float)
        self.names = names
        self.trees = (Tree(self.root_a), Tree(self.root_b))
        axis = self.root_b - self.root_a
        self.c_min = float(np.linalg.norm(axis))
        self.centre = 0.5 * (self.root_a + self.root_b)
        self.frame = _frame_along(axis / self.c_min)
        self._link_a: list[int] = []
        self._link_b: list[int] = []
        self._link_length: list[float] = []
        # Partners of linked nodes, per tree, so a rewire never breaks a link's yaw limit.
        self.partners: tuple[dict[int, list[np.ndarray]], dict[int, list[np.ndarray]]] = ({}, {})
        self.best_cost = math.inf

    @property
    def solved(self) -> bool:
        return self.best_cost < math.inf

    def add_link(self, index_a: int, index_b: int, length: float) -> None:
        self._link_a.append(index_a)
        self._link_b.append(index_b)
        self._link_length.append(length)
        tree_a, tree_b = self.trees
        self.partners[0].setdefault(index_a, []).append(tree_b.positions[index_b].copy())
        self.partners[1].setdefault(index_b, []).append(tree_a.positions[index_a].copy())

    def refresh_best(self) -> None:
        """Recompute C_best over all links (rewiring lowers tree costs, never raises them)."""
        if not self._link_a:
            return
        tree_a, tree_b = self.trees
        costs = (
            tree_a.cost[self._link_a] + np.asarray(self._link_length) + tree_b.cost[self._link_b]
        )
        self._best_link = int(np.argmin(costs))
        self.best_cost = min(self.best_cost, float(costs[self._best_link]))

    def best_path(self) -> np.ndarray:
        """(K, 3) from root a to root b over the cheapest link."""
        tree_a, tree_b = self.trees
        a_side = tree_a.path_from_root(self._link_a[self._best_link])
        b_side = tree_b.path_from_root(self._link_b[self._best_link])[::-1]
        return np.vstack([a_side, b_side])


def _frame_along(axis: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose first column is ``axis`` (the informed ellipsoid's frame)."""
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    second = np.cross(axis, helper)
    second /= np.linalg.norm(second)
    return np.column_stack([axis, second, np.cross(axis, second)])


class Search:
    """One run of the engine over a set of pairs."""

    def __init__(
        self, world: World, strategy: Strategy, pairs: list[SearchPair], rng: np.random.Generator
    ):
        self.world = world
        self.strategy = strategy
        self.pairs = pairs
        self.rng = rng
        self.checker = world.segment_checker
        self.connect_distance = strategy.step.max_length
        # γ of RRT* (Karaman & Frazzoli) from the volume of the bounds, with a 10% margin.
        volume = float(np.prod(world.extent))
        self.gamma = (
            1.1 * 2.0 * (4.0 / 3.0) ** (1 / 3) * (volume / (4.0 / 3.0 * math.pi)) ** (1 / 3)
        )
        self.tiny = 1e-9 * world.scale
        # Which trees grow: tree b of a single-tree pair is its goal alone.
        sides = (0,) if strategy.trees == 1 else (0, 1)
        self.growers = [(pair, side) for pair in pairs for side in sides]

    def radius(self, size: int) -> float:
        n = size + 1
        return min(self.gamma * (math.log(n) / n) ** (1 / 3), self.strategy.rewire_radius)

    @property
    def best_cost(self) -> float:
        return sum(pair.best_cost for pair in self.pairs)

    def grow(self, pair: SearchPair, side: int) -> None:
        """One growth step of tree ``side`` of ``pair`` (one sample)."""
        strategy = self.strategy
        world = self.world
        tree, other = pair.trees[side], pair.trees[1 - side]
        target = other.root
        x_rand, is_target = strategy.sampler.sample(self.rng, pair, target)
        x_guided = x_rand if is_target else strategy.guidance.guide(world, x_rand, target)
        nearest = tree.nearest(x_guided)
        x_nearest = tree.positions[nearest]
        x_new = strategy.step.steer(world, x_nearest, x_guided, target, pair.c_min)
        if np.linalg.norm(x_new - x_nearest) <= self.tiny or not points_free(world, x_new)[0]:
            return
        new = self._insert(tree, side, x_new, nearest)
        if new is not None:
            self._link(pair, side, new)

    def _edges_ok(
        self, tree: Tree, side: int, parents: np.ndarray, child: np.ndarray
    ) -> np.ndarray:
        """(K,) may ``child`` hang below each of ``parents`` (kinematics only)?"""
        limits = self.strategy.limits
        positions = tree.positions[parents]
        children = np.broadcast_to(child, positions.shape)
        # Tree b is flown toward its root: its edges run child → parent.
        ok = (
            pitch_within(positions, children, limits)
            if side == 0
            else pitch_within(children, positions, limits)
        )
        grand = tree.parent[parents]
        has_grand = grand >= 0
        if has_grand.any():
            ok[has_grand] &= turn_within(
                tree.positions[grand[has_grand]], positions[has_grand], children[has_grand], limits
            )
        return ok

    def _insert(self, tree: Tree, side: int, x_new: np.ndarray, nearest: int) -> int | None:
        squared = tree.squared_distances(x_new)
        radius = self.radius(tree.size)
        near = np.flatnonzero(squared <= radius * radius)
        if nearest not in near:
            near = np.append(near, nearest)
        distance = np.sqrt(squared[near])
        free = self.checker.free(tree.positions[near], np.broadcast_to(x_new, (len(near), 3)))
        valid = free & self._edges_ok(tree, side, near, x_new)
        if not valid.any():
            return None
        through = np.where(valid, tree.cost[near] + distance, np.inf)
        best = int(np.argmin(through))
        new = tree.add(x_new, int(near[best]), float(through[best]))
        # Rewire: neighbours that get cheaper through X_new, over a free, flyable edge.
        cost_new = tree.cost[new]
        cheaper = free & (cost_new + distance < tree.cost[near] - self.tiny)
        cheaper[best] = False
        for index in np.flatnonzero(cheaper):
            self._try_rewire(tree, side, int(near[index]), new, cost_new + float(distance[index]))
        return new

    def _try_rewire(self, tree: Tree, side: int, node: int, new: int, cost: float) -> None:
        limits = self.strategy.limits
        x_new, x_node = tree.positions[new], tree.positions[node]
        a, b = (x_new, x_node) if side == 0 else (x_node, x_new)
        if not pitch_within(a[None], b[None], limits)[0]:
            return
        parent_of_new = int(tree.parent[new])
        if (
            parent_of_new >= 0
            and not turn_within(
                tree.positions[parent_of_new][None], x_new[None], x_node[None], limits
            )[0]
        ):
            return
        # The turn at the rewired node toward each child (and link partner) must stay flyable.
        onward = [tree.positions[c] for c in tree.children[node]]
        onward += self._partners_of(tree, node)
        if onward:
            onward = np.array(onward)
            count = len(onward)
            if not turn_within(
                np.broadcast_to(x_new, (count, 3)),
                np.broadcast_to(x_node, (count, 3)),
                onward,
                limits,
            ).all():
                return
        tree.rewire(node, new, cost)

    def _partners_of(self, tree: Tree, node: int) -> list[np.ndarray]:
        for pair in self.pairs:
            for side in (0, 1):
                if pair.trees[side] is tree:
                    return pair.partners[side].get(node, [])
        return []

    def _link(self, pair: SearchPair, side: int, new: int) -> None:
        """Try to join X_new to the opposite tree, then, from the node it reached, choose the
        cheapest way back into this tree (choose-parent applied to the link itself)."""
        reached = self._links_from(pair, side, new, self.connect_distance)
        if reached is not None:
            self._links_from(pair, 1 - side, reached, self.connect_distance)
        pair.refresh_best()

    def _links_from(self, pair: SearchPair, side: int, node: int, reach: float) -> int | None:
        """Add every free, flyable link from ``node`` of tree ``side`` to the other tree within
        ``reach``; return the other tree's end of the cheapest one (None if none)."""
        tree, other = pair.trees[side], pair.trees[1 - side]
        x_node = tree.positions[node]
        squared = other.squared_distances(x_node)
        ends_index = np.flatnonzero(squared <= reach * reach)
        if len(ends_index) == 0:
            return None
        length = np.sqrt(squared[ends_index])
        free = self.checker.free(
            other.positions[ends_index], np.broadcast_to(x_node, (len(ends_index), 3))
        )
        if not free.any():
            return None
        ends_index, length = ends_index[free], length[free]
        limits = self.strategy.limits
        ends = other.positions[ends_index]
        starts = np.broadcast_to(x_node, ends.shape)
        # Flight runs from the a side to the b side.
        ok = pitch_within(starts, ends, limits) if side == 0 else pitch_within(ends, starts, limits)
        parent = int(tree.parent[node])
        if parent >= 0:
            ok &= turn_within(
                np.broadcast_to(tree.positions[parent], ends.shape), starts, ends, limits
            )
        beyond = other.parent[ends_index]
        has = beyond >= 0
        if has.any():
            ok[has] &= turn_within(starts[has], ends[has], other.positions[beyond[has]], limits)
        if not ok.any():
            return None
        for index in np.flatnonzero(ok):
            end = int(ends_index[index])
            if side == 0:
                pair.add_link(node, end, float(length[index]))
            else:
                pair.add_link(end, node, float(length[index]))
        through = np.where(ok, other.cost[ends_index] + length, np.inf)
        return int(ends_index[int(np.argmin(through))])

    def run(self, budget: Budget, clock_start: float) -> tuple[int, FirstSolution | None, list]:
        """Grow until the budget ends. Returns samples drawn, the first solution, the history."""
        samples = 0
        first: FirstSolution | None = None
        history: list[tuple[int, float, float]] = []
        best = math.inf
        turn = 0
        limit = budget.iterations
        deadline = None if budget.time_s is None else clock_start + budget.time_s
        while limit is None or samples < limit:
            if deadline is not None and time.perf_counter() >= deadline:
                break
            # While searching, only unsolved pairs grow (the dual-path balance of section 4.1).
            growers = [g for g in self.growers if not g[0].solved] or self.growers
            pair, side = growers[turn % len(growers)]
            turn += 1
            self.grow(pair, side)
            samples += 1
            for other in self.pairs:
                other.refresh_best()
            cost = self.best_cost
            if cost < best:
                best = cost
                elapsed = time.perf_counter() - clock_start
                history.append((samples, elapsed, cost))
                if first is None:
                    first = FirstSolution(samples, elapsed, cost)
                    if budget.first_solution:
                        break
        return samples, first, history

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

Before the first sample, a pair whose roots see each other is solved by the straight link
between them. With ``Strategy.prune`` (baifr), every time the trees hold a shorter path it is
pruned by the triangle inequality (section 4.5) and, if still flyable, kept as the incumbent.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from uavplan.geometry import inflation, signed_distances
from uavplan.kinematics import KinematicLimits, path_within
from uavplan.planning.pair import SearchPair, tree_pair
from uavplan.planning.problem import Budget, FirstSolution
from uavplan.planning.tree import Tree
from uavplan.planning.validator import MotionValidator
from uavplan.planning.validator import repeat_rows as _stack
from uavplan.polyline import path_length, prune_path, sample_polyline, shorten_path
from uavplan.world import World

if TYPE_CHECKING:
    from uavplan.planning.guidance import Guidance
    from uavplan.planning.samplers import Sampler
    from uavplan.planning.steps import Step

# Links of each half of the four-tree search paired when their cheapest ones turn too sharply
# at the middle point.
CHAIN_CANDIDATES = 64
# Sectors of heading at the middle point in which the cheapest link is also tried at a join.
HEADING_BINS = 72


@dataclass(frozen=True)
class Strategy:
    """A planner as a composition: how many trees, and the sampler, guidance and step."""

    trees: int  # 1, 2 or 4
    sampler: Sampler  # a samplers.BackoffSampler with target_backoff
    guidance: Guidance
    step: Step
    rewire_radius: float  # r_max
    limits: KinematicLimits = KinematicLimits()
    prune: bool = False  # prune each new path by the triangle inequality (section 4.5)
    # Deviations from the paper's algorithm (each measured in docs/baifr.md):
    straight_halves: bool = False  # a pair whose roots see each other is one straight link
    release_middle: bool = False  # after the first path, T_s-T_g optimise without the middle
    cross_links: bool = False  # a link between any start-side and goal-side tree is a path
    target_backoff: bool = False  # eq. 7's target share halves per failed step toward it
    backoff_uniform: bool = False  # ... to a sample uniform over the bounds (else eq. 7's)
    prune_spacing: float | None = None  # prune again with legs cut to this (shortcut corners)
    long_links: int = 0  # X_new also tries links to this many nearest opposite nodes, any length
    guidance_backoff: bool = False  # no guidance while steps toward the target fail
    shorten_sweeps: int = 0  # each incumbent is also pulled taut by this many sweeps
    taut_spacing: float | None = None  # ... its legs cut to this first (None: 0.05 × scale)
    blocked_uniform: bool = False  # every random point uniform while steps toward the target fail
    # While blocked, once a tree has grown: a share of those points from the bridge test.
    bridge: bool = False
    # While searching, a tree more than this many times the other's size gives the other its
    # turn (balanced growth); 0: the two trees of a pair strictly alternate.
    balance: float = 0.0


# Nodes a tree holds before its blocked samples may come from the bridge test (bridge).
BRIDGE_MIN_NODES = 20
# Balanced growth (Strategy.balance): a larger tree gives its turn away only while the other has
# had fewer than this many turns in a row, so it still grows once in every few turns.
BALANCE_RUN = 3


class Search:
    """One run of the engine over a set of pairs."""

    def __init__(
        self, world: World, strategy: Strategy, pairs: list[SearchPair], rng: np.random.Generator
    ):
        self.world = world
        self.strategy = strategy
        self.pairs = pairs
        self.rng = rng
        # Every edge's segment test and kinematic limits, counted (choose-parent, rewiring,
        # links, the joins at the middle point).
        self.motion = MotionValidator.for_world(world, strategy.limits)
        self.connect_distance = strategy.step.max_length
        # γ of RRT* (Karaman & Frazzoli) from the volume of the bounds, with a 10% margin.
        volume = float(np.prod(world.extent))
        self.gamma = (
            1.1 * 2.0 * (4.0 / 3.0) ** (1 / 3) * (volume / (4.0 / 3.0 * math.pi)) ** (1 / 3)
        )
        self.tiny = 1e-9 * world.scale
        self.inflation = inflation(world)
        # Which trees grow: tree b of a single-tree pair is its goal alone.
        sides = (0,) if strategy.trees == 1 else (0, 1)
        self.growers = [(pair, side) for pair in pairs for side in sides]
        # After the four-tree search's first path: T_s and T_g as one start-goal pair.
        self.cross: SearchPair | None = None
        # The pairs whose best link solves each leg (the halves, or the whole for 1-2 trees),
        # and the start-goal pair of the four trees' T_s and T_g (cross_links or release).
        self.legs: list[list[SearchPair]] = [[pair] for pair in pairs]
        self.direct: SearchPair | None = None
        if len(pairs) == 2 and (strategy.cross_links or strategy.release_middle):
            self.direct = tree_pair(pairs[0], 0, pairs[1], 1)
        self.links_of: dict[int, list[tuple[SearchPair, int]]] = {}
        if len(pairs) == 2 and strategy.cross_links:
            self._add_cross_pairs()
        # Failed steps toward the target in a row, per tree (target_backoff).
        self.target_failures: dict[int, int] = {}
        # Unused bridge-test points, shared by the trees (strategy.bridge; the sampler refills).
        self.bridge_points: list = []
        # A pruned path (strategy.prune) cheaper than any in the trees: (K, 3) and its length.
        self.incumbent: np.ndarray | None = None
        self.incumbent_cost = math.inf
        # After the first path (the refine phase): each new pruned path is also pulled taut.
        self.refining = False
        self.pruned_cost = math.inf
        self._chain_key: tuple | None = None
        self._chain_value: tuple[float, tuple | None] = (math.inf, None)

    def radius(self, size: int) -> float:
        n = size + 1
        return min(self.gamma * (math.log(n) / n) ** (1 / 3), self.strategy.rewire_radius)

    def _add_cross_pairs(self) -> None:
        """Links between any start-side and any goal-side tree count (cross_links).

        T_m1 and T_m2 share the middle point as their root, so T_s-T_m2 joins the start to the
        middle as T_s-T_m1 does, T_m1-T_g the middle to the goal, and T_s-T_g the start to the
        goal without the middle point: a poor middle point then costs little. In T_s-T_m2 and
        T_m1-T_g a middle tree is flown the other way than it grew, so its edges' climbs become
        descents: those pairs are used only when the climb and descent limits are equal.
        """
        first, last = self.pairs
        limits = self.strategy.limits
        if limits.max_climb_deg == limits.max_descent_deg:
            self.legs[0].append(tree_pair(first, 0, last, 0))  # T_s - T_m2
            self.legs[1].append(tree_pair(first, 1, last, 1))  # T_m1 - T_g
        crossing = [pair for leg in self.legs for pair in leg[1:]] + [self.direct]
        for pair in crossing:
            for side, tree in enumerate(pair.trees):
                self.links_of.setdefault(id(tree), []).append((pair, side))

    @property
    def all_pairs(self) -> list[SearchPair]:
        """Every pair that holds links: the legs' pairs and the start-goal pair."""
        pairs = [pair for leg in self.legs for pair in leg]
        return pairs + [self.direct] if self.direct is not None else pairs

    @property
    def chained_cost(self) -> float:
        """The best flyable path through the legs in turn (through the middle point for four
        trees): its turn at each join must be within the yaw limit, like every other turn."""
        return self._chain()[0]

    def _chain(self) -> tuple[float, tuple | None]:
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
        the middle point, ``_join_candidates`` of each are paired (a conservative search: a
        join it misses is only a longer path found later, never an unflyable one)."""
        links = (np.array([first.best_link]), np.array([second.best_link]))
        if self.motion.any_turn:
            return first.link_cost + second.link_cost, (first.best_link, second.best_link)
        costs = (first.link_costs(), second.link_costs())
        for attempt in range(2):
            if attempt == 1:
                links = (
                    _join_candidates(first, costs[0], side=1),
                    _join_candidates(second, costs[1], side=0),
                )
            before = first.next_to_root(links[0], side=1)
            after = second.next_to_root(links[1], side=0)
            ok = self.motion.joins_ok(before, first.root_b, after)
            total = np.where(ok, costs[0][links[0]][:, None] + costs[1][links[1]][None, :], np.inf)
            row, column = np.unravel_index(int(np.argmin(total)), total.shape)
            if np.isfinite(total[row, column]):
                return float(total[row, column]), (int(links[0][row]), int(links[1][column]))
        return math.inf, (None, None)

    @property
    def tree_cost(self) -> float:
        """The cheapest path held in the trees."""
        if self.cross is not None:
            return self.cross.best_cost
        if self.strategy.cross_links and self.direct is not None:
            return min(self.chained_cost, self.direct.best_cost)
        return self.chained_cost

    @property
    def solved(self) -> bool:
        return self.best_cost < math.inf

    def _leg_solved(self, pair: SearchPair) -> bool:
        """Is the leg that ``pair`` searches for solved (by any of its pairs)?"""
        for leg in self.legs:
            if pair in leg:
                return any(p.solved for p in leg)
        return pair.solved

    @property
    def best_cost(self) -> float:
        return min(self.tree_cost, self.incumbent_cost)

    def tree_path(self) -> np.ndarray:
        """(K, 3) the cheapest path held in the trees, start to goal."""
        direct = self.cross if self.cross is not None else self.direct
        if direct is not None and direct.link_cost < self.chained_cost:
            return direct.best_path()
        _, links = self._chain()
        if links is None:
            return self.pairs[0].best_path()
        first, second = (pair.path_over(link) for pair, link in links)
        return np.vstack([first, second[1:]])

    def best_path(self) -> np.ndarray:
        """(K, 3) the cheapest path found, start to goal."""
        # A tie (pruning dropped only collinear points) goes to the pruned path: fewer points.
        if self.incumbent is not None and self.incumbent_cost <= self.tree_cost + self.tiny:
            return self.incumbent.copy()
        return self.tree_path()

    def _prune_tree_path(self) -> None:
        """Prune the trees' new best path (section 4.5) and keep it if it is the shortest yet.

        A pruned path is kept only if it is still flyable: a jump can turn more sharply than
        the legs it replaces. Its length bounds C_best of the pair now growing, so the informed
        ellipsoid shrinks to it.
        """
        path = prune_path(self.world, self.tree_path())
        if self.strategy.prune_spacing is not None:
            path = self._prune_densified(path)
        cost = path_length(path)
        if self.refining and self.strategy.shorten_sweeps and cost < self.pruned_cost:
            # Only a pruned path better than every earlier one is worth pulling taut.
            self.pruned_cost = cost
            path = self._shortened(path)
            cost = path_length(path)
        if cost >= self.incumbent_cost or not path_within(path, self.strategy.limits):
            return
        self._keep_incumbent(path, cost)

    def _keep_incumbent(self, path: np.ndarray, cost: float) -> None:
        """Make the flyable ``path`` of length ``cost`` the incumbent; it bounds C_best."""
        self.incumbent, self.incumbent_cost = path, cost
        # The four-tree halves keep their own C_best until the cross pair opens (bounded then).
        if self.cross is not None:
            self.cross.bound = min(self.cross.bound, cost)
        elif len(self.pairs) == 1:
            self.pairs[0].bound = min(self.pairs[0].bound, cost)

    def _prune_densified(self, path: np.ndarray) -> np.ndarray:
        """(K, 3) ``path`` cut into legs of at most ``prune_spacing`` and pruned again.

        The triangle inequality only jumps between a path's vertices; with points along the
        legs a jump may leave a leg part-way and cut the corner at a vertex, which a tree's
        first path through the middle point (two legs, in sight of both ends) always has.
        """
        dense = prune_path(self.world, sample_polyline(path, self.strategy.prune_spacing))
        return dense if path_length(dense) < path_length(path) else path

    def _shorten_incumbent(self) -> None:
        """Pull the first path taut as the refine phase starts (shorten_sweeps)."""
        path = self._shortened(self.incumbent)  # flyable: _shortened keeps only such paths
        cost = path_length(path)
        if cost < self.incumbent_cost:
            self._keep_incumbent(path, cost)
        self.pruned_cost = min(self.pruned_cost, self.incumbent_cost)

    def _shortened(self, path: np.ndarray) -> np.ndarray:
        """(K, 3) ``path`` cut into legs of at most ``taut_spacing``, its vertices pulled taut
        (``shorten_path``) and pruned again, if that is shorter and flyable; else ``path``."""
        spacing = self.strategy.taut_spacing or 0.05 * self.world.scale
        dense = sample_polyline(path, spacing)
        taut = prune_path(self.world, shorten_path(self.world, dense, self.strategy.shorten_sweeps))
        if path_length(taut) < path_length(path) and path_within(taut, self.strategy.limits):
            return taut
        return path

    def _open_cross_pair(self) -> None:
        """Optimise the four-tree path without its middle point.

        The middle point only serves to find a first path fast (section 4.1); kept as a waypoint
        it caps how short the path can get (measured: 15.05 m against 14.68 m on envs/A after
        30 s). So once both halves are joined, T_s and T_g continue as one bidirectional,
        informed pair between start and goal — the ellipsoid and the partition cylinder now span
        start-goal, bounded by the incumbent through the middle — and links between them may
        bypass the middle. T_m1 and T_m2 stop growing; the incumbent stays, so the cost never
        rises.
        """
        self.cross = self.direct
        self.cross.bound = min(self.chained_cost, self.incumbent_cost)
        self.growers = [(self.cross, 0), (self.cross, 1)]
        for tree in self.cross.trees:
            tree.blocked_toward_target.clear()  # their target is now the far root
            self.target_failures.pop(id(tree), None)

    def _balanced_side(self, pair: SearchPair, side: int, run_of: tuple[int, int]) -> int:
        """The side of ``pair`` to grow on ``side``'s turn (``Strategy.balance``).

        A tree more than ``balance`` times the other's size gives the other its turn, as
        balanced bidirectional RRTs extend the smaller tree: a tree that is boxed in (its
        steps fail, so it stays small) gets more of the samples instead of the open tree
        growing on alone. Not while the other has had ``BALANCE_RUN`` turns in a row (``run_of``:
        the last grown side and its turns in a row), so a tree that cannot grow never starves
        the other (in a steady state the smaller tree takes three turns of every four).
        """
        ratio = self.strategy.balance
        other = 1 - side
        if (
            ratio > 0
            and pair.trees[side].size > ratio * pair.trees[other].size
            and not (run_of[0] == other and run_of[1] >= BALANCE_RUN)
        ):
            return other
        return side

    def grow(self, pair: SearchPair, side: int) -> None:
        """One growth step of tree ``side`` of ``pair`` (one sample)."""
        strategy = self.strategy
        world = self.world
        tree, other = pair.trees[side], pair.trees[1 - side]
        target = other.root
        if strategy.blocked_uniform and self._target_blocked(tree):
            # Eq. 7's centre region lies around the line to the target: while that way is
            # blocked its points heap up in front of the obstacle, like the target's own, so a
            # random point is drawn uniform instead (eq. 7's choice of region is still drawn).
            x_rand, is_target, rand_distances = strategy.sampler.sample(
                self.rng, pair, target, uniform=True, bridge=self._bridge_pool(tree)
            )
        else:
            x_rand, is_target, rand_distances = strategy.sampler.sample(self.rng, pair, target)
        # The node nearest to the target, if the backoff asked for it: a target sample that
        # stands steers from it (unguided, X_guided is the target).
        toward_target = None
        if is_target and strategy.target_backoff and strategy.trees > 1:
            toward_target = tree.nearest(target)
            if self._back_off(tree, target, toward_target):
                toward_target = None
                x_rand, is_target, rand_distances = strategy.sampler.free_sample(
                    self.rng, pair, strategy.backoff_uniform, self._bridge_pool(tree)
                )
        # Eq. 10 pulls X_rand toward the target; while the way there is blocked (the last step
        # toward it failed) that pull heaps samples against the obstacle in between and the
        # repulsion pushes them away from the gaps in it, so they are left unguided.
        guided = not is_target
        if guided and strategy.guidance_backoff and self._target_blocked(tree):
            guided = False
        x_guided = (
            strategy.guidance.guide(world, x_rand, target, rand_distances) if guided else x_rand
        )
        nearest = tree.nearest(x_guided) if toward_target is None else toward_target
        # Steering from a node toward the target is deterministic: once it has landed in an
        # obstacle it always will, so the sample is counted but not recomputed.
        if is_target and nearest in tree.blocked_toward_target:
            self._target_step_done(tree, False)
            return
        x_nearest = tree.positions[nearest]
        x_new = strategy.step.steer(
            world, x_nearest, tree.distances[nearest], x_guided, target, pair.c_min
        )
        distances = signed_distances(world, x_new)[0]
        if (
            np.dot(x_new - x_nearest, x_new - x_nearest) <= self.tiny**2
            or not world.contains(x_new)
            or (len(distances) and distances.min() < self.inflation)
        ):
            if is_target:
                tree.blocked_toward_target.add(nearest)
                self._target_step_done(tree, False)
            return
        # The links X_new may make to the opposite tree are tested with its parent edges, in
        # one batched call: each call's fixed cost is that of dozens of segments.
        squared = other.squared_distances(x_new)
        ends = (squared <= self.connect_distance**2).nonzero()[0]
        if strategy.long_links:
            # The segment test is exact at any length: links to the opposite tree's few
            # nearest nodes, however far, cost a few segments more in the same call and join
            # the trees as soon as they see each other (what RRT-Connect's greedy extension
            # reaches step by step).
            count = strategy.long_links
            closest = (
                np.argpartition(squared, count - 1)[:count]
                if len(squared) > count
                else np.arange(len(squared))
            )
            far = closest[squared[closest] > self.connect_distance**2]
            if len(far):
                ends = np.concatenate([ends, far])
        new, ends_free = self._insert(
            tree, side, x_new, distances, nearest, other.positions[ends], other.distances[ends]
        )
        if is_target:
            self._target_step_done(tree, new is not None)
        if new is not None:
            self._link(pair, side, new, (ends, np.sqrt(squared[ends]), ends_free))
            for cross, cross_side in self.links_of.get(id(tree), ()):
                self._link(cross, cross_side, new, None)

    def _bridge_pool(self, tree: Tree) -> list | None:
        """The bridge-test points for a blocked ``tree``'s free samples (``Strategy.bridge``),
        or None. Only once the tree holds ``BRIDGE_MIN_NODES``: a search that joins within a
        few dozen samples (streets, forests) has no narrow passage worth the test's cost."""
        if self.strategy.bridge and tree.size >= BRIDGE_MIN_NODES and self._target_blocked(tree):
            return self.bridge_points
        return None

    def _back_off(self, tree: Tree, target: np.ndarray, nearest: int | None = None) -> bool:
        """Should a drawn target give way to a free random point (target_backoff)?

        Eq. 7 aims 1 − P2 of the samples at the target. Where the way there is blocked (a wall,
        a building) those samples are wasted, so the target's share halves with every step
        toward it that failed in a row, and the target gives way at once when the step from
        the tree's node nearest to it is already known to fail. ``nearest``: the tree's node
        nearest to ``target``, if known.
        """
        if self.strategy.trees == 1:
            return False
        if nearest is None:
            nearest = tree.nearest(target)
        if nearest in tree.blocked_toward_target:
            return True
        failures = self.target_failures.get(id(tree), 0)
        return failures > 0 and self.rng.random() >= 0.5**failures

    def _target_blocked(self, tree: Tree) -> bool:
        """Has the tree's last step toward its target failed (target_backoff counts them)?"""
        return self.target_failures.get(id(tree), 0) > 0

    def _target_step_done(self, tree: Tree, added: bool) -> None:
        if self.strategy.target_backoff:
            self.target_failures[id(tree)] = (
                0 if added else self.target_failures.get(id(tree), 0) + 1
            )

    def _insert(
        self,
        tree: Tree,
        side: int,
        x_new: np.ndarray,
        distances: np.ndarray,
        nearest: int,
        also: np.ndarray,
        also_distances: np.ndarray,
    ) -> tuple[int | None, np.ndarray]:
        """Add X_new below its cheapest valid parent and rewire. Returns the new node's index
        (None if no parent is valid) and whether each segment X_new→``also`` (L, 3) is free
        (``also_distances`` (L, M): their ends' signed distances, for the segment checker)."""
        squared = tree.squared_distances(x_new)
        radius = self.radius(tree.size)
        near = (squared <= radius * radius).nonzero()[0]
        if not (near == nearest).any():
            near = np.append(near, nearest)
        distance = np.sqrt(squared[near])
        ends = np.concatenate([tree.positions[near], also])
        free_all = self.motion.free(
            ends,
            _stack(x_new, len(ends)),
            np.concatenate([tree.distances[near], also_distances]),
            distances,
        )
        free, also_free = free_all[: len(near)], free_all[len(near) :]
        # Tree b is flown toward its root: the validator swaps its edges' direction.
        valid = free & self.motion.edges_ok(
            side,
            tree.positions[near],
            _stack(x_new, len(near)),
            before=(tree.positions, tree.parent[near]),
        )
        if not valid.any():
            return None, also_free
        through = np.where(valid, tree.cost[near] + distance, np.inf)
        best = int(through.argmin())
        new = tree.add(x_new, distances, int(near[best]), float(through[best]))
        # Rewire: neighbours that get cheaper through X_new, over a free, flyable edge.
        cost_new = tree.cost[new]
        cheaper = free & (cost_new + distance < tree.cost[near] - self.tiny)
        cheaper[best] = False
        if cheaper.any():
            self._rewire(tree, side, new, near[cheaper], cost_new + distance[cheaper])
        return new, also_free

    def _rewire(
        self, tree: Tree, side: int, new: int, nodes: np.ndarray, costs: np.ndarray
    ) -> None:
        """Hang each of ``nodes`` below ``new`` at ``costs`` where that is still cheaper and the
        edge new→node, the turn at new and the turns onward from each node stay flyable."""
        x_new = tree.positions[new]
        x_nodes = tree.positions[nodes]
        starts = _stack(x_new, len(x_nodes))
        parent_of_new = int(tree.parent[new])
        ok = self.motion.edges_ok(
            side,
            starts,
            x_nodes,
            before=tree.positions[parent_of_new] if parent_of_new >= 0 else None,
        )
        for index in ok.nonzero()[0]:
            node = int(nodes[index])
            # An earlier rewire in this loop may already have made the node cheaper.
            if costs[index] >= tree.cost[node] - self.tiny:
                continue
            onward = [tree.positions[c] for c in tree.children[node]] + tree.partners.get(node, [])
            if onward:
                onward = np.array(onward)
                count = len(onward)
                if not self.motion.turns_ok(
                    _stack(x_new, count), _stack(x_nodes[index], count), onward
                ).all():
                    continue
            tree.rewire(node, new, float(costs[index]))

    def _link(
        self, pair: SearchPair, side: int, new: int, candidates: tuple[np.ndarray, ...]
    ) -> None:
        """Try to join X_new to the opposite tree (``candidates``: the opposite nodes within
        reach, their distances and free flags), then, from the node it reached, choose the
        cheapest way back into this tree (choose-parent applied to the link itself)."""
        reached = self._links_from(pair, side, new, candidates)
        if reached is not None:
            self._links_from(pair, 1 - side, reached)
        pair.refresh_best()

    def _links_from(
        self,
        pair: SearchPair,
        side: int,
        node: int,
        candidates: tuple[np.ndarray, ...] | None = None,
    ) -> int | None:
        """Add every free, flyable link from ``node`` of tree ``side`` to the other tree within
        the connect distance; return the other tree's end of the cheapest one (None if none).
        ``candidates`` = (ends (L,), lengths (L,), free (L,)) when already tested."""
        tree, other = pair.trees[side], pair.trees[1 - side]
        x_node = tree.positions[node]
        if candidates is None:
            squared = other.squared_distances(x_node)
            ends_index = (squared <= self.connect_distance**2).nonzero()[0]
            if len(ends_index) == 0:
                return None
            length = np.sqrt(squared[ends_index])
            free = self.motion.free(
                other.positions[ends_index],
                _stack(x_node, len(ends_index)),
                other.distances[ends_index],
                tree.distances[node],
            )
        else:
            ends_index, length, free = candidates
            if len(ends_index) == 0:
                return None
        if not free.any():
            return None
        ends_index, length = ends_index[free], length[free]
        ends = other.positions[ends_index]
        parent = int(tree.parent[node])
        # Flight runs from the a side to the b side: the validator swaps for tree b.
        ok = self.motion.edges_ok(
            side,
            _stack(x_node, len(ends)),
            ends,
            before=tree.positions[parent] if parent >= 0 else None,
            after=(other.positions, other.parent[ends_index]),
        )
        if not ok.any():
            return None
        picked = ok.nonzero()[0]
        pair.add_links(side, node, ends_index[picked], length[picked])
        through = np.where(ok, other.cost[ends_index] + length, np.inf)
        return int(ends_index[int(through.argmin())])

    def _link_visible_roots(self) -> None:
        """Solve every pair whose roots see each other by the straight link between them,
        before any sample: a half of the four-tree search may lie in plain sight, as the whole
        start-goal line may (which ``plan`` answers without any tree)."""
        a = np.vstack([pair.root_a for pair in self.pairs])
        b = np.vstack([pair.root_b for pair in self.pairs])
        visible = self.motion.free(a, b) & self.motion.pitch_ok(0, a, b)
        for pair, seen in zip(self.pairs, visible):
            if seen:
                pair.add_link(0, 0, pair.c_min)
                pair.refresh_best()

    def run(self, budget: Budget, clock_start: float) -> tuple[int, FirstSolution | None, list]:
        """Grow until the budget ends. Returns samples drawn, the first solution, the history."""
        samples = 0
        first: FirstSolution | None = None
        history: list[tuple[int, float, float]] = []
        best = math.inf
        best_in_trees = math.inf
        turn = 0
        run_of = (-1, 0)  # (side, turns in a row) of the last growth, for balanced growth
        limit = budget.iterations
        deadline = None if budget.time_s is None else clock_start + budget.time_s
        if len(self.pairs) > 1 and self.strategy.straight_halves:
            self._link_visible_roots()
        while True:
            if self.strategy.prune and self.tree_cost < best_in_trees:
                best_in_trees = self.tree_cost
                self._prune_tree_path()
            cost = self.best_cost
            if cost < best:
                best = cost
                elapsed = time.perf_counter() - clock_start
                history.append((samples, elapsed, cost))
                if first is None:
                    first = FirstSolution(samples, elapsed, cost)
                    if budget.first_solution:
                        break
                    most, until = budget.refine_ends(samples, elapsed)
                    limit = min(math.inf if limit is None else limit, most)
                    deadline = min(math.inf if deadline is None else deadline, clock_start + until)
                    if self.strategy.release_middle and self.direct is not None:
                        self._open_cross_pair()
                    if self.strategy.shorten_sweeps and self.incumbent is not None:
                        self.refining = True
                        self._shorten_incumbent()
            if limit is not None and samples >= limit:
                break
            if deadline is not None and time.perf_counter() >= deadline:
                break
            # While searching, only unsolved pairs grow (the dual-path balance of section 4.1).
            growers = [g for g in self.growers if not self._leg_solved(g[0])] or self.growers
            pair, side = growers[turn % len(growers)]
            turn += 1
            if first is None and len(growers) == 2 and growers[0][0] is growers[1][0]:
                side = self._balanced_side(pair, side, run_of)
            run_of = (side, run_of[1] + 1) if run_of[0] == side else (side, 1)
            self.grow(pair, side)
            samples += 1
            # Only the grown tree changed (new node, rewires); refresh the pairs that hold it.
            grown = pair.trees[side]
            for other in self.all_pairs:
                if grown in other.trees:
                    other.refresh_best()
            if self.cross is not None:
                self.cross.bound = min(self.cross.bound, self.chained_cost)
                self.cross.refresh_best()
        return samples, first, history


def _join_candidates(pair: SearchPair, costs: np.ndarray, side: int) -> np.ndarray:
    """Links of ``pair`` worth trying at a join at its root on ``side`` (the middle point):
    the ``CHAIN_CANDIDATES`` cheapest, and the cheapest of each heading its path flies at
    the root (``HEADING_BINS`` sectors, and one for a vertical leg). The turn at a join
    depends on those headings alone, so when the cheapest links all turn too sharply (their
    branches all leave the middle point one way) a dearer branch that leaves it another way
    is still tried; the cheapest links alone miss it however many links pile up."""
    count = len(costs)
    cheapest = _cheapest(costs, CHAIN_CANDIDATES)
    if count <= CHAIN_CANDIDATES:
        return cheapest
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
    return np.concatenate([cheapest, extra[~np.isin(extra, cheapest)]])


def _cheapest(costs: np.ndarray, count: int) -> np.ndarray:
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

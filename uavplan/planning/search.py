"""The RRT* engine: one loop that grows one, two or four trees, composed of parts.

A search runs over pairs of trees (``pair.SearchPair``): one pair for one or two trees, two
halves through a middle point for four (section 4.1), joined into start-goal paths by
``join.Join``. Each growth step (one sample drawn, counted the same way for every preset):
X_rand from the sampler, as the target policy has it (``parts.TargetPolicy``) → X_guided by the
guidance (not when X_rand is the target) → X_new by the step from X_nearest → choose-parent
among the neighbours within the RRT* radius r = min(γ (log n / n)^(1/3), r_max) → rewire →
try to link X_new to the opposite tree. Yaw and pitch limits (eq. 3-6) are enforced on every
edge chosen or rewired, and on links, by the motion validator. With a refiner (baifr), every
new best path in the trees is refined into the incumbent (``refine.Incumbent``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Generic, NamedTuple

import numpy as np

from uavplan.geometry import inflation, signed_distances
from uavplan.kinematics import KinematicLimits
from uavplan.planning.join import Join
from uavplan.planning.pair import SearchPair
from uavplan.planning.parts import (
    Alternate,
    EagerTarget,
    GrowthOrder,
    Joiner,
    Refiner,
    SamplerT,
    TargetPolicy,
)
from uavplan.planning.problem import Budget, FirstSolution, Termination
from uavplan.planning.refine import Incumbent
from uavplan.planning.tree import Tree
from uavplan.planning.validator import MotionValidator
from uavplan.planning.validator import repeat_rows as _stack
from uavplan.world import World

if TYPE_CHECKING:
    from uavplan.planning.guidance import Guidance
    from uavplan.planning.steps import Step


@dataclass(frozen=True)
class Strategy(Generic[SamplerT]):
    """A planner as a composition: how many trees, the sampler, guidance and step, and the
    parts (``parts``) that say how targets, turns, joins and refining go."""

    trees: int  # 1, 2 or 4
    sampler: SamplerT
    guidance: Guidance
    step: Step
    rewire_radius: float  # r_max
    limits: KinematicLimits = KinematicLimits()
    targets: TargetPolicy[SamplerT] = EagerTarget()
    order: GrowthOrder = Alternate()  # while searching, which tree of a pair grows
    joiner: Joiner = Joiner()
    refiner: Refiner | None = None  # resolved (its spacings in metres); None: no pruning
    # X_new also tries links to this many nearest opposite nodes, any length: the segment test
    # is exact at any length, so the trees join as soon as they see each other (what
    # RRT-Connect's greedy extension reaches step by step).
    long_links: int = 0


class Proposal(NamedTuple):
    """A growth step's new point: X_new (3,), its (M,) signed distances to the obstacles, the
    node it steps from, and whether it was steered at the tree's target."""

    point: np.ndarray
    distances: np.ndarray
    nearest: int
    is_target: bool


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
        # links, the joins at the middle point, the refiner's prunes).
        self.motion = MotionValidator.for_world(world, strategy.limits)
        self.tiny = 1e-9 * world.scale
        # A compiled world's insert runs as one kernel call (None: numpy's code below).
        self.growth = None
        if world.engine == "compiled":
            from uavplan.compiled.growth import CompiledGrowth

            self.growth = CompiledGrowth.of(self.motion, self.tiny)
        self.connect_distance = strategy.step.max_length
        # γ of RRT* (Karaman & Frazzoli) from the volume of the bounds, with a 10% margin.
        volume = float(np.prod(world.extent))
        self.gamma = (
            1.1 * 2.0 * (4.0 / 3.0) ** (1 / 3) * (volume / (4.0 / 3.0 * math.pi)) ** (1 / 3)
        )
        self.inflation = inflation(world)
        # A compiled world's proposal kernel (None: numpy's path, ``_steer``).
        self.proposer = None
        if world.engine == "compiled":
            from uavplan.compiled.steering import Proposer

            self.proposer = Proposer.of(world, strategy, self.tiny)
        # Which trees grow: tree b of a single-tree pair is its goal alone.
        sides = (0,) if strategy.trees == 1 else (0, 1)
        self.growers = [(pair, side) for pair in pairs for side in sides]
        self.join = Join(pairs, strategy.joiner, self.motion, strategy.limits)
        # Unused bridge-test points, shared by the trees (the target policy offers them, the
        # sampler refills them).
        self.bridge_points: list = []
        self.incumbent = (
            None
            if strategy.refiner is None
            else Incumbent(strategy.refiner, world, self.motion, strategy.limits)
        )

    def radius(self, size: int) -> float:
        n = size + 1
        return min(self.gamma * (math.log(n) / n) ** (1 / 3), self.strategy.rewire_radius)

    @property
    def incumbent_cost(self) -> float:
        return math.inf if self.incumbent is None else self.incumbent.cost

    @property
    def best_cost(self) -> float:
        return min(self.join.tree_cost, self.incumbent_cost)

    @property
    def solved(self) -> bool:
        return self.best_cost < math.inf

    def best_path(self) -> np.ndarray:
        """(K, 3) the cheapest path found, start to goal."""
        # A tie (pruning dropped only collinear points) goes to the pruned path: fewer points.
        kept = None if self.incumbent is None else self.incumbent.path
        if kept is not None and self.incumbent_cost <= self.join.tree_cost + self.tiny:
            return kept.copy()
        return self.join.tree_path()

    def run(self, budget: Budget, clock_start: float) -> tuple[int, FirstSolution | None, list]:
        """Grow until the budget ends. Returns samples drawn, the first solution, the history."""
        stop = Termination(budget, clock_start)
        samples = turn = 0
        run_of = (-1, 0)  # (side, turns in a row) of the last growth, for the growth order
        first: FirstSolution | None = None
        history: list[tuple[int, float, float]] = []
        best = math.inf
        self.join.link_visible_roots()
        while True:
            self._refine()
            cost = self.best_cost
            if cost < best:
                best = cost
                elapsed = time.perf_counter() - clock_start
                history.append((samples, elapsed, cost))
                if first is None:
                    first = FirstSolution(samples, elapsed, cost)
                    if budget.first_solution:
                        break
                    stop.refine_from(samples, elapsed)
                    self._start_refining()
            if stop.reached(samples):
                break
            pair, side = self._turn(turn, run_of, searching=first is None)
            turn += 1
            run_of = (side, run_of[1] + 1) if run_of[0] == side else (side, 1)
            self.grow(pair, side)
            samples += 1
            self.join.refresh(pair.trees[side])
        return samples, first, history

    def _turn(self, turn: int, run_of: tuple[int, int], searching: bool) -> tuple[SearchPair, int]:
        """The (pair, side) to grow on turn number ``turn``."""
        # While searching, only unsolved pairs grow (the dual-path balance of section 4.1).
        growers = [g for g in self.growers if not self.join.leg_solved(g[0])] or self.growers
        pair, side = growers[turn % len(growers)]
        if searching and len(growers) == 2 and growers[0][0] is growers[1][0]:
            sizes = (pair.trees[0].size, pair.trees[1].size)
            side = self.strategy.order.side(sizes, side, run_of)
        return pair, side

    def _refine(self) -> None:
        """Refine the trees' new best path into the incumbent (with a refiner); its length
        bounds C_best of the pair now growing, so the informed ellipsoid shrinks to it.

        The trees' own best (``link_cost``), not C_best: a tree path longer than the pruned,
        taut incumbent may prune and pull taut to a shorter one (another way round an
        obstacle); offered only once it beat the incumbent, it never was after the first."""
        incumbent = self.incumbent
        if incumbent is not None and incumbent.offer(self.join.link_cost, self.join.tree_path):
            self.join.bound_by(incumbent.cost)

    def _start_refining(self) -> None:
        """The first path was found: release the middle point (the joiner's), pull the
        incumbent taut (the refiner's)."""
        cross = self.join.release(self.incumbent_cost)
        if cross is not None:
            self.growers = [(cross, 0), (cross, 1)]
            for tree in cross.trees:
                tree.retarget()  # their target is now the far root
        if self.incumbent is not None and self.incumbent.start_refining():
            self.join.bound_by(self.incumbent.cost)

    def grow(self, pair: SearchPair, side: int) -> None:
        """One growth step of tree ``side`` of ``pair`` (one sample): propose X_new, then
        insert it and try its links."""
        proposal = self._propose(pair, side)
        if proposal is not None:
            self._extend(pair, side, proposal)

    def _propose(self, pair: SearchPair, side: int) -> Proposal | None:
        """X_rand → X_guided → X_new for tree ``side`` of ``pair``: the new point if it is a
        free step away from its nearest node, else None (the sample is spent)."""
        targets = self.strategy.targets
        tree, other = pair.trees[side], pair.trees[1 - side]
        target = other.root
        drawn, toward_target = targets.draw(
            self.strategy.sampler, self.rng, pair, tree, target, self.bridge_points
        )
        x_rand, is_target, rand_distances = drawn
        guided = not is_target and targets.guides(tree)
        step = self._steer if self.proposer is None else self.proposer.propose
        nearest, x_new, distances = step(
            tree, x_rand, rand_distances, guided, is_target, target, toward_target, pair.c_min
        )
        # Steering from a node toward the target is deterministic: once it has landed in an
        # obstacle it always will, so the sample is counted but not recomputed.
        if x_new is None or (is_target and nearest in tree.blocked_toward_target):
            if is_target:
                tree.blocked_toward_target.add(nearest)
                targets.step_done(tree, False)
            return None
        return Proposal(x_new, distances, nearest, is_target)

    def _steer(
        self,
        tree: Tree,
        x_rand: np.ndarray,
        rand_distances: np.ndarray | None,
        guided: bool,
        is_target: bool,
        target: np.ndarray,
        nearest: int | None,
        c_min: float,
    ) -> tuple[int, np.ndarray | None, np.ndarray | None]:
        """X_guided (if ``guided``), X_nearest (``nearest``, or when None the node nearest to
        X_guided) and X_new for X_rand (3,) with its (M,) ``rand_distances`` (or None), which
        ``is_target`` or not: (the nearest node, X_new (3,) and its (M,) signed distances, or
        None for both when X_new is not a free step away or is not computed: a step toward
        the target from a node known to be blocked)."""
        world, strategy = self.world, self.strategy
        x_guided = (
            strategy.guidance.guide(world, x_rand, target, rand_distances) if guided else x_rand
        )
        if nearest is None:
            nearest = tree.nearest(x_guided)
        if is_target and nearest in tree.blocked_toward_target:
            return nearest, None, None
        x_nearest = tree.positions[nearest]
        x_new = strategy.step.steer(
            world, x_nearest, tree.distances[nearest], x_guided, target, c_min
        )
        distances = signed_distances(world, x_new)[0]
        if (
            np.dot(x_new - x_nearest, x_new - x_nearest) <= self.tiny**2
            or not world.contains(x_new)
            or (len(distances) and distances.min() < self.inflation)
        ):
            return nearest, None, None
        return nearest, x_new, distances

    def _extend(self, pair: SearchPair, side: int, proposal: Proposal) -> None:
        """Insert the proposed X_new into tree ``side`` of ``pair`` (choose-parent, rewire)
        and try its links to the opposite tree and to the cross pairs'."""
        tree, other = pair.trees[side], pair.trees[1 - side]
        x_new, distances, nearest, is_target = proposal
        # The links X_new may make to the opposite tree are tested with its parent edges, in
        # one batched call: each call's fixed cost is that of dozens of segments.
        squared = other.squared_distances(x_new)
        ends = self._link_ends(squared)
        new, ends_free = self._insert(
            tree, side, x_new, distances, nearest, other.positions[ends], other.distances[ends]
        )
        if is_target:
            self.strategy.targets.step_done(tree, new is not None)
        if new is not None:
            self._link(pair, side, new, (ends, np.sqrt(squared[ends]), ends_free))
            for cross, cross_side in self.join.cross_pairs_of(tree):
                self._link(cross, cross_side, new, None)

    def _link_ends(self, squared: np.ndarray) -> np.ndarray:
        """The opposite tree's nodes X_new tries links to, of ``squared`` (N,) distances: those
        within the connect distance, and the ``long_links`` nearest at any distance."""
        ends = (squared <= self.connect_distance**2).nonzero()[0]
        count = self.strategy.long_links
        if count:
            closest = (
                np.argpartition(squared, count - 1)[:count]
                if len(squared) > count
                else np.arange(len(squared))
            )
            far = closest[squared[closest] > self.connect_distance**2]
            if len(far):
                ends = np.concatenate([ends, far])
        return ends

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
        radius = self.radius(tree.size)
        if self.growth is not None:
            inserted = self.growth.insert(
                tree, side, x_new, distances, nearest, radius * radius, also, also_distances
            )
            if inserted is not None:  # else the kernel needs numpy's answer: numpy's code runs
                if inserted.resume is not None:
                    self._rewire_each(tree, inserted.new, *inserted.resume)
                return inserted.new, inserted.also_free
        squared = tree.squared_distances(x_new)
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
        self._rewire_each(tree, new, nodes, costs, ok)

    def _rewire_each(
        self,
        tree: Tree,
        new: int,
        nodes: np.ndarray,
        costs: np.ndarray,
        ok: np.ndarray,
        start: int = 0,
    ) -> None:
        """The rewiring loop of ``_rewire`` over ``nodes`` (R,) whose edge from ``new`` is
        flyable (``ok`` (R,)), from index ``start`` on (where the compiled loop stopped)."""
        x_new = tree.positions[new]
        for index in ok.nonzero()[0]:
            if index < start:
                continue
            node = int(nodes[index])
            # An earlier rewire in this loop may already have made the node cheaper.
            if costs[index] >= tree.cost[node] - self.tiny:
                continue
            onward = tree.onward(node)
            if len(onward):
                count = len(onward)
                if not self.motion.turns_ok(
                    _stack(x_new, count), _stack(tree.positions[node], count), onward
                ).all():
                    continue
            tree.rewire(node, new, float(costs[index]))

    def _link(
        self, pair: SearchPair, side: int, new: int, candidates: tuple[np.ndarray, ...] | None
    ) -> None:
        """Try to join X_new to the opposite tree (``candidates``: the opposite nodes within
        reach, their distances and free flags), then, from the node it reached, choose the
        cheapest way back into this tree (choose-parent applied to the link itself). A
        compiled world's links are one kernel call."""
        linked = None
        if self.growth is not None:
            linked = self.growth.link(pair, side, new, candidates, self.connect_distance**2)
        if linked is None or linked.asked:  # numpy's code, where the kernel needs its answer
            reached = self._links_from(pair, side, new, candidates)
            if reached is not None:
                self._links_from(pair, 1 - side, reached)
        elif linked.back_from is not None:
            self._links_from(pair, 1 - side, linked.back_from)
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

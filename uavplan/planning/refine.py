"""Refining the trees' best path into the incumbent: prune, dense prune, pull taut (``Refiner``).

Every time the trees hold a shorter path than they held before it is pruned by the triangle
inequality (section 4.5), pulled taut after the first path, and, if still flyable and shorter
than the incumbent, kept as the incumbent: C_best, the first-path length and the returned path
are the refined ones. Every segment test goes through the search's motion validator.
"""

from __future__ import annotations

import math

import numpy as np

from uavplan.kinematics import KinematicLimits, path_within
from uavplan.planning.parts import Refiner
from uavplan.planning.validator import MotionValidator
from uavplan.polyline import path_length, prune_path, sample_polyline, shorten_path
from uavplan.world import World

# A taut round that shortens the path by less than this fraction of its length is the last.
SETTLED = 1e-5


class Incumbent:
    """The best refined path of one search: ``path`` (K, 3) or None, and its length ``cost``."""

    def __init__(
        self, refiner: Refiner, world: World, motion: MotionValidator, limits: KinematicLimits
    ):
        self.refiner = refiner
        self.world = world
        self.free = motion.free
        self.limits = limits
        self.path: np.ndarray | None = None
        self.cost = math.inf
        self.tree_cost = math.inf  # the trees' path last offered
        # After the first path (the refine phase): each path offered is also pulled taut.
        self.refining = False

    def offer(self, tree_cost: float, tree_path) -> bool:
        """The trees' best path costs ``tree_cost`` (their own, whatever the incumbent): if
        that is less than before, refine ``tree_path()`` ((K, 3), start to goal) and keep it if
        it is the shortest yet. True if kept.

        A pruned path is kept only if it is still flyable: a jump can turn more sharply than
        the legs it replaces.
        """
        if tree_cost >= self.tree_cost:
            return False
        self.tree_cost = tree_cost
        path = prune_path(self.world, tree_path(), self.free)
        cost = path_length(path)
        spacing = self.refiner.dense_m
        if spacing is not None:
            path, cost = self._prune_densified(path, cost, spacing)
        if self.refining and self.refiner.taut_sweeps:
            path = self._taut(path)
            cost = path_length(path)
        if cost >= self.cost or not path_within(path, self.limits):
            return False
        self.path, self.cost = path, cost
        return True

    def start_refining(self) -> bool:
        """The first path was found: pull the incumbent taut (taut_sweeps), and every new best
        pruned path from now on. True if that shortened the incumbent."""
        if not self.refiner.taut_sweeps or self.path is None:
            return False
        self.refining = True
        path = self._taut(self.path)  # flyable: _taut keeps only such paths
        cost = path_length(path)
        kept = cost < self.cost
        if kept:
            self.path, self.cost = path, cost
        return kept

    def _prune_densified(
        self, path: np.ndarray, cost: float, spacing: float
    ) -> tuple[np.ndarray, float]:
        """(K, 3) ``path`` (of length ``cost``) cut into legs of at most ``spacing`` (the dense
        spacing) and pruned again, if that is shorter, and its length.

        The triangle inequality only jumps between a path's vertices; with points along the
        legs a jump may leave a leg part-way and cut the corner at a vertex, which a tree's
        first path through the middle point (two legs, in sight of both ends) always has.
        """
        dense = prune_path(self.world, sample_polyline(path, spacing), self.free)
        dense_cost = path_length(dense)
        return (dense, dense_cost) if dense_cost < cost else (path, cost)

    def _taut(self, path: np.ndarray) -> np.ndarray:
        """(K, 3) ``path`` pulled taut round after round, if that is shorter and flyable; else
        ``path``. A round cuts the path into legs of at most ``taut_spacing``, pulls its
        vertices taut (``shorten_path``, ``taut_sweeps`` sweeps) and prunes it again; the rounds
        stop after ``taut_rounds`` or once one gains less than ``SETTLED`` of the length: the
        prune between rounds drops the points that went straight, so each round pulls a
        coarser polyline and the path settles in a few rounds, not the hundreds of sweeps of
        one fine polyline."""
        best, cost = path, path_length(path)
        for _ in range(self.refiner.taut_rounds):
            dense = sample_polyline(best, self.refiner.taut_m)
            pulled = shorten_path(self.world, dense, self.refiner.taut_sweeps, free=self.free)
            taut = prune_path(self.world, pulled, self.free)
            taut_cost = path_length(taut)
            if taut_cost >= cost or not path_within(taut, self.limits):
                break
            settled = cost - taut_cost < SETTLED * cost
            best, cost = taut, taut_cost
            if settled:
                break
        return best

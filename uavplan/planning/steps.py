"""Steps: how far X_new goes from X_nearest toward X_guided."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from uavplan.geometry import geometry_of, ground_gap
from uavplan.planning.fuzzy import (
    FuzzyStepTable,
    normalise_density,
    normalise_distance,
    proximity_weight,
)

if TYPE_CHECKING:
    from uavplan.world import World


class Step(Protocol):
    """How far X_new goes from X_nearest toward X_guided."""

    @property
    def max_length(self) -> float:
        """The longest step (metres); also the reach of the links between a pair's trees."""
        ...

    def steer(
        self,
        world: World,
        nearest: np.ndarray,
        nearest_distances: np.ndarray,
        guided: np.ndarray,
        target: np.ndarray,
        c_min: float,
    ) -> np.ndarray:
        """X_new (3,) from X_nearest (3,), whose (M,) signed distances to the obstacles are
        ``nearest_distances``, toward X_guided (3,); ``target`` (3,) is the tree's target and
        ``c_min`` the distance between the pair's roots."""
        ...


def _toward(origin: np.ndarray, goal: np.ndarray, length: float) -> np.ndarray:
    distance = math.dist(origin, goal)
    if distance <= length:
        return goal.copy()
    return origin + (goal - origin) * (length / distance)


@dataclass(frozen=True)
class FixedStep:
    """The baselines' step: at most ``length`` metres toward X_guided."""

    length: float

    @property
    def max_length(self) -> float:
        return self.length

    def steer(self, world, nearest, nearest_distances, guided, target, c_min) -> np.ndarray:
        return _toward(nearest, guided, self.length)


@dataclass(frozen=True)
class FuzzyStep:
    """The fuzzy adaptive step (section 4.4): X_new = X_nearest + μ·(X_guided − X_nearest).

    μ comes from the Table 1 controller (``FuzzyStepTable``) with ObsDensity = the obstacles
    within ``sensing_radius`` of X_nearest, each weighted by closeness (saturating at 5), and
    PointDist = 10·|X_nearest − target| / C_min (10 at the tree's root, 0 at its target). The
    step length is then clamped to [min_length, max_length] (never past X_guided).
    """

    table: FuzzyStepTable
    min_length: float
    max_length: float
    sensing_radius: float

    def coefficient(
        self, world, nearest: np.ndarray, nearest_distances: np.ndarray, target, c_min: float
    ) -> float:
        """μ at X_nearest, whose (M,) signed distances to the obstacles are given."""
        gaps = np.maximum(nearest_distances - world.margin, 0.0)
        if geometry_of(world).terrain is not None:  # the ground counts as one more obstacle
            gaps = np.append(gaps, max(float(ground_gap(world, nearest)[0]), 0.0))
        density = normalise_density(float(proximity_weight(gaps, self.sensing_radius).sum()))
        distance = normalise_distance(math.dist(nearest, target), c_min)
        return self.table.mu_scalar(density, distance)

    def steer(self, world, nearest, nearest_distances, guided, target, c_min) -> np.ndarray:
        """X_new from X_nearest (3,) with its (M,) obstacle distances, toward X_guided."""
        mu = self.coefficient(world, nearest, nearest_distances, target, c_min)
        span = math.dist(guided, nearest)
        length = min(max(mu * span, self.min_length), self.max_length)
        return _toward(nearest, guided, length)

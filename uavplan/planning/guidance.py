"""Guidance: how X_rand is bent before steering. APF guidance (section 4.3, eq. 10-20).

X_guided = X_rand + η·F_total (eq. 10), applied only when X_rand is not the tree's target.
Attraction toward the target: U_att = ½ K_att ρ_g², F_att = K_att (q_g − q) (eq. 11, 14; the
paper's eq. 11 drops the square that its eq. 14 implies). Improved repulsion (eq. 17-20):

    U_rep = ½ K_rep (1/ρ − 1/ρ0)² ρ_g^t                  for ρ ≤ ρ0, else 0
    F_rep1 = K_rep (1/ρ − 1/ρ0) ρ_g^t / ρ² · n̂            (obstacle → sample)
    F_rep2 = (t/2) K_rep (1/ρ − 1/ρ0)² ρ_g^(t−1) · ĝ      (sample → target)

where ρ is the clearance from the obstacle's nearest surface point (exact for spheres,
capped cylinders and boxes; the paper's eq. 24 approximates above a cylinder by its top
centre), n̂ the outward normal there, ρ_g the distance to the target. The paper's eq. 17
omits the ρ_g^t factor that its eq. 19-20 differentiate; it is restored here, so F = −∇U.

With terrain the ground repels as one more surface: its ρ is ``geometry.ground_gap`` (the
height above the ground less the clearance, scaled to a lower bound of the Euclidean
distance; exact in sign), its n̂ the ground's upward normal.

The paper's constants are for a 10 m world; distances enter in units of world.scale / 10
so the same constants work at any scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from uavplan.geometry import geometry_of, ground_gap

if TYPE_CHECKING:
    from uavplan.world import World


class Guidance(Protocol):
    """How X_rand is bent before steering: X_guided (3,) for X_rand = ``point`` (3,) and the
    tree's ``target`` (3,); ``distances``: the point's (M,) signed distances, if known."""

    def guide(
        self,
        world: World,
        point: np.ndarray,
        target: np.ndarray,
        distances: np.ndarray | None = None,
    ) -> np.ndarray: ...


@dataclass(frozen=True)
class NoGuidance:
    def guide(self, world, point: np.ndarray, target: np.ndarray, distances=None) -> np.ndarray:
        return point


@dataclass(frozen=True)
class APFGuidance:
    """Artificial-potential-field guidance; lengths (``influence``, ``max_shift``) in metres."""

    k_att: float = 0.2
    k_rep: float = 0.06
    eta: float = 0.7
    influence: float = 1.0  # ρ0
    exponent: int = 2  # t
    unit: float = 1.0  # metres per paper unit (world.scale / 10)
    max_shift: float = 2.0  # cap on |η F| so a sample grazing a surface is not flung away

    def _terms(self, world, point: np.ndarray, target: np.ndarray, distances=None):
        """Per-obstacle clearance ρ (M,) and ρ_g, ĝ, all in paper units. ``distances``: the
        point's (M,) signed distances to the obstacles, if already known."""
        if distances is None:
            distances = world.point_field.signed_distances(point)[0]
        rho = (distances - world.margin) / self.unit
        if geometry_of(world).terrain is not None:  # the ground: the last ρ
            rho = np.append(rho, ground_gap(world, point)[0] / self.unit)
        distance = math.dist(target, point)
        unit_g = (target - point) / distance if distance > 0 else np.zeros(3)
        return rho, distance / self.unit, unit_g

    def potential(self, world, point: np.ndarray, target: np.ndarray) -> float:
        """U_total at ``point`` (paper units), for tests of F = −∇U."""
        rho, rho_g, _ = self._terms(world, point, target)
        rho0 = self.influence / self.unit
        active = (rho > 0) & (rho <= rho0)
        excess = 1.0 / rho[active] - 1.0 / rho0
        return 0.5 * self.k_att * rho_g**2 + float(
            np.sum(0.5 * self.k_rep * excess**2 * rho_g**self.exponent)
        )

    def force(self, world, point: np.ndarray, target: np.ndarray, distances=None) -> np.ndarray:
        """F_total (3,) at ``point`` (paper units): attraction plus improved repulsion."""
        rho, rho_g, unit_g = self._terms(world, point, target, distances)
        total = self.k_att * rho_g * unit_g  # eq. 14
        rho0 = self.influence / self.unit
        near = np.flatnonzero(rho <= rho0)
        if len(near) == 0:
            return total
        # n̂: the outward normal at each near obstacle's exact nearest surface point.
        terrain = geometry_of(world).terrain
        if terrain is not None and near[-1] == len(rho) - 1:  # the ground is near
            normal = np.vstack([world.point_field.normals(point, near[:-1]), terrain.normal(point)])
        else:
            normal = world.point_field.normals(point, near)
        # Inside the margin the clearance is clamped: the sample is pushed out, not to infinity.
        r = np.maximum(rho[near], 1e-3 * rho0)
        excess = 1.0 / r - 1.0 / rho0
        t = self.exponent
        rep1 = (self.k_rep * excess * rho_g**t / r**2)[:, None] * normal  # eq. 19
        rep2 = 0.5 * t * self.k_rep * excess**2 * rho_g ** (t - 1)  # eq. 20
        return total + rep1.sum(axis=0) + rep2.sum() * unit_g

    def guide(self, world, point: np.ndarray, target: np.ndarray, distances=None) -> np.ndarray:
        """X_guided (3,) for X_rand = ``point`` (eq. 10), kept in the bounds."""
        # Eq. 10, the shift in metres.
        shift = self.eta * self.force(world, point, target, distances) * self.unit
        length = math.sqrt(float(shift @ shift))
        if length > self.max_shift:
            shift *= self.max_shift / length
        return np.clip(point + shift, world.bounds_min, world.bounds_max)

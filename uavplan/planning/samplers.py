"""Samplers: where the next X_rand comes from.

Each sampler answers ``sample(rng, pair, target) -> Sample``. ``pair`` is the
:class:`~uavplan.planning.pair.SearchPair` the growing tree belongs to; it carries the roots,
the tree's target (the root of the opposite tree), C_min, C_best and the ellipsoid frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from uavplan.geometry import inflation, points_free_and_distances, signed_distances

if TYPE_CHECKING:
    from uavplan.planning.pair import SearchPair
    from uavplan.world import World

# Candidates drawn at once when rejecting points inside obstacles; several rounds are tried.
_BATCH = 8
_ROUNDS = 8


class Sample(NamedTuple):
    """X_rand (3,); whether it is the tree's target; its (M,) signed distances to the
    obstacles when the sampler computed them (a free random point), else None."""

    point: np.ndarray
    is_target: bool
    distances: np.ndarray | None = None


class Sampler(Protocol):
    """Where X_rand comes from, for a tree of ``pair`` growing toward ``target`` (3,)."""

    def sample(self, rng: np.random.Generator, pair: SearchPair, target: np.ndarray) -> Sample: ...


class BackoffSampler(Sampler, Protocol):
    """A sampler that can also draw a free random point, never the target: what a backed-off
    target gives way to (``parts.TargetBackoff``)."""

    def sample(
        self,
        rng: np.random.Generator,
        pair: SearchPair,
        target: np.ndarray,
        uniform: bool = False,
        bridge: list[Sample] | None = None,
    ) -> Sample:
        """``Sampler.sample``; with ``uniform`` a random point is ``free_sample``'s with
        ``uniform`` and ``bridge`` (a target is still the target)."""
        ...

    def free_sample(
        self,
        rng: np.random.Generator,
        pair: SearchPair,
        uniform: bool = False,
        bridge: list[Sample] | None = None,
    ) -> Sample: ...


def unit_ball(rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 3) points uniform in the unit ball."""
    direction = rng.standard_normal((count, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    return direction * rng.random((count, 1)) ** (1.0 / 3.0)


def semi_lengths(pair: SearchPair) -> tuple[float, float]:
    """The semi-axes of ``pair``'s informed prolate spheroid (``ellipsoid_points``): the
    transverse one and the two equal conjugate ones."""
    c_best, c_min = pair.best_cost, pair.c_min
    return c_best / 2.0, math.sqrt(max(c_best**2 - c_min**2, 0.0)) / 2.0


def rotate(local: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(N, 3) the (3, 3) ``frame`` applied to each (N, 3) row of ``local`` (``local @
    frame.T``), written out per coordinate as (F_i0·l0 + F_i1·l1) + F_i2·l2: ``@`` runs BLAS,
    whose order of operations is its own, so the compiled engine could not match its bits."""
    return local[:, :1] * frame[:, 0] + local[:, 1:2] * frame[:, 1] + local[:, 2:] * frame[:, 2]


def ellipsoid_points(rng: np.random.Generator, pair: SearchPair, count: int) -> np.ndarray:
    """(count, 3) points uniform in the informed prolate spheroid of ``pair``.

    Foci at the pair's roots, transverse diameter C_best, conjugate diameters
    sqrt(C_best² − C_min²) (section 3.3, Fig. 6). The paper's eq. 8 puts the full axis
    lengths where semi-axes belong; here the semi-axes are C_best/2 and sqrt(C_best² − C_min²)/2.
    """
    transverse, conjugate = semi_lengths(pair)
    semi = np.array([transverse, conjugate, conjugate])
    return pair.centre + rotate(unit_ball(rng, count) * semi, pair.frame)


def inside_ellipsoid(points: np.ndarray, pair: SearchPair) -> np.ndarray:
    """(N,) True where the sum of distances to the foci is at most C_best."""
    return (
        np.linalg.norm(points - pair.root_a, axis=-1)
        + np.linalg.norm(points - pair.root_b, axis=-1)
        <= pair.best_cost + 1e-12
    )


# The regions a free random point is drawn from (``Region.kind``): the bounds, the informed
# ellipsoid (within the bounds), eq. 7's centre cylinder, and its edge region (the bounds or the
# ellipsoid, less the cylinder).
BOX, ELLIPSOID, CYLINDER, EDGE_BOX, EDGE_ELLIPSOID = 0, 1, 2, 3, 4


class Region(NamedTuple):
    """Where ``_rejection`` draws: a kind (above), of ``pair``, with the centre cylinder's
    ``radius`` (the cylinder and edge kinds)."""

    kind: int
    pair: SearchPair
    radius: float = 0.0


def _draw(rng: np.random.Generator, world: World, region: Region, count: int) -> np.ndarray:
    """(K, 3) one round of ``region``'s candidates (K ≤ count; the ellipsoid's and the
    cylinder's outside the bounds are dropped)."""
    kind, pair, radius = region
    if kind == BOX:
        return rng.uniform(world.bounds_min, world.bounds_max, (count, 3))
    if kind == ELLIPSOID:
        return _clip_to_bounds(world, ellipsoid_points(rng, pair, count))
    if kind == CYLINDER:
        return _in_cylinder(rng, pair, radius, count)
    if kind == EDGE_ELLIPSOID:
        points = _clip_to_bounds(world, ellipsoid_points(rng, pair, 4 * count))
    else:
        points = rng.uniform(world.bounds_min, world.bounds_max, (4 * count, 3))
    return points[~_in_axis_cylinder(points, pair, radius)][:count]


def _rejection(world: World, rng: np.random.Generator, region: Region) -> Sample:
    """The first free candidate of a few batches of ``region``'s, with its distances.

    If none is free (a region buried in obstacles), the last candidate drawn is returned and
    the steering step rejects it; if the region yielded no candidate in the bounds at all, the
    centre of the bounds stands in. A compiled world's kernels do all of it in one call.
    """
    if world.engine == "compiled":
        from uavplan.compiled import sampling

        point, distances = sampling.rejection(world, rng, region, _BATCH, _ROUNDS)
        if point is None:
            point = 0.5 * (world.bounds_min + world.bounds_max)
        return Sample(point, False, distances)
    last = None
    for _ in range(_ROUNDS):
        candidates = _draw(rng, world, region, _BATCH)
        if len(candidates) == 0:
            continue
        # The first candidate alone first: it is usually free, and among many obstacles its
        # distances are most of a sample's cost (each row is computed independently, so the
        # answer is the batch's).
        free, distances = points_free_and_distances(world, candidates[:1])
        if free[0]:
            return Sample(candidates[0], False, distances[0])
        free, distances = points_free_and_distances(world, candidates[1:])
        index = free.nonzero()[0]
        if len(index):
            return Sample(candidates[1 + index[0]], False, distances[index[0]])
        last = candidates[-1]
    return Sample(last if last is not None else 0.5 * (world.bounds_min + world.bounds_max), False)


# Bridge-test pairs drawn at once, and the batches tried before giving up (uniform instead).
_BRIDGE_BATCH = 256
_BRIDGE_ROUNDS = 4


def bridge_samples(rng: np.random.Generator, world: World, sigma: float) -> list[Sample]:
    """Free points midway between two blocked ones (the bridge test, Hsu et al. 2003): x1
    uniform inside a random obstacle's bounding box (by volume), x2 = x1 + N(0, sigma²) inside
    an obstacle too, and their midpoint free. Such points lie in the gaps between obstacles (a
    window in a wall). Every one a batch of pairs yields, from the first batch that yields
    any; [] if a few batches yield none."""
    checker = world.segment_checker
    if checker.obstacle_count == 0:
        return []
    low = np.maximum(checker.box_low, world.bounds_min)
    high = np.minimum(checker.box_high, world.bounds_max)
    volume = np.prod(np.maximum(high - low, 0.0), axis=1)
    total = volume.sum()
    if total <= 0:
        return []
    cumulative = np.cumsum(volume) / total
    delta = inflation(world)
    for _ in range(_BRIDGE_ROUNDS):
        which = np.minimum(np.searchsorted(cumulative, rng.random(_BRIDGE_BATCH)), len(volume) - 1)
        x1 = low[which] + rng.random((_BRIDGE_BATCH, 3)) * (high[which] - low[which])
        x2 = x1 + rng.normal(0.0, sigma, (_BRIDGE_BATCH, 3))
        # Tested in turn on the pairs still standing (most x2 fall in free space); each row
        # is computed on its own, so the pairs kept are those of one test of all.
        keep = np.flatnonzero(world.contains(x2))
        keep = keep[_blocked(world, x2[keep], delta)]
        keep = keep[_blocked(world, x1[keep], delta)]
        if not len(keep):
            continue
        middle = 0.5 * (x1[keep] + x2[keep])
        free, distances = points_free_and_distances(world, middle)
        found = free.nonzero()[0]
        if len(found):
            return [Sample(middle[k], False, distances[k]) for k in found]
    return []


def _blocked(world: World, points: np.ndarray, delta: float) -> np.ndarray:
    """(N,) bool: which of the (N, 3) points lie within delta of an obstacle."""
    if not len(points):
        return np.zeros(0, dtype=bool)
    return signed_distances(world, points).min(axis=1) < delta


@dataclass(frozen=True)
class UniformSampler:
    """Uniform over free space; inside the informed ellipsoid once a path exists (if informed).

    With ``goal_bias`` > 0, until the pair is solved the tree's target itself is taken with
    that probability (OMPL's goal bias, 0.05 by default there; as in OMPL's RRT*, it stops
    once the goal is reached). At 0 no draw is made for it, so results are those of the
    unbiased sampler, seed for seed.
    """

    informed: bool = False
    goal_bias: float = 0.0

    def sample(self, rng, pair, target):
        world = pair.world
        if self.goal_bias > 0 and not pair.solved and rng.random() < self.goal_bias:
            return Sample(target, True)
        if self.informed and pair.solved:
            return _rejection(world, rng, Region(ELLIPSOID, pair))
        return _rejection(world, rng, Region(BOX, pair))


def _clip_to_bounds(world: World, points: np.ndarray) -> np.ndarray:
    # The ellipsoid may reach outside the bounds; those candidates are rejected, not clipped,
    # so as not to heap samples on the walls.
    return points[world.contains(points)] if len(points) else points


@dataclass(frozen=True)
class PartitionSampler:
    """Partition-biased sampling (section 4.2, eq. 7).

    The centre region A2 is a cylinder around the segment between the pair's roots: radius
    ``r1`` while searching, ``λ·r2`` inside the informed ellipsoid while optimising, where r2 is
    the ellipsoid's cross-section radius at a focus. The edge region A1 is the rest (of the
    bounds, or of the ellipsoid). With probability P1 the region is A2, else A1; then with
    probability P2 a free random point of that region, otherwise the tree's target itself.
    """

    p1: float
    p2: float
    r1: float
    radius_coefficient: float
    informed: bool = True
    p2_optimising: float | None = None  # P2 once a path exists; None: the same P2
    bridge_share: float = 0.0  # free_sample(bridge=True): the bridge test's share
    bridge_sigma: float = 0.0  # its pairs' spread (metres)

    def sample(
        self, rng, pair, target, uniform: bool = False, bridge: list[Sample] | None = None
    ) -> Sample:
        """Eq. 7's draw; with ``uniform`` (and ``bridge``) its random point is
        ``free_sample(uniform=True, bridge)``'s instead of the region's."""
        optimising = self.informed and pair.solved
        p2 = self.p2 if not optimising or self.p2_optimising is None else self.p2_optimising
        centre_region = rng.random() <= self.p1
        if rng.random() > p2:
            return Sample(target, True)
        if uniform:
            return self.free_sample(rng, pair, True, bridge)
        return self._region_point(rng, pair, centre_region, optimising)

    def free_sample(
        self, rng, pair, uniform: bool = False, bridge: list[Sample] | None = None
    ) -> Sample:
        """A free random point, never the target (what a backed-off target gives way to):
        eq. 7's regions, the centre with probability P1, else the edge; with ``uniform``,
        while searching, a free point uniform over the bounds instead. Given ``bridge`` as
        well (the run's pool of unused bridge-test points, refilled here when empty), with
        probability ``bridge_share`` the point is one of those (``bridge_samples``)."""
        if uniform and not (self.informed and pair.solved):
            world = pair.world
            if bridge is not None and self.bridge_share > 0 and rng.random() < self.bridge_share:
                if not bridge:
                    bridge.extend(bridge_samples(rng, world, self.bridge_sigma))
                if bridge:
                    return bridge.pop()
            return _rejection(world, rng, Region(BOX, pair))
        centre_region = rng.random() <= self.p1
        return self._region_point(rng, pair, centre_region, self.informed and pair.solved)

    def _region_point(self, rng, pair, centre_region: bool, optimising: bool) -> Sample:
        radius = self._cylinder_radius(pair) if optimising else self.r1
        if centre_region:
            kind = CYLINDER
        else:
            kind = EDGE_ELLIPSOID if optimising else EDGE_BOX
        return _rejection(pair.world, rng, Region(kind, pair, radius))

    def _cylinder_radius(self, pair) -> float:
        # Eq. 9 solved with semi-axes a = C_best/2, b = sqrt(C_best² − C_min²)/2: the
        # cross-section at a focus has radius b²/a = (C_best² − C_min²) / (2 C_best). The
        # paper's eq. 9, derived from full axis lengths, overstates it.
        c_best, c_min = pair.best_cost, pair.c_min
        return self.radius_coefficient * (c_best**2 - c_min**2) / (2.0 * c_best)


def _in_cylinder(rng: np.random.Generator, pair, radius: float, count: int) -> np.ndarray:
    """(K, 3) of ``count`` points uniform in eq. 7's centre cylinder of ``radius`` around
    root_a→root_b, those inside the bounds."""
    along, spread, angle = rng.random((3, count))
    spread = radius * np.sqrt(spread)  # uniform over the disc's area
    angle *= 2.0 * np.pi
    local = np.stack([along * pair.c_min, spread * np.cos(angle), spread * np.sin(angle)], axis=1)
    points = pair.root_a + rotate(local, pair.frame)
    return points[pair.world.contains(points)]


def _in_axis_cylinder(points: np.ndarray, pair, radius: float) -> np.ndarray:
    """(N,) True where points lie in the cylinder of ``radius`` around segment root_a→root_b."""
    local = rotate(points - pair.root_a, pair.frame.T)
    return (
        (local[:, 0] >= 0)
        & (local[:, 0] <= pair.c_min)
        & (np.hypot(local[:, 1], local[:, 2]) <= radius)
    )

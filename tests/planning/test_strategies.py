"""The strategies by property: eq. 7 frequencies, informed ellipsoid, APF = −∇U, middle point."""

from __future__ import annotations

import numpy as np
import pytest
from support import BUNDLED_WORLDS, random_world

from uavplan.geometry import inflation, points_free, signed_distances
from uavplan.planning import samplers
from uavplan.planning.guidance import APFGuidance
from uavplan.planning.middle import choose_middle_point
from uavplan.planning.pair import SearchPair
from uavplan.planning.samplers import (
    PartitionSampler,
    bridge_samples,
    ellipsoid_points,
    inside_ellipsoid,
)
from uavplan.world import load_world, world_from_data

EMPTY = world_from_data(
    {"bounds": {"min": [0, 0, 0], "max": [10, 10, 10]}, "start": [0, 0, 2], "goal": [10, 10, 5]}
)


def pair_with_cost(world, cost=None):
    pair = SearchPair(world, world.start, world.goal, ("a", "b"))
    if cost is not None:
        pair.bound = cost
    return pair


def _window_world(seed: int, margin: float):
    """A 0.4 m wall of four boxes across the 10 m cube around one 0.8 m window at a random place;
    returns the world and the window's (low, high) corners."""
    rng = np.random.default_rng(seed)
    y, z = rng.uniform(1.5, 8.5, 2)
    low, high = np.array([4.8, y - 0.4, z - 0.4]), np.array([5.2, y + 0.4, z + 0.4])
    boxes = [
        ([4.8, 0, 0], [5.2, low[1], 10]),
        ([4.8, high[1], 0], [5.2, 10, 10]),
        ([4.8, low[1], 0], [5.2, high[1], low[2]]),
        ([4.8, low[1], high[2]], [5.2, high[1], 10]),
    ]
    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 2],
            "goal": [10, 10, 5],
            "safety_margin": margin,
            "obstacles": [{"box": {"min": a, "max": b}} for a, b in boxes],
        }
    )
    return world, (low, high)


@pytest.mark.parametrize("margin", [0.0, 0.1])
def test_bridge_points_lie_free_in_the_window_of_a_wall(margin):
    # Both ends of a bridge lie in the wall's slab (widened by the margin), so its free midpoint
    # can only be in the window: every point the test yields is there, is free, and carries its
    # true distances.
    found = 0
    for seed in range(20):
        world, (low, high) = _window_world(seed, margin)
        low, high = low - [margin, 0, 0], high + [margin, 0, 0]
        rng = np.random.default_rng(seed)
        for _ in range(5):
            for point, is_target, distances in bridge_samples(rng, world, sigma=1.0):
                found += 1
                assert not is_target
                assert points_free(world, point[None])[0]
                assert np.all(point >= low - 1e-9) and np.all(point <= high + 1e-9)
                np.testing.assert_array_equal(distances, signed_distances(world, point[None])[0])
    assert found >= 50  # the window is found, not missed


@pytest.mark.parametrize("seed", range(12))
def test_bridge_points_are_those_of_one_test_of_every_pair(seed):
    # bridge_samples tests x2 first and x1 only where x2 is blocked; the points it yields must be
    # those of the plain test of every pair of the batch at once (the reference below replays
    # its first batch from the same seed).
    world = random_world(np.random.default_rng(seed), count=12)
    checker = world.segment_checker
    low = np.maximum(checker.box_low, world.bounds_min)
    high = np.minimum(checker.box_high, world.bounds_max)
    volume = np.prod(np.maximum(high - low, 0.0), axis=1)
    rng = np.random.default_rng(seed)
    batch = samplers._BRIDGE_BATCH
    which = np.minimum(
        np.searchsorted(np.cumsum(volume) / volume.sum(), rng.random(batch)), len(volume) - 1
    )
    x1 = low[which] + rng.random((batch, 3)) * (high[which] - low[which])
    x2 = x1 + rng.normal(0.0, 1.0, (batch, 3))
    blocked = signed_distances(world, np.vstack([x1, x2])).min(axis=1) < inflation(world)
    keep = blocked[:batch] & blocked[batch:] & world.contains(x2)
    middle = 0.5 * (x1[keep] + x2[keep])
    expected = middle[points_free(world, middle)] if len(middle) else middle
    found = bridge_samples(np.random.default_rng(seed), world, sigma=1.0)
    if len(expected):  # else a later batch answered: nothing to compare with
        np.testing.assert_array_equal(np.array([sample.point for sample in found]), expected)


def test_bridge_test_yields_nothing_without_obstacles():
    assert bridge_samples(np.random.default_rng(0), EMPTY, sigma=1.0) == []


@pytest.mark.parametrize("p1, p2", [(0.7, 0.3), (0.5, 0.8), (0.9, 0.1)])
def test_partition_frequencies_match_p1_and_p2(p1, p2):
    rng = np.random.default_rng(1)
    pair = pair_with_cost(EMPTY)
    sampler = PartitionSampler(p1, p2, r1=2.0, radius_coefficient=0.5)
    count = 6000
    targets, central = 0, 0
    for _ in range(count):
        point, is_target, _ = sampler.sample(rng, pair, pair.root_b)
        if is_target:
            targets += 1
            continue
        local = (point - pair.root_a) @ pair.frame
        central += (0 <= local[0] <= pair.c_min) and np.hypot(local[1], local[2]) <= 2.0
    sigma = np.sqrt(count * p2 * (1 - p2))
    assert abs((count - targets) - count * p2) < 4 * sigma
    random_points = count - targets
    # Among random points, the centre region's share is P1 (the edge region is the rest).
    share_sigma = np.sqrt(p1 * (1 - p1) / random_points)
    assert abs(central / random_points - p1) < 4 * share_sigma


def test_optimising_cylinder_sits_inside_the_ellipsoid():
    rng = np.random.default_rng(2)
    pair = pair_with_cost(EMPTY, cost=1.1 * np.linalg.norm(EMPTY.goal - EMPTY.start))
    sampler = PartitionSampler(1.0, 1.0, r1=2.0, radius_coefficient=0.9)
    points = np.array([sampler.sample(rng, pair, pair.root_b)[0] for _ in range(2000)])
    assert inside_ellipsoid(points, pair).all()


def test_ellipsoid_samples_lie_inside_and_are_uniform():
    rng = np.random.default_rng(3)
    c_min = np.linalg.norm(EMPTY.goal - EMPTY.start)
    pair = pair_with_cost(EMPTY, cost=1.2 * c_min)
    points = ellipsoid_points(rng, pair, 40000)
    assert inside_ellipsoid(points, pair).all()
    # Uniform: in the ellipsoid's own frame, scaled to the unit ball, the radius³ is uniform
    # and the octants are equally filled.
    semi = np.array([pair.best_cost / 2, *2 * [np.sqrt(pair.best_cost**2 - c_min**2) / 2]])
    unit = ((points - pair.centre) @ pair.frame) / semi
    cubed = np.linalg.norm(unit, axis=1) ** 3
    histogram, _ = np.histogram(cubed, bins=10, range=(0, 1))
    assert np.all(np.abs(histogram - 4000) < 4 * np.sqrt(4000))
    octants = np.unique((unit > 0) @ np.array([1, 2, 4]), return_counts=True)[1]
    assert np.all(np.abs(octants - 5000) < 4 * np.sqrt(5000))


@pytest.mark.parametrize("seed", range(8))
def test_apf_force_is_the_negative_gradient_of_its_potential(seed):
    rng = np.random.default_rng(seed)
    world = random_world(rng)
    guidance = APFGuidance(influence=1.5, exponent=int(rng.integers(1, 4)))
    checked = 0
    while checked < 25:
        point = rng.uniform(0, 10, 3)
        target = rng.uniform(0, 10, 3)
        from uavplan.geometry import signed_distances

        clearance = signed_distances(world, point[None])[0] - world.margin
        # Away from kinks of the distance field (inside, or at the influence boundary).
        if clearance.min() < 0.05 or np.any(np.abs(clearance - 1.5) < 0.01):
            continue
        h = 1e-6
        gradient = np.array(
            [
                (
                    guidance.potential(world, point + h * e, target)
                    - guidance.potential(world, point - h * e, target)
                )
                / (2 * h)
                for e in np.eye(3)
            ]
        )
        force = guidance.force(world, point, target)
        assert np.allclose(force, -gradient, rtol=1e-4, atol=1e-6), (point, target)
        checked += 1


@pytest.mark.parametrize("path", BUNDLED_WORLDS, ids=lambda p: p.stem)
def test_middle_point_is_free_and_in_the_bisecting_plane(path):
    world = load_world(path)
    middle, note = choose_middle_point(world, clearance=0.5)
    assert middle is not None, note
    axis = world.goal - world.start
    assert abs(np.dot(middle - 0.5 * (world.start + world.goal), axis)) < 1e-9 * np.linalg.norm(
        axis
    )
    assert points_free(world, middle)[0]


@pytest.mark.parametrize("seed", range(10))
def test_middle_point_keeps_its_clearance_from_every_obstacle(seed):
    rng = np.random.default_rng(400 + seed)
    world = random_world(rng, count=12)
    clearance = float(rng.uniform(0.05, 0.4))
    middle, note = choose_middle_point(world, clearance)
    if middle is None:
        assert "fell back to two trees" in note
        return
    midpoint = 0.5 * (world.start + world.goal)
    axis = (world.goal - world.start) / np.linalg.norm(world.goal - world.start)
    assert abs(np.dot(middle - midpoint, axis)) < 1e-9
    assert points_free(world, middle)[0]
    assert signed_distances(world, middle).min() >= world.margin + clearance - 1e-6
    if signed_distances(world, midpoint).min() >= world.margin + clearance:
        assert np.array_equal(middle, midpoint)


def test_a_midpoint_grazing_an_obstacle_is_moved_off_it():
    # Free, but 1 cm from a sphere: both trees would start by hugging it.
    grazing = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 5, 5],
            "goal": [10, 5, 5],
            "obstacles": [{"sphere": {"center": [5, 6.51, 5], "radius": 1.5}}],
        }
    )
    middle, note = choose_middle_point(grazing, clearance=0.2)
    assert "moved" in note and signed_distances(grazing, middle).min() >= 0.2 - 1e-6
    assert np.linalg.norm(middle - [5, 5, 5]) < 0.25  # the nearest such point of the plane


def test_middle_point_through_overlapping_obstacles_and_fallback():
    overlapping = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 5],
            "goal": [10, 0, 5],
            "obstacles": [
                {"sphere": {"center": [5, 0, 5], "radius": 1.5}},
                {"sphere": {"center": [5, 1.8, 5], "radius": 1.2}},
            ],
        }
    )
    middle, _ = choose_middle_point(overlapping, clearance=0.1)
    assert middle is not None and points_free(overlapping, middle)[0]
    assert abs(middle[0] - 5.0) < 1e-9
    walled = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 5, 5],
            "goal": [10, 5, 5],
            "obstacles": [{"box": {"min": [4, -1, -1], "max": [6, 11, 11]}}],
        }
    )
    middle, note = choose_middle_point(walled, clearance=0.1)
    assert middle is None and "fell back to two trees" in note


@pytest.mark.parametrize("seed", range(5))
def test_apf_with_known_distances_matches_apf_computing_them(seed):
    # The sampler hands its free point's distances to the guidance: same answer either way.
    rng = np.random.default_rng(seed)
    world = random_world(rng)
    guidance = APFGuidance(influence=1.5, max_shift=2.0)
    for point in rng.uniform(0, 10, (50, 3)):
        distances = signed_distances(world, point)[0]
        assert np.array_equal(
            guidance.guide(world, point, world.goal, distances),
            guidance.guide(world, point, world.goal),
        )

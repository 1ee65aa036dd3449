"""The compiled rejection sampler against numpy's, the specification: the same X_rand, the
same signed distances and the same generator state afterwards, for every region kind, over
many seeds and worlds (spheres, cylinders, boxes, mixed, with prisms, over terrain, none, and
crowded ones where rounds fail); and its helpers (CPython's ``math.dist``, numpy's pairwise
sum) bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sampling_worlds import KINDS, pairs, random_world, same_sample

from uavplan.planning import samplers
from uavplan.planning.samplers import PartitionSampler, Region, UniformSampler

pytest.importorskip("numba")

from uavplan.compiled import sampling  # noqa: E402


@pytest.mark.parametrize("kind", KINDS)
def test_rejection_is_numpys_for_every_region(kind):
    blocked = 0
    for seed in range(60):
        rng = np.random.default_rng(seed)
        # Up to 400 obstacles in 10 m: crowded enough that whole rounds are blocked.
        count = int(rng.choice([0, 1, 5, 30, 400]))
        numpy_pair, compiled_pair = pairs(rng, random_world(rng, kind, count))
        for region_kind in range(5):
            radius = float(rng.uniform(0.1, 3.0))
            draws = [np.random.default_rng([seed, region_kind]) for _ in range(2)]
            expected = samplers._rejection(
                numpy_pair.world, draws[0], Region(region_kind, numpy_pair, radius)
            )
            got = samplers._rejection(
                compiled_pair.world, draws[1], Region(region_kind, compiled_pair, radius)
            )
            assert same_sample(expected, got), (seed, region_kind)
            assert draws[0].random() == draws[1].random()  # the generator advanced alike
            blocked += expected.distances is None
    assert blocked  # some regions were buried in obstacles


def test_the_samplers_draw_numpys_points():
    """Whole draws of the presets' samplers (goal bias, regions, backoff's free points)."""
    uniform = UniformSampler(informed=True, goal_bias=0.05)
    partition = PartitionSampler(p1=0.5, p2=0.8, r1=1.5, radius_coefficient=1.2)
    for seed in range(40):
        rng = np.random.default_rng(seed)
        numpy_pair, compiled_pair = pairs(rng, random_world(rng, "mixed", 20))
        if seed % 2:
            numpy_pair.bound = compiled_pair.bound = math.inf  # searching, not optimising
        generators = [np.random.default_rng(seed) for _ in range(2)]
        for _ in range(20):
            for pick in (
                lambda rng, pair: uniform.sample(rng, pair, pair.root_b),
                lambda rng, pair: partition.sample(rng, pair, pair.root_b),
                lambda rng, pair: partition.sample(rng, pair, pair.root_b, uniform=True),
                lambda rng, pair: partition.free_sample(rng, pair),
            ):
                expected = pick(generators[0], numpy_pair)
                assert same_sample(expected, pick(generators[1], compiled_pair))
        assert generators[0].random() == generators[1].random()


def test_dist_is_cpythons_math_dist():
    rng = np.random.default_rng(7)
    points = rng.normal(size=(20000, 6)) * 10.0 ** rng.uniform(-6, 6, (20000, 1))
    points[:100, 3:] = points[:100, :3]  # equal points
    points[100:200, 4:] = points[100:200, 1:3]  # a zero coordinate difference
    points[200:210] = 1e-310 * rng.normal(size=(10, 6))  # subnormal differences
    for row in points:
        a, b = row[:3], row[3:]
        assert sampling.dist(*a, *b) == math.dist(a, b)


def test_pairwise_sum_is_numpys_sum():
    rng = np.random.default_rng(3)
    for count in [*range(0, 40), 127, 128, 129, 200, 257, 1000, 1031]:
        values = rng.normal(size=count + 5) * 10.0 ** rng.uniform(-3, 3, count + 5)
        assert sampling.pairwise_sum(values, 5, count) == values[5:].sum()

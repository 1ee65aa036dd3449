"""The compiled turn and pitch checks against ``uavplan.kinematics``: the same booleans on
random vertices over many seeds, on turns and pitches exactly at their limits, on zero-length,
vertical and signed-zero legs, on the broadcast shapes of ``MotionValidator.joins_ok``, on
empty and non-float inputs."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from uavplan import kinematics  # noqa: E402
from uavplan.compiled import kinematics as compiled  # noqa: E402
from uavplan.kinematics import KinematicLimits, pitch_angles, turn_angles  # noqa: E402

SEEDS = range(40)


def limits_for(rng: np.random.Generator) -> KinematicLimits:
    return KinematicLimits(*rng.choice([0.0, 10.0, 30.0, 45.0, 60.0, 89.9, 90.0, 135.0, 180.0], 3))


def vertices(rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(count, 3) ×3 random vertices: a mix of scales, with grid points (axis-aligned legs,
    right angles, straight continuations) and repeated or stacked points (zero-length and
    vertical legs)."""
    points = rng.normal(size=(3, count, 3)) * 10.0 ** rng.uniform(-3, 3, (3, count, 1))
    grid = rng.random(count) < 0.3
    points[:, grid] = rng.integers(-2, 3, (3, int(grid.sum()), 3)).astype(float)
    for i, j in ((0, 1), (1, 2)):
        same = rng.random(count) < 0.1
        points[j, same] = points[i, same]
        stacked = rng.random(count) < 0.1
        points[j, stacked, :2] = points[i, stacked, :2]
    return points[0], points[1], points[2]


def turns_expected(previous, here, following, limits):
    return turn_angles(previous, here, following) <= limits.max_yaw_deg + 1e-9


def pitches_expected(a, b, limits):
    pitch = pitch_angles(a, b)
    return (pitch <= limits.max_climb_deg + 1e-9) & (-pitch <= limits.max_descent_deg + 1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_turns_and_pitches_match_numpy_on_random_vertices(seed):
    rng = np.random.default_rng(seed)
    for count in (0, 1, 2, 5, 10, 11, 40, 300):
        previous, here, following = vertices(rng, count)
        limits = limits_for(rng)
        turned = compiled.turn_within(previous, here, following, limits)
        assert turned.dtype == bool and turned.shape == (count,)
        np.testing.assert_array_equal(turned, turns_expected(previous, here, following, limits))
        np.testing.assert_array_equal(
            turned, kinematics.turn_within(previous, here, following, limits)
        )
        pitched = compiled.pitch_within(here, following, limits)
        assert pitched.dtype == bool and pitched.shape == (count,)
        np.testing.assert_array_equal(pitched, pitches_expected(here, following, limits))


@pytest.mark.parametrize("seed", SEEDS)
def test_turns_and_pitches_exactly_at_the_limit(seed):
    """Limits set to the angles themselves (to the bit, and 1e-9 below, which the check's
    tolerance adds back): the rows in the kernel's band, decided by numpy's formula."""
    rng = np.random.default_rng(1000 + seed)
    previous, here, following = vertices(rng, 30)
    angles = turn_angles(previous, here, following)
    pitches = pitch_angles(here, following)
    for k in range(30):
        for shift in (0.0, -1e-9, -1e-9 + 1e-15, 1e-12, -1e-12):
            limits = KinematicLimits(
                angles[k] + shift, abs(pitches[k]) + shift, abs(pitches[k]) + shift
            )
            np.testing.assert_array_equal(
                compiled.turn_within(previous, here, following, limits),
                turns_expected(previous, here, following, limits),
            )
            np.testing.assert_array_equal(
                compiled.pitch_within(here, following, limits),
                pitches_expected(here, following, limits),
            )


def test_right_angles_straight_lines_and_reversals_at_their_limits():
    corners = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0], [2, 2, 0]])
    triples = [(a, b, c) for a in range(6) for b in range(6) for c in range(6)]
    previous, here, following = (corners[[t[i] for t in triples]] for i in range(3))
    for yaw in (0.0, 45.0, 90.0, 135.0, 180.0):
        for shift in (0.0, -1e-9):
            limits = KinematicLimits(yaw + shift)
            np.testing.assert_array_equal(
                compiled.turn_within(previous, here, following, limits),
                turns_expected(previous, here, following, limits),
            )


def test_signed_zeros_and_zero_length_legs():
    """Legs of ±0.0 components: numpy's einsum never makes a -0.0 dot product, so a turn after
    a zero-length leg is 0° or 90°, never 180°."""
    values = np.array([0.0, -0.0, 1.0, -1.0])
    grid = np.array(np.meshgrid(values, values, values, values, values, values)).reshape(6, -1).T
    here = np.zeros((len(grid), 3))
    previous = np.column_stack([grid[:, 0], grid[:, 1], grid[:, 2]])
    following = np.column_stack([grid[:, 3], grid[:, 4], grid[:, 5]])
    for yaw in (0.0, 90.0, 179.0):
        limits = KinematicLimits(yaw, 45.0, 45.0)
        np.testing.assert_array_equal(
            compiled.turn_within(previous, here, following, limits),
            turns_expected(previous, here, following, limits),
        )
        np.testing.assert_array_equal(
            compiled.pitch_within(previous, following, limits),
            pitches_expected(previous, following, limits),
        )


@pytest.mark.parametrize("seed", range(10))
def test_the_joins_broadcast(seed):
    """MotionValidator.joins_ok: (P, 1, 3), (1, 1, 3), (1, Q, 3) → (P, Q)."""
    rng = np.random.default_rng(2000 + seed)
    limits = limits_for(rng)
    for p, q in ((0, 3), (1, 1), (3, 0), (4, 7), (12, 30)):
        before, _, after = vertices(rng, max(p, q))
        here = rng.normal(size=3)
        if p and rng.random() < 0.5:
            before[0] = here
        args = (before[:p, None, :], here[None, None, :], after[None, :q, :])
        turned = compiled.turn_within(*args, limits)
        assert turned.shape == (p, q)
        np.testing.assert_array_equal(turned, turns_expected(*args, limits))
        np.testing.assert_array_equal(turned, kinematics.turn_within(*args, limits))


def test_other_inputs_are_converted_and_not_changed():
    """Integer, Fortran-ordered, read-only and sliced inputs (the kernels take float64 C rows)."""
    rng = np.random.default_rng(7)
    limits = KinematicLimits(45.0, 20.0, 30.0)
    previous, here, following = vertices(rng, 25)
    frozen = here.copy()
    frozen.setflags(write=False)
    integers = (here * 3).astype(int)
    for args in (
        (previous, frozen, following),
        (np.asfortranarray(previous), here, following),
        (previous[::-1], here[::-1], following[::-1]),
        (previous, integers, following),
        (previous.tolist(), here.tolist(), following.tolist()),
    ):
        copies = [np.array(a, copy=True) for a in args]
        np.testing.assert_array_equal(
            compiled.turn_within(*args, limits), turns_expected(*copies, limits)
        )
        np.testing.assert_array_equal(
            compiled.pitch_within(args[0], args[1], limits), pitches_expected(*copies[:2], limits)
        )
        for a, copy in zip(args, copies):
            np.testing.assert_array_equal(np.asarray(a), copy)
    assert len(compiled.turn_codes.signatures) == 1 and len(compiled.pitch_codes.signatures) == 1


def test_nan_and_infinite_vertices():
    values = np.array([np.nan, np.inf, -np.inf, 0.0, 1.0])
    grid = np.array(np.meshgrid(values, values, values, values)).reshape(4, -1).T
    previous = np.column_stack([grid[:, 0], grid[:, 1], np.zeros(len(grid))])
    following = np.column_stack([grid[:, 2], np.zeros(len(grid)), grid[:, 3]])
    here = np.zeros_like(previous)
    limits = KinematicLimits(90.0, 45.0, 45.0)
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(
            compiled.turn_within(previous, here, following, limits),
            turns_expected(previous, here, following, limits),
        )
        np.testing.assert_array_equal(
            compiled.pitch_within(previous, following, limits),
            pitches_expected(previous, following, limits),
        )

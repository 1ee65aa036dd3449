"""The motion validator against an independent check, and its call counts.

The reference here shares no code with the validator: segments by dense sampling of point
distances, pitch by eq. 6 from one atan2 per edge, turns by eq. 3-5's law of cosines on the
horizontal projections. Decisions too close to a limit to be told apart by the reference's own
rounding (or by the dense sampling's spacing) are left out, and the tests demand that most
edges are decided.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from support import dense_path_clearance, random_world

from uavplan.geometry import SegmentChecker
from uavplan.kinematics import KinematicLimits
from uavplan.planning.middle import choose_middle_point
from uavplan.planning.pair import SearchPair
from uavplan.planning.planner import Setup
from uavplan.planning.presets import PlannerParameters, build_strategy, get_preset
from uavplan.planning.problem import Budget
from uavplan.planning.search import Search
from uavplan.planning.validator import MotionCounts, MotionValidator

# Angles within this many degrees of a limit are not judged by the reference.
ANGLE_BAND = 1e-6
SPACING = 0.002  # metres between the dense check's points


def _pitch(a, b) -> float:
    """Eq. 6, signed: degrees above the horizontal of a→b."""
    return math.degrees(math.atan2(b[2] - a[2], math.hypot(b[0] - a[0], b[1] - a[1])))


def _turn(previous, here, following) -> float | None:
    """Eq. 3-5: the heading change at ``here``, 180° minus the angle of the horizontal triangle
    previous-here-following at ``here`` (law of cosines); 0 where a leg is vertical (it has no
    heading); None where the triangle is too thin for the law of cosines to be accurate."""
    a = math.dist(previous[:2], here[:2])
    b = math.dist(here[:2], following[:2])
    c = math.dist(previous[:2], following[:2])
    if a == 0.0 or b == 0.0:
        return 0.0
    cosine = (a * a + b * b - c * c) / (2 * a * b)
    if abs(cosine) > 1 - 1e-9:
        return None
    return 180.0 - math.degrees(math.acos(cosine))


def _within(angle: float | None, limit: float) -> bool | None:
    """Is ``angle`` within ``limit``, or None when too close to tell."""
    if angle is None or abs(angle - limit) <= ANGLE_BAND:
        return None
    return angle <= limit


def _reference_edge(side, start, end, before, after, limits) -> bool | None:
    """The edge start→end of a tree on ``side`` (tree b flies end → start), with the turns at
    its start from ``before`` and at its end on to ``after`` (None: no turn there)."""
    flown = (start, end) if side == 0 else (end, start)
    pitch = _pitch(*flown)
    verdicts = [_within(pitch, limits.max_climb_deg), _within(-pitch, limits.max_descent_deg)]
    if before is not None:
        verdicts.append(_within(_turn(before, start, end), limits.max_yaw_deg))
    if after is not None:
        verdicts.append(_within(_turn(start, end, after), limits.max_yaw_deg))
    if False in verdicts:
        return False
    return None if None in verdicts else True


def _random_limits(rng) -> KinematicLimits:
    """Limits across their range, now and then at the values that skip a test (yaw 180°,
    pitch 90°)."""
    return KinematicLimits(
        180.0 if rng.random() < 0.15 else float(rng.uniform(5, 179)),
        90.0 if rng.random() < 0.2 else float(rng.uniform(3, 89)),
        90.0 if rng.random() < 0.2 else float(rng.uniform(3, 89)),
    )


@pytest.mark.parametrize("seed", range(40))
def test_edges_ok_matches_the_angles_computed_explicitly(seed):
    rng = np.random.default_rng(3100 + seed)
    limits = _random_limits(rng)
    world = random_world(rng)
    validator = MotionValidator(world.segment_checker, limits)
    count = int(rng.integers(1, 25))
    positions = rng.uniform(0, 10, (30, 3))
    # Some neighbours straight above or below their node: a vertical leg has no heading.
    positions[:5, :2] = positions[5:10, :2]
    starts = positions[rng.integers(0, 30, count)]
    ends = rng.uniform(0, 10, (count, 3))
    # Neighbours before the starts by index (-1: a root, no turn), one shared point after.
    index = rng.integers(-1, 30, count)
    if rng.random() < 0.3:
        index[:] = rng.integers(0, 30, count)  # every edge has one
    elif rng.random() < 0.3:
        index[:] = -1  # none has one
    after = rng.uniform(0, 10, 3)
    side = int(rng.integers(2))
    for before_kind in ("indexed", "point", "none"):
        before = {
            "indexed": (positions, index),
            "point": positions[0],
            "none": None,
        }[before_kind]
        got = validator.edges_ok(side, starts, ends, before=before, after=after)
        # ... and the same with the indexed neighbour after the ends instead.
        got_after = validator.edges_ok(side, starts, ends, after=(positions, index))
        assert got.dtype == bool and got.shape == got_after.shape == (count,)
        for k in range(count):
            previous = {
                "indexed": positions[index[k]] if index[k] >= 0 else None,
                "point": positions[0],
                "none": None,
            }[before_kind]
            expected = _reference_edge(side, starts[k], ends[k], previous, after, limits)
            if expected is not None:
                assert got[k] == expected, (k, before_kind)
            following = positions[index[k]] if index[k] >= 0 else None
            expected = _reference_edge(side, starts[k], ends[k], None, following, limits)
            if expected is not None:
                assert got_after[k] == expected, k


def test_edges_ok_decides_most_random_edges_and_both_ways():
    """The reference leaves few edges undecided, and both answers occur (else the
    comparison above proves little)."""
    rng = np.random.default_rng(77)
    decided = allowed = refused = 0
    for _ in range(300):
        limits = _random_limits(rng)
        validator = MotionValidator(SegmentChecker(random_world(rng, count=0)), limits)
        start, end, before = rng.uniform(0, 10, (3, 3))
        side = int(rng.integers(2))
        got = validator.edges_ok(side, start[None], end[None], before=before)[0]
        expected = _reference_edge(side, start, end, before, None, limits)
        if expected is not None:
            decided += 1
            assert got == expected
            allowed += got
            refused += not got
    assert decided >= 295 and allowed >= 50 and refused >= 50


@pytest.mark.parametrize("seed", range(10))
def test_pitch_ok_flies_tree_b_toward_its_root(seed):
    rng = np.random.default_rng(3300 + seed)
    limits = KinematicLimits(90.0, float(rng.uniform(5, 60)), float(rng.uniform(5, 60)))
    validator = MotionValidator(SegmentChecker(random_world(rng, count=0)), limits)
    starts, ends = rng.uniform(0, 10, (2, 50, 3))
    for side in (0, 1):
        got = validator.pitch_ok(side, starts, ends)
        for k in range(50):
            expected = _reference_edge(side, starts[k], ends[k], None, None, limits)
            if expected is not None:
                assert got[k] == expected
    # Tree b's edges are tree a's flown the other way.
    assert np.array_equal(validator.pitch_ok(1, starts, ends), validator.pitch_ok(0, ends, starts))


@pytest.mark.parametrize("seed", range(10))
def test_turns_and_joins_match_the_law_of_cosines(seed):
    rng = np.random.default_rng(3400 + seed)
    limits = KinematicLimits(float(rng.uniform(5, 175)))
    validator = MotionValidator(SegmentChecker(random_world(rng, count=0)), limits)
    # More than kinematics.SCALAR_TURNS rows and fewer: both of turn_within's ways.
    for rows in (4, 30):
        previous, here, following = rng.uniform(0, 10, (3, rows, 3))
        got = validator.turns_ok(previous, here, following)
        for k in range(rows):
            expected = _within(_turn(previous[k], here[k], following[k]), limits.max_yaw_deg)
            if expected is not None:
                assert got[k] == expected
    before, after = rng.uniform(0, 10, (5, 3)), rng.uniform(0, 10, (7, 3))
    middle = rng.uniform(0, 10, 3)
    joins = validator.joins_ok(before, middle, after)
    assert joins.shape == (5, 7)
    for p in range(5):
        for q in range(7):
            expected = _within(_turn(before[p], middle, after[q]), limits.max_yaw_deg)
            if expected is not None:
                assert joins[p, q] == expected


@pytest.mark.parametrize("seed", range(8))
def test_free_matches_a_dense_check(seed):
    rng = np.random.default_rng(3500 + seed)
    world = random_world(rng)
    validator = MotionValidator(world.segment_checker, KinematicLimits())
    a = rng.uniform(0, 10, (60, 3))
    b = a + rng.normal(0, 2.0, (60, 3))
    free = validator.free(a, b)
    decided = 0
    for k in range(60):
        clearance = dense_path_clearance(world, np.vstack([a[k], b[k]]), SPACING)
        # The segment's least clearance is within SPACING / 2 of the samples' least.
        if clearance < -1e-9:
            assert not free[k]
        elif clearance > SPACING / 2 + 1e-9:
            assert free[k]
        else:
            continue
        decided += 1
    assert decided >= 55 and 0 < free.sum() < 60


def test_counts_count_each_call_and_item():
    rng = np.random.default_rng(5)
    world = random_world(rng)
    validator = MotionValidator(world.segment_checker, KinematicLimits(45.0, 30.0, 30.0))
    assert validator.counts == MotionCounts()
    points = rng.uniform(0, 10, (4, 6, 3))
    validator.free(points[0], points[1])
    validator.free(points[0][:2], points[1][:2], None, None)
    validator.edges_ok(0, points[0], points[1], before=points[2][0], after=points[3][0])
    validator.edges_ok(1, points[0][:3], points[1][:3])
    validator.turns_ok(points[0], points[1], points[2])
    validator.joins_ok(points[0][:2], points[1][0], points[2])
    # pitch_ok alone is part of another judgement (a straight link's): not counted apart.
    validator.pitch_ok(0, points[0], points[1])
    assert validator.counts == MotionCounts(
        segment_calls=2,
        segments=8,
        edge_calls=2,
        edges=9,
        turn_calls=1,
        turns=6,
        join_calls=1,
        joins=12,
    )


class _CountingChecker(SegmentChecker):
    """The world's real segment checker, counting the calls it gets from anywhere."""

    calls = 0
    segments = 0

    def free(self, a, b, distances_a=None, distances_b=None):
        self.calls += 1
        self.segments += len(a)
        return super().free(a, b, distances_a, distances_b)


@pytest.mark.parametrize(
    ("preset", "seed", "yaw"),
    [
        ("rrt-star", 0, 90.0),
        ("bi-rrt-star", 1, 60.0),
        ("baifr-unpruned", 2, 60.0),
        ("baifr", 3, 60.0),  # the refiner's prunes and taut paths too
    ],
)
def test_every_segment_test_of_a_search_goes_through_its_validator(preset, seed, yaw):
    rng = np.random.default_rng(3600 + seed)
    world = random_world(rng)
    preset = get_preset(preset)
    params = PlannerParameters(max_yaw_deg=yaw).resolved(world)
    strategy = build_strategy(preset, params, world, Setup.for_preset(preset).fuzzy_table)
    if strategy.trees == 4:
        middle, _ = choose_middle_point(world, params.middle_clearance)
        assert middle is not None
        pairs = [
            SearchPair(world, world.start, middle, ("T_s", "T_m1")),
            SearchPair(world, middle, world.goal, ("T_m2", "T_g")),
        ]
    else:
        pairs = [SearchPair(world, world.start, world.goal, ("T_s", "T_g"))]
    # Installed as the world's own checker: a test that bypassed the validator is counted too.
    checker = _CountingChecker(world)
    world.geometry.__dict__["segment_checker"] = checker
    search = Search(world, strategy, pairs, np.random.default_rng(seed))
    samples, _, _ = search.run(Budget(iterations=150), time.perf_counter())
    counts = search.motion.counts
    assert samples == 150
    if search.incumbent is not None:  # the refiner ran: its segment tests are counted too
        assert search.incumbent.path is not None and search.incumbent.refining
    assert counts.segment_calls == checker.calls > 0
    assert counts.segments == checker.segments >= counts.segment_calls
    # Choose-parent judges every new node's neighbours: at least one edge per node added.
    added = sum(tree.size - 1 for pair in pairs for tree in pair.trees)
    assert counts.edges >= added > 0 and counts.edges >= counts.edge_calls
    assert counts.turns >= counts.turn_calls > 0  # the onward turns of rewired nodes
    if strategy.trees == 4:
        assert counts.joins >= counts.join_calls > 0  # at the middle point, under a 60° limit
    else:
        assert counts.join_calls == 0

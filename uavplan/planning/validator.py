"""The engine's motion validator: may an edge be flown, and is its segment free?

One object decides every edge the search adds or keeps: choose-parent, rewiring, the links
between a pair's trees and the joins of the legs at the middle point. An edge is allowed when
its segment keeps the margin from every obstacle (the world's exact segment tests), its pitch
is within the climb and descent limits (eq. 6) in the direction it is flown, and the turns at
its ends (eq. 3-5) stay within the yaw limit.

Every check is batched over (K, 3) arrays, one numpy call per batch as the engine makes them:
a call's fixed cost (microseconds) is that of dozens of segments, so a batch is never split.
The validator also counts its calls, for tests and profiles.

Direction: tree a of a pair is flown from its root, tree b toward its root, so an edge
start→end of tree b is flown end→start. A turn's angle does not depend on the direction it is
flown (eq. 3-5 are symmetric), a pitch's sign does: ``pitch_ok`` is the one place that swaps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from uavplan.engines import KinematicKernels, kinematic_kernels
from uavplan.geometry import SegmentChecker
from uavplan.kinematics import KinematicLimits

if TYPE_CHECKING:
    from uavplan.world import World

# A neighbour of each edge's end for a turn: one (3,) point shared by every edge, or
# (positions (N, 3), index (K,)) — edge k's neighbour is positions[index[k]], none where
# index[k] < 0 (the end is a root) — or None (no turn judged there).
Neighbours = np.ndarray | tuple[np.ndarray, np.ndarray] | None


@dataclass
class MotionCounts:
    """What a validator was asked: calls and the items they judged."""

    segment_calls: int = 0  # calls of the segment checker
    segments: int = 0  # segments tested
    edge_calls: int = 0  # calls judging edges' pitch and end turns
    edges: int = 0  # edges judged
    turn_calls: int = 0  # calls judging turns alone (onward from a rewired node)
    turns: int = 0  # turns judged by those
    join_calls: int = 0  # calls judging the joins of two legs (the middle point)
    joins: int = 0  # pairings of the legs' links judged by those


@dataclass(frozen=True)
class MotionValidator:
    """The segment tests and the kinematic limits of one search, and their call counts."""

    checker: SegmentChecker
    limits: KinematicLimits
    counts: MotionCounts = field(default_factory=MotionCounts, compare=False)
    kernels: KinematicKernels = field(default_factory=lambda: kinematic_kernels("numpy"))

    @classmethod
    def for_world(cls, world: World, limits: KinematicLimits) -> MotionValidator:
        """The validator of ``world``'s engine: its segment checker and kinematic kernels."""
        return cls(world.segment_checker, limits, kernels=kinematic_kernels(world.engine))

    @cached_property
    def any_pitch(self) -> bool:
        # With climb and descent limits of 90° or more every pitch passes (arctan2 of a
        # non-negative horizontal length lies within ±90°): those tests are skipped.
        return self.limits.max_climb_deg >= 90.0 and self.limits.max_descent_deg >= 90.0

    @cached_property
    def any_turn(self) -> bool:
        return self.limits.max_yaw_deg >= 180.0

    def free(
        self,
        a: np.ndarray,
        b: np.ndarray,
        distances_a: np.ndarray | None = None,
        distances_b: np.ndarray | None = None,
    ) -> np.ndarray:
        """(K,) is segment a[k]→b[k] ((K, 3) each) clear of every obstacle by the margin?
        ``distances_a``, ``distances_b``: the ends' signed distances, (K, M) or (M,), if known
        (see ``SegmentChecker.free``; the answer is the same without them)."""
        counts = self.counts
        counts.segment_calls += 1
        counts.segments += len(a)
        return self.checker.free(a, b, distances_a, distances_b)

    def pitch_ok(self, side: int, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """(K,) do the edges starts[k]→ends[k] ((K, 3) each) of a tree on ``side`` pitch within
        the limits, flown start → end in tree a (``side`` 0) and end → start in tree b?"""
        if self.any_pitch:
            return np.ones(len(starts), dtype=bool)
        if side == 0:
            return self.kernels.pitch_within(starts, ends, self.limits)
        return self.kernels.pitch_within(ends, starts, self.limits)

    def edges_ok(
        self,
        side: int,
        starts: np.ndarray,
        ends: np.ndarray,
        before: Neighbours = None,
        after: Neighbours = None,
    ) -> np.ndarray:
        """(K,) may each edge starts[k]→ends[k] ((K, 3) each) of a tree on ``side`` be flown
        (kinematics only: ``free`` tests the segment)? Its pitch (``pitch_ok``), the turn at
        its start coming from ``before`` and the turn at its end going on to ``after``."""
        counts = self.counts
        counts.edge_calls += 1
        counts.edges += len(starts)
        ok = self.pitch_ok(side, starts, ends)
        if before is not None:
            ok = self._turns_at(ok, before, starts, ends, at_start=True)
        if after is not None:
            ok = self._turns_at(ok, after, starts, ends, at_start=False)
        return ok

    def _turns_at(
        self,
        ok: np.ndarray,
        neighbours: Neighbours,
        starts: np.ndarray,
        ends: np.ndarray,
        at_start: bool,
    ) -> np.ndarray:
        """``ok`` (K,) and-ed, in place, with the turns at the edges' starts (from
        ``neighbours``) or at their ends (on to ``neighbours``)."""
        limits = self.limits
        rows = None  # every edge
        if isinstance(neighbours, tuple):
            positions, index = neighbours
            has = index >= 0
            if has.all():
                points = positions[index]
            elif has.any():
                rows = has
                points = positions[index[has]]
                starts, ends = starts[has], ends[has]
            else:
                return ok
        else:
            points = repeat_rows(neighbours, len(starts))
        if at_start:
            turned = self.kernels.turn_within(points, starts, ends, limits)
        else:
            turned = self.kernels.turn_within(starts, ends, points, limits)
        if rows is None:
            ok &= turned
        else:
            ok[rows] &= turned
        return ok

    def turns_ok(self, previous: np.ndarray, here: np.ndarray, following: np.ndarray) -> np.ndarray:
        """(K,) is the turn at here[k] between previous[k]→here[k] and here[k]→following[k]
        ((K, 3) each) within the yaw limit?"""
        counts = self.counts
        counts.turn_calls += 1
        counts.turns += len(here)
        return self.kernels.turn_within(previous, here, following, self.limits)

    def joins_ok(self, before: np.ndarray, here: np.ndarray, after: np.ndarray) -> np.ndarray:
        """(P, Q) may a path arriving from before[p] ((P, 3)) at ``here`` (3,) go on to after[q]
        ((Q, 3)): the turn at a join of two legs (the middle point), every pairing at once."""
        counts = self.counts
        counts.join_calls += 1
        counts.joins += len(before) * len(after)
        return self.kernels.turn_within(
            before[:, None, :], here[None, None, :], after[None, :, :], self.limits
        )


def repeat_rows(point: np.ndarray, count: int) -> np.ndarray:
    """(count, 3) copies of the (3,) ``point``: the values np.broadcast_to gives, for a
    fraction of its cost (it builds an nditer per call)."""
    return point[None].repeat(count, 0)

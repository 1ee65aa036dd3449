"""The middle point of the four-tree search (section 4.1, Fig. 8).

The midpoint P of start-goal, if it keeps a clearance ΔPQ from every obstacle (beyond the
world's margin). Otherwise, in the plane γ through P perpendicular to start-goal, the nearest
point Q that does: Q is where a ray from P first leaves the obstacles inflated by ΔPQ and stays
out (overlapping obstacles included). The paper moves only a midpoint inside an obstacle, to
the plane's nearest free point plus ΔPQ; a midpoint just outside a surface is as poor a place
for two trees to start from (measured on envs/paper-like/8.yaml, its midpoint 2.5 cm from a
sphere: 74 median samples to baifr's first path, 51 with it moved), so the clearance is asked
of every middle point. When no ray reaches such a point within the bounds, there is no middle
point and the caller falls back to the two-tree search.
"""

from __future__ import annotations

import numpy as np

from uavplan.engines import kinematic_kernels
from uavplan.geometry import orthonormal_frame, points_free, signed_distance
from uavplan.kinematics import KinematicLimits
from uavplan.world import World

_RAYS = 36
_MARCHES = 200
# (R, 2) the rays' directions as (cos, sin) of evenly spaced angles, in the plane's own axes.
_CIRCLE = np.column_stack(
    [np.cos(2.0 * np.pi * np.arange(_RAYS) / _RAYS), np.sin(2.0 * np.pi * np.arange(_RAYS) / _RAYS)]
)


def choose_middle_point(
    world: World, clearance: float, paper_rule: bool = False
) -> tuple[np.ndarray | None, str]:
    """(middle point or None, a note saying what was done). ``clearance`` is ΔPQ.

    With ``paper_rule`` a free midpoint is kept however close it is to a surface (section 4.1
    as written); only a midpoint inside an obstacle is moved, to keep ΔPQ."""
    start, goal = world.start, world.goal
    midpoint = 0.5 * (start + goal)
    # Distances beyond the margin and ΔPQ: the middle point needs a non-negative one.
    keep = world.margin + clearance
    tolerance = 1e-7 * world.scale
    midpoint_distance = float(signed_distance(world, midpoint)[0])
    midpoint_depth = keep - midpoint_distance
    if midpoint_depth <= 0.0 or (paper_rule and midpoint_distance >= world.margin):
        return midpoint, "middle point: the start-goal midpoint"
    in_plane = orthonormal_frame((goal - start) / np.linalg.norm(goal - start))[:, 1:]
    directions = _CIRCLE @ in_plane.T  # (R, 3) unit rays in the bisecting plane
    # March outward on every ray by the depth inside the inflated obstacles: inside a union of
    # obstacles the deepest one must be left first, so that depth never overshoots the ray's
    # first exit (overlapping obstacles included, Fig. 8). Rays converge on their exits from
    # below; the nearest exit over all rays is Q.
    radius = np.zeros(_RAYS)
    depth = np.full(_RAYS, midpoint_depth)  # every ray starts at the midpoint
    for _ in range(_MARCHES):
        out = depth <= tolerance
        if out.any() and radius[out].min() <= radius[~out].min(initial=np.inf):
            break
        radius = np.where(out, radius, radius + depth + tolerance)
        depth = keep - signed_distance(world, midpoint + radius[:, None] * directions)
    order = np.argsort(np.where(out, radius, np.inf))
    for ray in order[: int(out.sum())]:
        candidate = midpoint + (radius[ray] + tolerance) * directions[ray]
        if points_free(world, candidate)[0]:
            return candidate, (
                f"middle point: moved {radius[ray]:.3g} m from the midpoint within the "
                f"bisecting plane, to keep {clearance:.3g} m from the obstacles"
            )
    return None, "no free middle point in the bisecting plane: fell back to two trees"


# Candidates of choose_middle_in_sight: rays in the bisecting plane and radii along them, as
# fractions of half the start-goal distance.
_SIGHT_RAYS = 16
_SIGHT_RADII = np.linspace(0.1, 1.0, 10)
# (R, 2) the rays' directions as (cos, sin), in the plane's own axes.
_SIGHT_CIRCLE = np.column_stack(
    [
        np.cos(2.0 * np.pi * np.arange(_SIGHT_RAYS) / _SIGHT_RAYS),
        np.sin(2.0 * np.pi * np.arange(_SIGHT_RAYS) / _SIGHT_RAYS),
    ]
)
# A tree's path over a blocked leg, as a multiple of the leg's straight line: about what a first
# path of bi-rrt-star costs on the generated worlds (1.1-1.3 times the straight line).
_DETOUR = 1.2


def choose_middle_in_sight(
    world: World,
    clearance: float,
    limits: KinematicLimits,
    drop_blind: bool = False,
    march: bool = True,
) -> tuple[np.ndarray | None, str]:
    """The middle point chosen among candidates in the bisecting plane by what they see.

    Candidates: the point of ``choose_middle_point`` and a polar grid of the bisecting plane
    (16 rays, radii up to half the start-goal distance), each keeping ΔPQ. A candidate that
    sees the start and the goal (free, flyable straight legs) makes a first path with no
    sample; one that sees either end makes its half a straight link. The candidate with the
    shortest expected path wins: a leg in sight counts its length, a blocked one ``_DETOUR``
    times it, so a far detour in plain sight loses to a near point with a leg blocked. If the
    winner sees neither end, the ``choose_middle_point`` answer stands. The test is one
    batched segment check, cheaper than a few samples.

    With ``drop_blind`` there is no middle point (None) when the winner sees neither end, and
    without ``march`` the midpoint (if clear) stands for ``choose_middle_point``'s candidate:
    its march out of the obstacles costs more than the segment check (forest worlds: 1.3 of
    2.9 ms CPU) and its point is rarely the winner.
    """
    start, goal = world.start, world.goal
    midpoint = 0.5 * (start + goal)
    if march or not drop_blind:
        fallback, note = choose_middle_point(world, clearance)
    else:  # a candidate only (kept if clear): the answer never falls back to it
        fallback, note = midpoint, ""
    half = 0.5 * float(np.linalg.norm(goal - start))
    in_plane = orthonormal_frame((goal - start) / (2.0 * half))[:, 1:]
    directions = _SIGHT_CIRCLE @ in_plane.T
    grid = midpoint + (half * _SIGHT_RADII)[:, None, None] * directions[None]
    candidates = grid.reshape(-1, 3)
    if fallback is not None:
        candidates = np.vstack([fallback, candidates])
    keep = world.margin + clearance
    candidates = candidates[world.contains(candidates)]
    candidates = candidates[signed_distance(world, candidates) >= keep]
    if len(candidates) == 0:
        return (
            (None, "no free middle point candidate: two trees") if drop_blind else (fallback, note)
        )
    count = len(candidates)
    starts = np.empty((2 * count, 3))
    starts[:count], starts[count:] = start, candidates
    ends = np.empty((2 * count, 3))
    ends[:count], ends[count:] = candidates, goal
    # The world's engine checks the pitch and the turn, as the motion validator does.
    kernels = kinematic_kernels(world.engine)
    seen = world.segment_checker.free(starts, ends) & kernels.pitch_within(starts, ends, limits)
    seen_legs = np.column_stack([seen[:count], seen[count:]])  # (C, 2) start leg, goal leg
    # Seeing both ends makes a two-leg path: only if its turn at the candidate is flyable;
    # otherwise the goal leg counts as blocked.
    both = np.flatnonzero(seen_legs.all(axis=1))
    if len(both):
        ends_of_both = np.empty((2, len(both), 3))
        ends_of_both[0], ends_of_both[1] = start, goal
        turn_ok = kernels.turn_within(ends_of_both[0], candidates[both], ends_of_both[1], limits)
        seen_legs[both[~turn_ok], 1] = False
    legs = np.column_stack(
        [np.linalg.norm(candidates - start, axis=1), np.linalg.norm(goal - candidates, axis=1)]
    )
    # Expected length through each candidate: a leg in sight is its straight line, a blocked
    # one a tree's path, taken as _DETOUR times its straight line.
    expected = np.where(seen_legs, legs, _DETOUR * legs).sum(axis=1)
    best = int(np.argmin(expected))
    sees = int(seen_legs[best].sum())
    if sees == 0:
        if drop_blind:
            return None, "no middle point in sight of either end: two trees"
        return fallback, note
    ends_seen = {2: "the start and the goal", 1: "one end"}[sees]
    return candidates[best], (
        f"middle point: {np.linalg.norm(candidates[best] - midpoint):.3g} m from the midpoint "
        f"within the bisecting plane, in sight of {ends_seen}"
    )

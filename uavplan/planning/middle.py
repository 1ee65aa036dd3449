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

from uavplan.geometry import orthonormal_frame, points_free, signed_distance
from uavplan.world import World

_RAYS = 36
_MARCHES = 200
# (R, 2) the rays' directions as (cos, sin) of evenly spaced angles, in the plane's own axes.
_CIRCLE = np.column_stack(
    [np.cos(2.0 * np.pi * np.arange(_RAYS) / _RAYS), np.sin(2.0 * np.pi * np.arange(_RAYS) / _RAYS)]
)


def choose_middle_point(world: World, clearance: float) -> tuple[np.ndarray | None, str]:
    """(middle point or None, a note saying what was done). ``clearance`` is ΔPQ."""
    start, goal = world.start, world.goal
    midpoint = 0.5 * (start + goal)
    # Distances beyond the margin and ΔPQ: the middle point needs a non-negative one.
    keep = world.margin + clearance
    tolerance = 1e-7 * world.scale
    midpoint_depth = keep - float(signed_distance(world, midpoint)[0])
    if midpoint_depth <= 0.0:  # the midpoint lies in the (convex) bounds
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

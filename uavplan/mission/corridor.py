"""The swept corridor certified: every corner region the autopilot may cut (mission.cornering),
grown by the world's margin and the model's tolerance, checked with the world's exact signed
distances; blocked corners repaired where the firmware allows, the rest refused (issue 25).

Certification (conservative up to a tangency allowance of 1e-6 · world.scale, as the exact
tests allow 1e-9 · world.scale): spheres, cylinders and boxes are convex, so their signed
distance (geometry.PointField, exact) is a convex function that lies above its tangent plane
at any point; prisms (non-convex footprints) and the ground get the weaker 1-Lipschitz bound.
Over a piece of a triangle, the least of those bounds bounds the clearance from below; branch and bound splits pieces until the bound proves the triangle
free, a point of it is found inside the margin, or a depth cap is reached (then: blocked).
Unlike a Lipschitz bound, the tangent planes prove a corner whose legs graze an obstacle
from outside the turn (its legs are free, tangency included) without endless splitting.

Repairs, per blocked corner: ArduPilot copter, a hold there (param1, whole seconds: not a
fast waypoint, so no blend); PX4 copter, a smaller acceptance radius (param2, which PX4
honours for multicopters), halved until the corner is free; planes: none (refused). The world's bounds and the geofence are not checked here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavplan.geometry import clearance, ground_gap, signed_distance, signed_distances
from uavplan.mission.cornering import (
    COPTER,
    AutopilotSettings,
    CornerRegions,
    corner_regions,
    largest_modelled_acceptance,
)
from uavplan.mission.items import ARDUPILOT
from uavplan.world import World

# Certification's tangency allowance and the clearance's accuracy, as multiples of
# world.scale, and the most rounds of splitting a triangle in sixteen.
TANGENCY_PER_SCALE = 1e-6
CLEARANCE_TOLERANCE_PER_SCALE = 1e-3
MAX_DEPTH = 7  # rounds of 16 pieces each
MAX_PIECES = 1024  # pieces of one triangle in a round
# ArduPilot's hold repair (its loiter time is whole seconds); the smallest acceptance radius
# tried for PX4 before the corner is refused (a GNSS fix is not much better than this).
HOLD_S = 1.0
MIN_ACCEPTANCE_M = 0.01


def _piece_bounds(world: World, pieces: np.ndarray, extra: float) -> tuple[np.ndarray, ...]:
    """Clearance (signed distance - margin - ``extra``) found at points of each triangle of
    ``pieces`` (P, 3, 3) (its centroid and the vertex its bound points to), and a lower bound
    of it over the piece.

    Every surface's signed distance is 1-Lipschitz, so over a piece it is at least its value
    at the centroid less the piece's reach: that bounds prisms (non-convex footprints) and the
    ground (``geometry.ground_gap``, 1-Lipschitz). Spheres, cylinders and boxes are convex, so
    theirs lies above its tangent plane at the centroid, whose least value over the piece is
    at a vertex: a tighter bound (obstacles the Lipschitz bound already puts beyond the
    centroid's own value cannot lower it and are skipped)."""
    centroid = pieces.mean(axis=1)
    distances = signed_distances(world, centroid)  # (P, M)
    nearest = signed_distance(world, centroid)  # (P,) every surface, the ground included
    reach = np.linalg.norm(pieces - centroid[:, None], axis=2).max(axis=1)
    convex = world.point_field.first_prism  # columns before it: spheres, cylinders, boxes
    bound = np.minimum(nearest, distances[:, convex:].min(axis=1, initial=np.inf) - reach)
    if world.terrain is not None:
        bound = np.minimum(bound, world.margin + ground_gap(world, centroid) - reach)
    k, m = np.nonzero(distances[:, :convex] - reach[:, None] < nearest[:, None])
    found = nearest
    if len(k):
        normal = world.point_field.normals(centroid[k], m)  # (Q, 3) unit gradients
        along = np.einsum("qvj,qj->qv", pieces[k] - centroid[k, None], normal)
        np.minimum.at(bound, k, distances[k, m] + along.min(axis=1))
        # The vertex the nearest obstacle's plane points to: a real point, often the minimum.
        own = (m == distances[:, :convex].argmin(axis=1)[k]).nonzero()[0]
        vertex = pieces[k[own], along[own].argmin(axis=1)]
        found = nearest.copy()
        found[k[own]] = np.minimum(nearest[k[own]], signed_distance(world, vertex))
    shift = world.margin + extra
    return found - shift, bound - shift


def triangle_clearance(
    world: World, triangles: np.ndarray, extra: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Least clearance (signed distance - margin - ``extra``) over each triangle (K, 3, 3):
    (K,) lower bounds and (K,) values found at points of it, metres.

    Branch and bound over pieces (``_piece_bounds``), split in sixteen while a piece's bound is
    below minus the tangency allowance (1e-6 · world.scale) or more than 1e-3 · world.scale
    (or a tenth of the value) below the best value found, until a point is found inside the
    margin (then the triangle is blocked, its lower bound loose), or a triangle would need
    more than ``MAX_PIECES`` pieces (then it stays undecided). The true least clearance
    lies between the two answers; a triangle is free when its lower bound is at least minus
    the tangency allowance. +inf with no obstacles.
    """
    triangles = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    count = len(triangles)
    lower, best = np.full(count, np.inf), np.full(count, np.inf)
    if count == 0 or (world.obstacle_count == 0 and world.terrain is None):
        return lower, best
    accuracy = CLEARANCE_TOLERANCE_PER_SCALE * world.scale
    tangency = TANGENCY_PER_SCALE * world.scale
    pieces, owner = triangles, np.arange(count)
    for depth in range(MAX_DEPTH + 1):
        value, bound = _piece_bounds(world, pieces, extra)
        np.minimum.at(best, owner, value)
        # Accurate to 1e-3 · scale near the margin, to a tenth of the clearance beyond it; a
        # triangle with a point found inside the margin is blocked: no more splitting.
        slack = np.maximum(accuracy, 0.1 * best[owner])
        split = (best[owner] >= -tangency) & ((bound < best[owner] - slack) | (bound < -tangency))
        if depth == MAX_DEPTH:
            split[:] = False
        # A triangle grazing a curved surface along a whole edge would need ever more pieces:
        # past a budget it stays undecided (counted blocked, conservative).
        crowded = np.bincount(owner[split], minlength=count) * 16 > MAX_PIECES
        split &= ~crowded[owner]
        np.minimum.at(lower, owner[~split], bound[~split])
        pieces, owner = pieces[split], owner[split]
        if not len(pieces):
            break
        # 16 a round (fewer rounds of fixed numpy cost), each child an affine mix of corners.
        pieces = np.einsum("cvw,pwj->pcvj", _SIXTEENTHS, pieces).reshape(-1, 3, 3)
        owner = np.repeat(owner, 16)
    return lower, best


def _quarters(pieces: np.ndarray) -> np.ndarray:
    """(4P, 3, 3) the four triangles of each of (P, 3, 3) ``pieces`` cut at edge midpoints."""
    a, b, c = pieces[:, 0], pieces[:, 1], pieces[:, 2]
    ab, bc, ca = 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)
    return np.concatenate(
        [
            np.stack([a, ab, ca], 1),
            np.stack([ab, b, bc], 1),
            np.stack([ca, bc, c], 1),
            np.stack([ab, bc, ca], 1),
        ]
    )


# (16, 3, 3) each sixteenth of a triangle as weights of its corners: child c's vertex v is
# Σ_w _SIXTEENTHS[c, v, w] · corner w (quarters of quarters, built once).
_SIXTEENTHS = _quarters(_quarters(np.eye(3)[None]))


def triangles_free(world: World, lower: np.ndarray) -> np.ndarray:
    """(K,) the triangles whose clearance lower bounds ``lower`` certify them free."""
    return lower >= -TANGENCY_PER_SCALE * world.scale


def _modelled_clearance(
    world: World, regions: CornerRegions, rows: np.ndarray, extra: float
) -> tuple[np.ndarray, np.ndarray]:
    """``triangle_clearance`` of the regions' triangles at ``rows`` (lower bounds, values
    found), -inf where a corner is not modelled (its triangle bounds nothing)."""
    lower, best = np.full(len(rows), -np.inf), np.full(len(rows), -np.inf)
    triangles = regions.triangles[rows]
    # A corner not cut (a hold) is the waypoint itself: its clearance, no search.
    point = (triangles == triangles[:, 1:2]).all(axis=(1, 2))
    lower[point] = best[point] = clearance(world, triangles[point, 1]) - extra
    search = regions.modelled[rows] & ~point
    lower[search], best[search] = triangle_clearance(world, triangles[search], extra)
    return lower, best


@dataclass(frozen=True, eq=False)
class Corridor:
    """The certified corridor of a mission's waypoints.

    ``regions`` the final corner bounds; ``clearance_m`` (N,) the least clearance of each
    waypoint's region (its corner triangle; the point itself at start and goal);
    ``acceptance_m`` and ``hold_s`` (N,) each waypoint's param2 and param1 after the repairs;
    before them, ``broken`` how many corners were not certified free (unmodelled ones among
    them) and ``breached`` how many had a point found inside the margin; ``repairs`` and ``refusals``
    one line each (a refusal: a corner that could not be made safe)."""

    firmware: str
    vehicle: str
    tolerance_m: float
    regions: CornerRegions
    clearance_m: np.ndarray
    acceptance_m: np.ndarray
    hold_s: np.ndarray
    broken: int
    breached: int
    repairs: tuple[str, ...] = ()
    refusals: tuple[str, ...] = ()

    @property
    def safe(self) -> bool:
        return not self.refusals

    def to_dict(self) -> dict[str, Any]:
        """The ``corridor`` key of the JSON plan result."""
        regions = self.regions
        return {
            "firmware": self.firmware,
            "vehicle": self.vehicle,
            "tolerance_m": self.tolerance_m,
            "safe": self.safe,
            "broken_before_repair": self.broken,
            "breached_before_repair": self.breached,
            "clearance_m": [_finite_or_none(v) for v in self.clearance_m],
            "repairs": list(self.repairs),
            "refusals": list(self.refusals),
            "corners": [
                {
                    "waypoint": int(i),
                    "entry": e.tolist(),
                    "corner": c.tolist(),
                    "exit": x.tolist(),
                    "modelled": bool(m),
                }
                for i, e, c, x, m in zip(
                    regions.index,
                    regions.entry,
                    regions.corner,
                    regions.exit,
                    regions.modelled,
                    strict=True,
                )
            ],
        }


def corridor_summary(corridor: Corridor) -> str:
    """One line: the corners certified, repaired and refused, and the least clearance."""
    least = corridor.clearance_m.min(initial=np.inf)
    return (
        f"{len(corridor.regions.index)} corners ({corridor.firmware} {corridor.vehicle}): "
        f"{corridor.broken} not certified as flown, {len(corridor.repairs)} repaired, "
        f"{len(corridor.refusals)} refused; least clearance "
        + (f"{least:.3g} m" if math.isfinite(least) else "n/a")
    )


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def certify_corridor(
    world: World,
    waypoints: np.ndarray,
    firmware: str,
    autopilot: AutopilotSettings,
    acceptance_m: float,
    speed: float,
) -> Corridor:
    """Certify the corridor flying ``waypoints`` (N, 3) whose legs are already free, with
    each waypoint's param2 ``acceptance_m`` at ``speed`` m/s; repair what the firmware
    allows and name each repair; what cannot be made safe is a refusal."""
    w = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    param2 = np.full(len(w), float(acceptance_m))
    hold = np.zeros(len(w))
    tolerance = autopilot.tolerance_m

    regions = corner_regions(w, firmware, autopilot, param2, hold, speed)
    lower, best = _modelled_clearance(world, regions, np.arange(len(regions.index)), tolerance)
    free = regions.modelled & triangles_free(world, lower)
    broken = int((~free).sum())
    breached = int((regions.modelled & (best < -TANGENCY_PER_SCALE * world.scale)).sum())
    before, modelled_before = best.copy(), regions.modelled.copy()

    def rejudge(corners: np.ndarray) -> CornerRegions:
        """The regions after a repair, ``lower`` and ``free`` updated at interior waypoint
        indices ``corners`` (only those change)."""
        regions = corner_regions(w, firmware, autopilot, param2, hold, speed)
        rows = corners - 1
        lower[rows] = _modelled_clearance(world, regions, rows, tolerance)[0]
        free[rows] = regions.modelled[rows] & triangles_free(world, lower[rows])
        return regions

    repairs: list[str] = []
    blocked = regions.index[~free]
    if len(blocked) and autopilot.vehicle == COPTER and firmware == ARDUPILOT:
        hold[blocked] = HOLD_S
        regions = rejudge(blocked)
        repairs = [
            f"waypoint {i}: the S-curve's corner cut {_breach(before[i - 1])}: hold {HOLD_S:g} s "
            "there (param1), so ArduPilot does not cut it"
            + ("" if free[i - 1] else " (still not free)")
            for i in blocked
        ]
    elif len(blocked) and autopilot.vehicle == COPTER:
        # A smaller acceptance radius, halved down to MIN_ACCEPTANCE_M. (A hold would not
        # help: PX4 leaves a held waypoint from within the radius, a larger region.)
        radius = 2.0 * np.minimum(autopilot.acceptance(param2), largest_modelled_acceptance(w))
        todo = blocked
        while len(todo):
            radius[todo] *= 0.5
            todo = todo[radius[todo] >= MIN_ACCEPTANCE_M]
            param2[todo] = radius[todo]
            regions = rejudge(todo)
            todo = todo[~free[todo - 1]]
        failed = blocked[~free[blocked - 1]]
        param2[failed] = acceptance_m  # nothing kept where nothing helped
        regions = rejudge(failed)
        repairs = [
            f"waypoint {i}: the turn inside the acceptance radius "
            + (
                _breach(before[i - 1])
                if modelled_before[i - 1]
                else "reaches beyond half a leg (PX4 would skip waypoints)"
            )
            + f": acceptance radius (param2) {param2[i]:.3g} m there"
            for i in blocked
            if free[i - 1]
        ]
    refusals = [
        f"waypoint {i}: the corridor at this corner cannot be made safe "
        + (
            "(the corner is not modelled: the turn reaches beyond half a leg)"
            if not modelled
            else f"({firmware} {autopilot.vehicle}: no repair keeps the margin)"
        )
        for i, ok, modelled in zip(regions.index, free, regions.modelled, strict=True)
        if not ok
    ]
    per_waypoint = clearance(world, w) - tolerance
    per_waypoint[regions.index] = lower
    return Corridor(
        firmware=firmware,
        vehicle=autopilot.vehicle,
        tolerance_m=tolerance,
        regions=regions,
        clearance_m=per_waypoint,
        acceptance_m=param2,
        hold_s=hold,
        broken=broken,
        breached=breached,
        repairs=tuple(repairs),
        refusals=tuple(refusals),
    )


def _breach(found_m: float) -> str:
    """How a corner region breaks the margin, from the least clearance found at a point."""
    if found_m < 0:  # within the tangency allowance too: the message says by how much
        return f"breaks the margin (by {-found_m:.3g} m or more)"
    return "cannot be proved to keep the margin"

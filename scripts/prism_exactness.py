"""Exactness of the prism tests against an independent reference (issue 22's target: over
100,000 random segments the exact test and a dense check never disagree outside a band of
1e-9 × scale; distances agree with a brute-force reference to 1e-9).

    python scripts/prism_exactness.py [--worlds 100] [--segments 1000] [--seed 22000]

Each world (seed + i): a 40 m cube (scale 40), 6 prisms drawn around it (rotated rectangles,
L, U and star footprints, courtyards with a hole; either winding), a margin drawn from
{0, U(0, 2)} (0 in one world of five), and ``--segments`` segments: uniform ends, a third of
them short, a third ending near a prism's surface. The reference is shapely (GEOS): the
distance from (x, y) to each footprint's boundary, signed by containment, combined with z
exactly; along a segment it is sampled at 257 points, and wherever the sampled minimum lies
within the Lipschitz bound (half the spacing) of the margin, every bracket that could hold
such a value is zoomed into: 33 samples, then the bracket around the least of them, 7 times
(each 16× narrower, to below 1e-9 m of spacing on these lengths).

A segment is a disagreement when the verdicts differ and the reference minimum lies more
than 1e-9 × scale from the margin. Printed: segments, disagreements, those inside the band,
and the largest |exact − reference| signed distance over ``--segments`` random points per
world (the brute-force distance check).
"""

from __future__ import annotations

import argparse

import numpy as np
import shapely

from uavplan.geometry import segments_free, signed_distances
from uavplan.world import world_from_data

SIZE = 40.0
SAMPLES = 257
ZOOM, LEVELS = 33, 7  # refinement: samples per bracket, and levels (each 16× narrower)
SHAPES = {
    "rectangle": [[-1, -0.5], [1, -0.5], [1, 0.5], [-1, 0.5]],
    "l": [[0, 0], [2, 0], [2, 0.8], [0.8, 0.8], [0.8, 2], [0, 2]],
    "u": [[0, 0], [2, 0], [2, 2], [1.4, 2], [1.4, 0.6], [0.6, 0.6], [0.6, 2], [0, 2]],
    "courtyard": [[0, 0], [2, 0], [2, 2], [0, 2]],
}
COURT = [[0.5, 0.5], [0.5, 1.5], [1.5, 1.5], [1.5, 0.5]]


def _prism(rng: np.random.Generator) -> dict:
    kind = rng.choice([*SHAPES, "star"])
    if kind == "star":
        count = int(rng.integers(5, 10))
        angle = (np.arange(count) + rng.uniform(0, 0.8, count)) * (2 * np.pi / count)
        radius = rng.uniform(0.3, 1.2, count)
        shell = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    else:
        shell = np.array(SHAPES[kind], float)
    centre = shell.mean(axis=0)
    turn = rng.uniform(0, 2 * np.pi)
    rotation = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    scale, offset = rng.uniform(3, 8), rng.uniform(-12, 12, 2)

    def place(ring):
        ring = (np.asarray(ring, float) - centre) @ rotation.T * scale + offset
        return (ring[::-1] if rng.random() < 0.5 else ring).tolist()

    low = float(rng.uniform(-15, 5))
    body = {"footprint": place(shell), "z_min": low, "z_max": low + float(rng.uniform(3, 20))}
    if kind == "courtyard":
        body["holes"] = [place(COURT)]
    return {"prism": body}


def random_world(rng: np.random.Generator, index: int):
    margin = 0.0 if index % 5 == 0 else float(rng.uniform(0, 2))
    return world_from_data(
        {
            "bounds": {"min": [-SIZE / 2] * 3, "max": [SIZE / 2] * 3},
            "start": [-SIZE / 2] * 3,
            "goal": [SIZE / 2] * 3,
            "safety_margin": margin,
            "obstacles": [_prism(rng) for _ in range(6)],
        },
        source=f"world {index}",
    )


class Reference:
    """Signed distances to a world's prisms by shapely, independent of uavplan's formulas."""

    def __init__(self, world):
        p = world.prisms
        self.polygons = [shapely.Polygon(s, h) for s, h in zip(p.shells, p.holes)]
        self.boundaries = [polygon.boundary for polygon in self.polygons]
        for shape in (*self.polygons, *self.boundaries):
            shapely.prepare(shape)
        self.mid = 0.5 * (p.z_min + p.z_max)
        self.half = 0.5 * (p.z_max - p.z_min)

    def distances(self, points: np.ndarray) -> np.ndarray:
        """(N, P) signed distances."""
        xy = shapely.points(points[:, :2])
        out = np.empty((len(points), len(self.polygons)))
        for m, polygon in enumerate(self.polygons):
            horizontal = shapely.distance(self.boundaries[m], xy)
            horizontal = np.where(shapely.contains(polygon, xy), -horizontal, horizontal)
            vertical = np.abs(points[:, 2] - self.mid[m]) - self.half[m]
            r, v = np.maximum(horizontal, 0), np.maximum(vertical, 0)
            out[:, m] = np.hypot(r, v) + np.minimum(np.maximum(horizontal, vertical), 0)
        return out

    def least(self, points: np.ndarray) -> np.ndarray:
        return self.distances(points).min(axis=1)


def _reference_minimum(reference, a, b, margin) -> np.ndarray:
    """(K,) the reference's least signed distance along each segment (refined near margin)."""
    t = np.linspace(0.0, 1.0, SAMPLES)
    points = (a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]).reshape(-1, 3)
    sampled = reference.least(points).reshape(len(a), SAMPLES)
    least = sampled.min(axis=1)
    slack = 0.5 * np.linalg.norm(b - a, axis=1) / (SAMPLES - 1)
    # Brackets that may hold a value within the band of the margin (Lipschitz bound), of the
    # segments whose verdict the samples leave open; zoomed in, all at once, level by level.
    open_ = np.abs(least - margin) <= slack + 1e-12
    segment, index = np.nonzero(open_[:, None] & (sampled - 2 * slack[:, None] <= margin))
    lo = t[np.maximum(index - 1, 0)]
    hi = t[np.minimum(index + 1, SAMPLES - 1)]
    steps = np.linspace(0.0, 1.0, ZOOM)
    for _ in range(LEVELS):
        if not len(segment):
            break
        s = lo[:, None] + (hi - lo)[:, None] * steps  # (B, ZOOM)
        d = b[segment] - a[segment]
        at = (a[segment][:, None, :] + s[..., None] * d[:, None, :]).reshape(-1, 3)
        values = reference.least(at).reshape(len(segment), ZOOM)
        np.minimum.at(least, segment, values.min(axis=1))
        best = values.argmin(axis=1)
        rows = np.arange(len(segment))
        lo = s[rows, np.maximum(best - 1, 0)]
        hi = s[rows, np.minimum(best + 1, ZOOM - 1)]
    return least


def _segments(rng, world, count):
    low, high = world.bounds_min, world.bounds_max
    a = rng.uniform(low, high, (count, 3))
    b = rng.uniform(low, high, (count, 3))
    short = slice(0, count // 3)
    b[short] = a[short] + rng.normal(0, 2.0, (count // 3, 3))
    # A third ending near a surface: pulled along the distance's gradient onto the margin.
    near = slice(count // 3, 2 * count // 3)
    field = world.point_field
    distance = field.signed_distances(a[near])
    nearest = distance.argmin(axis=1)
    normal = np.array([field.normals(p, [m])[0] for p, m in zip(a[near], nearest)])
    depth = distance[np.arange(len(nearest)), nearest] - world.margin
    a[near] -= (depth + rng.normal(0, 1e-6, len(depth)))[:, None] * normal
    return np.clip(a, low, high), np.clip(b, low, high)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--worlds", type=int, default=100)
    parser.add_argument("--segments", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=22000)
    args = parser.parse_args()
    total = disagree = in_band = collide = 0
    worst_distance = 0.0
    for index in range(args.worlds):
        rng = np.random.default_rng(args.seed + index)
        world = random_world(rng, index)
        reference = Reference(world)
        band = 1e-9 * world.scale
        a, b = _segments(rng, world, args.segments)
        exact = ~segments_free(world, a, b)
        least = _reference_minimum(reference, a, b, world.margin)
        truth = least < world.margin
        differ = exact != truth
        near_margin = np.abs(least - world.margin) <= band
        total += len(a)
        collide += int(exact.sum())
        in_band += int((differ & near_margin).sum())
        disagree += int((differ & ~near_margin).sum())
        for k in np.flatnonzero(differ & ~near_margin)[:3]:
            print(
                f"world {index} segment {k}: exact {'hit' if exact[k] else 'free'}, "
                f"reference least {least[k]!r}, margin {world.margin!r}"
            )
        points = rng.uniform(world.bounds_min, world.bounds_max, (args.segments, 3))
        gap = np.abs(signed_distances(world, points) - reference.distances(points)).max()
        worst_distance = max(worst_distance, float(gap))
    print(
        f"{total} segments ({collide} colliding) in {args.worlds} worlds, seeds "
        f"{args.seed}..{args.seed + args.worlds - 1}: {disagree} disagreements outside the "
        f"1e-9 x scale band, {in_band} inside it; largest |distance - reference| over "
        f"{args.worlds * args.segments} points: {worst_distance:.3g} m"
    )


if __name__ == "__main__":
    main()

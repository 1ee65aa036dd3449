"""Generated worlds: classes of planning problems drawn from a seed (issue 10).

``generate_world(kind, seed)`` draws one world of a kind and returns it both as world-file text
(YAML, with a leading comment naming the kind and the seed) and as the :class:`World` the loader
builds from that very text, so a benchmark needs no file and a file written from it loads to the
same world. The same (kind, seed) always gives the same world.

Every generated world has its straight start-goal line blocked and is solvable. Both are
checked when it is drawn; an unlucky draw (line clear, no way through, start or goal not free)
is followed by the next draw from the same seeded stream, never dropped, so a seed always
names one world.

Solvability is checked independently of the planners: the bounds are cut into box cells of
sides at most h, and a cell counts as free only when its centre has clearance of at least the
margin plus half the cell's diagonal (at most √3/2·h) — then the whole cell is free, and so is
the segment between the centres of two cells that share a face, an edge or a corner (it runs
through their common boundary). Start and goal join the grid by exact segment tests to nearby
free centres. A path found this way is a real free polyline; the check is conservative (it may
miss a passage narrower than about 2h), so each kind's h is small beside its narrowest gap.

| kind      | scale                     | what                                                     |
|-----------|---------------------------|----------------------------------------------------------|
| paper     | 10 m cube                 | the paper's start, goal, 7 spheres and 2 cylinders near the line |
| clutter   | 10 m cube                 | 25-35 mixed spheres, capped cylinders and boxes           |
| passage   | 10 m cube                 | 1-3 walls 0.4 m thick across x, each with one window off the line |
| city      | 300 m × 300 m × 120 m     | box buildings on a street grid, 2 m safety margin          |
| forest    | 40 m × 40 m × 15 m        | 150-200 vertical cylinders of varied radius and height     |
| overhang  | 20 m × 20 m × 10 m        | full-width ceilings, ground walls and bridges across the way |
| buildings | 300 m × 300 m × 80 m      | prism buildings (rotated; L, U, courtyard) on a street grid, 2 m margin |
| terrain   | 1.8-2.6 km square, ~200 m | a synthetic ground: ridges above the ceiling with passes, valleys, masts |

The terrain kind's ground is ``terrain: {synthetic: ...}`` in the world file itself (see
``uavplan.terrain.SyntheticSurface``): the file alone rebuilds the same grid, and the digest
covers it. Its solvability grid counts a cell free of the ground only when the cell's bottom
keeps the clearance above the highest ground under its footprint.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import yaml
from scipy import ndimage

from uavplan.errors import InputError
from uavplan.fields import Where
from uavplan.geometry import segment_free, segments_free, signed_distance
from uavplan.prisms import Prisms
from uavplan.terrain import Terrain, synthetic_surface
from uavplan.world import Boxes, Cylinders, Spheres, World, world_from_data

# Draws tried before giving up on a seed (none of the kinds needs more than a few).
MAX_ATTEMPTS = 200
# The text is read back as the loader would read a file; libyaml's reader when present (the
# pure-Python one takes longer than drawing and checking a whole forest).
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
# Coordinates are written with this many decimals (millimetres in metre worlds).
_DECIMALS = 3


@dataclass(frozen=True)
class GeneratedWorld:
    """One generated world: ``text`` is the world file (YAML), ``world`` what it loads to."""

    kind: str
    seed: int
    text: str
    world: World
    attempts: int  # draws it took (1 = the first draw was good)

    @property
    def name(self) -> str:
        return self.world.name


@dataclass(frozen=True)
class _Kind:
    summary: str
    draw: Callable[[np.random.Generator], dict[str, Any]]
    cell: float  # h of the solvability grid, metres


def _r(value: float) -> float:
    return round(float(value), _DECIMALS)


def _v(values) -> list[float]:
    return [_r(v) for v in values]


# ----------------------------------------------------------------------------------------------
# The kinds. Each draw returns world data (as from YAML) without name; the loader checks it.


def _cylinder(centre, radius: float, z_min: float, z_max: float) -> dict[str, Any]:
    """A vertical capped cylinder as world data: ``centre`` (2,) in x, y."""
    return {
        "cylinder": {
            "center": _v(centre),
            "radius": _r(radius),
            "z_min": _r(z_min),
            "z_max": _r(z_max),
        }
    }


def _point_on_line(start: np.ndarray, goal: np.ndarray, t: float) -> np.ndarray:
    return start + t * (goal - start)


def _draw_paper(rng: np.random.Generator) -> dict[str, Any]:
    """The paper's setting (section 5.1): 10 m cube, start (0, 0, 2), goal (10, 10, 5), seven
    spheres and two cylinders placed around the start-goal line."""
    start, goal = np.array([0.0, 0.0, 2.0]), np.array([10.0, 10.0, 5.0])
    obstacles = []
    for _ in range(7):
        centre = _point_on_line(start, goal, rng.uniform(0.15, 0.85)) + rng.normal(0, 1.5, 3)
        centre = np.clip(centre, [0.5, 0.5, 0.5], [9.5, 9.5, 9.0])
        obstacles.append({"sphere": {"center": _v(centre), "radius": _r(rng.uniform(0.7, 1.5))}})
    for _ in range(2):
        centre = _point_on_line(start, goal, rng.uniform(0.2, 0.8))[:2] + rng.normal(0, 1.2, 2)
        centre = np.clip(centre, 1.0, 9.0)
        obstacles.append(_cylinder(centre, rng.uniform(0.5, 0.8), 0.0, rng.uniform(5.0, 8.0)))
    return _world_data([0, 0, 0], [10, 10, 10], start, goal, 0.0, obstacles)


def _away_from(points: list[np.ndarray], centre: np.ndarray, reach: float, gap: float) -> bool:
    """Whether an obstacle of ``reach`` around ``centre`` stays ``gap`` clear of every point."""
    return all(np.linalg.norm(centre - p) > reach + gap for p in points)


def _draw_clutter(rng: np.random.Generator) -> dict[str, Any]:
    """Dense mixed spheres, capped cylinders and boxes in a 10 m cube; start and goal on
    opposite corners at drawn heights."""
    start = np.array([0.0, 0.0, _r(rng.uniform(1.0, 4.0))])
    goal = np.array([10.0, 10.0, _r(rng.uniform(4.0, 9.0))])
    obstacles = []
    count = int(rng.integers(25, 36))
    while len(obstacles) < count:
        shape = rng.integers(3)
        centre = rng.uniform(1.0, 9.0, 3)
        if shape == 0:
            radius = rng.uniform(0.4, 1.0)
            reach = radius
            body = {"sphere": {"center": _v(centre), "radius": _r(radius)}}
        elif shape == 1:
            radius, height = rng.uniform(0.3, 0.7), rng.uniform(1.0, 4.0)
            low = max(0.0, centre[2] - height / 2)
            reach = math.hypot(radius, height / 2)
            body = _cylinder(centre[:2], radius, low, min(10.0, centre[2] + height / 2))
        else:
            half = rng.uniform(0.2, 0.9, 3)
            reach = float(np.linalg.norm(half))
            body = {"box": {"min": _v(centre - half), "max": _v(centre + half)}}
        if _away_from([start, goal], centre, reach, 0.5):
            obstacles.append(body)
    return _world_data([0, 0, 0], [10, 10, 10], start, goal, 0.0, obstacles)


def _wall_with_window(
    x: float, thickness: float, window_centre: np.ndarray, size: float, high: float
) -> list[dict[str, Any]]:
    """Four boxes making a wall across the cube (y, z in [0, high]) at ``x`` with one square
    window of side ``size`` centred at (y, z) = ``window_centre``."""
    x0, x1 = x - thickness / 2, x + thickness / 2
    y0, z0 = window_centre - size / 2
    y1, z1 = window_centre + size / 2
    parts = [
        ([x0, 0.0, 0.0], [x1, high, z0]),  # below the window
        ([x0, 0.0, z1], [x1, high, high]),  # above
        ([x0, 0.0, z0], [x1, y0, z1]),  # left of it
        ([x0, y1, z0], [x1, high, z1]),  # right of it
    ]
    return [{"box": {"min": _v(a), "max": _v(b)}} for a, b in parts]


def _draw_passage(rng: np.random.Generator) -> dict[str, Any]:
    """One to three 0.4 m walls across the 10 m cube (normal to x), each with one square window
    of 0.6-1.0 m, at least 2 m off the point where the start-goal line crosses the wall."""
    start = np.array([0.0, *(_r(v) for v in rng.uniform(1.0, 9.0, 2))])
    goal = np.array([10.0, *(_r(v) for v in rng.uniform(1.0, 9.0, 2))])
    walls = int(rng.integers(1, 4))
    obstacles = []
    for index in range(walls):
        x = 10.0 * (index + 1) / (walls + 1) + rng.uniform(-0.3, 0.3)
        crossing = _point_on_line(start, goal, x / 10.0)[1:]
        size = rng.uniform(0.6, 1.0)
        while True:
            window = rng.uniform(1.0, 9.0, 2)
            if np.linalg.norm(window - crossing) >= 2.0:
                break
        obstacles += _wall_with_window(x, 0.4, window, size, 10.0)
    return _world_data([0, 0, 0], [10, 10, 10], start, goal, 0.0, obstacles)


def _street_blocks(
    rng: np.random.Generator, side: float, street: tuple[float, float]
) -> list[tuple[float, float]]:
    """Alternating street (``street`` m wide, drawn) and block (30-50 m) along one axis of
    ``side`` m: the blocks' (low, high) coordinates."""
    blocks, position = [], rng.uniform(*street)
    while True:
        width = rng.uniform(30.0, 50.0)
        if position + width > side - street[0]:
            # The last block runs to the edge street, so no wide empty border is left.
            if side - street[0] - position >= 20.0:
                blocks.append((position, side - street[0]))
            return blocks
        blocks.append((position, position + width))
        position += width + rng.uniform(*street)


def _draw_city(rng: np.random.Generator) -> dict[str, Any]:
    """Box buildings on a street grid, 300 m across and 120 m high, 2 m safety margin.

    Blocks of 30-50 m between streets of 16-24 m; each block holds one or two buildings of
    10-110 m (some can be overflown, most not); start and goal at street level in opposite
    corners."""
    side, high, margin = 300.0, 120.0, 2.0
    obstacles = []
    columns = _street_blocks(rng, side, (16.0, 24.0))
    rows = _street_blocks(rng, side, (16.0, 24.0))
    for x0, x1 in columns:
        for y0, y1 in rows:
            if rng.random() < 0.5:
                parts = [((x0, y0), (x1, y1))]
            else:  # two buildings with a narrow yard between (not a street)
                cut = rng.uniform(x0 + 10.0, x1 - 10.0)
                parts = [((x0, y0), (cut - 1.0, y1)), ((cut + 1.0, y0), (x1, y1))]
            for (a, b), (c, d) in parts:
                height = rng.uniform(10.0, 110.0)
                obstacles.append({"box": {"min": _v([a, b, 0.0]), "max": _v([c, d, height])}})
    start = np.array([5.0, 5.0, _r(rng.uniform(5.0, 15.0))])
    goal = np.array([side - 5.0, side - 5.0, _r(rng.uniform(5.0, 30.0))])
    return _world_data([0, 0, 0], [side, side, high], start, goal, margin, obstacles)


# Footprints in the unit square, by name; a (0-1, 0-1) shell and holes, drawn per building.
def _unit_footprint(rng: np.random.Generator) -> tuple[list[list[float]], list[list[list[float]]]]:
    shape = rng.integers(4)
    if shape == 0:  # a plain block
        return [[0, 0], [1, 0], [1, 1], [0, 1]], []
    if shape == 1:  # L
        a = rng.uniform(0.35, 0.6)
        return [[0, 0], [1, 0], [1, a], [a, a], [a, 1], [0, 1]], []
    if shape == 2:  # U, open to the north
        a, b = rng.uniform(0.25, 0.35), rng.uniform(0.3, 0.5)
        return [[0, 0], [1, 0], [1, 1], [1 - a, 1], [1 - a, b], [a, b], [a, 1], [0, 1]], []
    c = rng.uniform(0.25, 0.35)  # a courtyard: a hole in the block
    return [[0, 0], [1, 0], [1, 1], [0, 1]], [[[c, c], [c, 1 - c], [1 - c, 1 - c], [1 - c, c]]]


def _draw_buildings(rng: np.random.Generator) -> dict[str, Any]:
    """Prism buildings on a street grid, 300 m across and 80 m high, 2 m safety margin.

    Blocks of 30-50 m between streets of 10-16 m (narrower than the blocks); each block holds
    one building: a plain, L, U or courtyard footprint, rotated by up to 30 degrees and fitted
    inside the block with a 2 m set-back; heights 8-70 m, one building in six above the
    ceiling (so not to be overflown). Start and goal at street level in opposite corners."""
    side, high, margin = 300.0, 80.0, 2.0
    obstacles = []
    columns = _street_blocks(rng, side, (10.0, 16.0))
    rows = _street_blocks(rng, side, (10.0, 16.0))
    for x0, x1 in columns:
        for y0, y1 in rows:
            shell, holes = _unit_footprint(rng)
            angle = rng.uniform(-math.pi / 6, math.pi / 6)
            turn = np.array(
                [[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]]
            )
            room = np.array([x1 - x0, y1 - y0]) - 4.0  # the 2 m set-back on every side
            centre = np.array([x0 + x1, y0 + y1]) / 2

            placed = [(np.asarray(ring, float) - 0.5) * room @ turn.T for ring in (shell, *holes)]
            # Shrink the turned footprint until it fits the block's room (about its centre).
            reach = np.abs(placed[0]).max(axis=0) * 2
            fit = min(1.0, *(room / reach))
            rings = [[_v(p) for p in ring * fit + centre] for ring in placed]
            top = high + 10.0 if rng.random() < 1 / 6 else rng.uniform(8.0, 70.0)
            body: dict[str, Any] = {"footprint": rings[0]}
            if len(rings) > 1:
                body["holes"] = rings[1:]
            body.update({"z_min": 0.0, "z_max": _r(top)})
            obstacles.append({"prism": body})
    start = np.array([4.0, 4.0, _r(rng.uniform(5.0, 15.0))])
    goal = np.array([side - 4.0, side - 4.0, _r(rng.uniform(5.0, 30.0))])
    return _world_data([0, 0, 0], [side, side, high], start, goal, margin, obstacles)


def _draw_forest(rng: np.random.Generator) -> dict[str, Any]:
    """150-200 vertical cylinders (trunks) of radius 0.2-0.8 m and height 4-15 m in a
    40 m × 40 m × 15 m box, 0.2 m safety margin; start and goal low on opposite sides."""
    start = np.array([1.0, _r(rng.uniform(5.0, 35.0)), _r(rng.uniform(1.0, 3.0))])
    goal = np.array([39.0, _r(rng.uniform(5.0, 35.0)), _r(rng.uniform(1.0, 3.0))])
    obstacles = []
    count = int(rng.integers(150, 201))
    while len(obstacles) < count:
        centre = rng.uniform(2.0, 38.0, 2)
        radius = rng.uniform(0.2, 0.8)
        if min(np.linalg.norm(centre - p[:2]) for p in (start, goal)) <= radius + 1.0:
            continue
        obstacles.append(_cylinder(centre, radius, 0.0, rng.uniform(4.0, 15.0)))
    # Some trees stand in the start-goal corridor, so that the straight line is blocked.
    for t in rng.uniform(0.2, 0.8, 3):
        centre = _point_on_line(start, goal, t)[:2] + rng.normal(0, 0.3, 2)
        obstacles.append(_cylinder(centre, rng.uniform(0.4, 0.8), 0.0, rng.uniform(8.0, 15.0)))
    return _world_data([0, 0, 0], [40, 40, 15], start, goal, 0.2, obstacles)


def _draw_overhang(rng: np.random.Generator) -> dict[str, Any]:
    """Two to four barriers across a 20 m × 20 m × 10 m box, each spanning its whole width (y),
    so that the way is over or under, never around: a ceiling (dive under), a wall from the
    ground (climb over), or a floating slab or bridge on piers (either), each leaving a gap of
    at least 2 m and each cutting the straight line. 0.2 m safety margin."""
    high = 10.0
    start = np.array([0.0, _r(rng.uniform(4.0, 16.0)), _r(rng.uniform(2.5, 7.5))])
    goal = np.array([20.0, _r(rng.uniform(4.0, 16.0)), _r(rng.uniform(2.5, 7.5))])
    barriers = int(rng.integers(2, 5))
    obstacles = []
    for index in range(barriers):
        centre = 20.0 * (index + 1) / (barriers + 1) + rng.uniform(-1.0, 1.0)
        depth = rng.uniform(0.5, 4.0)
        x0, x1 = centre - depth / 2, centre + depth / 2
        # The line's height over the barrier's depth, which the barrier must cover.
        line = [_point_on_line(start, goal, x / 20.0)[2] for x in (x0, x1)]
        below, above = min(line), max(line)
        kind = rng.integers(3)
        if kind == 0:  # ceiling: dive under
            low, top = rng.uniform(2.0, below - 0.3), high
        elif kind == 1:  # wall from the ground: climb over
            low, top = 0.0, rng.uniform(above + 0.3, high - 2.0)
        else:  # floating slab, some on piers (a bridge)
            low = rng.uniform(max(2.0, below - 2.0), below - 0.3)
            top = rng.uniform(above + 0.3, min(high - 2.0, above + 2.0))
        obstacles.append({"box": {"min": _v([x0, 0.0, low]), "max": _v([x1, 20.0, top])}})
        if kind == 2 and rng.random() < 0.5:
            for y in rng.uniform(1.0, 19.0, 2):
                obstacles.append(_cylinder([centre, y], rng.uniform(0.3, 0.6), 0.0, low))
    return _world_data([0, 0, 0], [20, 20, high], start, goal, 0.2, obstacles)


# The terrain kind's place on the Earth (any place would do: its ground is synthetic); z = 0 is
# this altitude, so the amsl and terrain altitude frames have a datum.
TERRAIN_ORIGIN = {"lat": 46.5, "lon": 8.0, "alt_amsl": 1000.0}


def _draw_terrain(rng: np.random.Generator) -> dict[str, Any]:
    """Ridges, valleys and passes: one or two ridges across the way from start to goal (two
    make a valley between), their crests above the ceiling but at one or two passes each, on
    wavy foothills; a few masts standing in the valleys; start and goal 10-40 m above the
    clearance on either side. A square of 1.8-2.6 km, 25 m cells, clearance 10-30 m."""
    side = float(rng.uniform(1800.0, 2600.0))
    ceiling = float(rng.uniform(180.0, 260.0))
    clearance = float(rng.uniform(10.0, 30.0))
    waves = []
    for _ in range(int(rng.integers(2, 4))):
        waves.append(
            {
                "amplitude": _r(rng.uniform(3.0, 10.0)),
                "wavelength": _r(rng.uniform(300.0, 900.0)),
                "angle_deg": _r(rng.uniform(0.0, 180.0)),
                "phase": _r(rng.uniform(0.0, 2 * math.pi)),
            }
        )
    swell = sum(w["amplitude"] for w in waves)  # the foothills stay within ±swell
    count = int(rng.integers(1, 3))
    places = [0.5] if count == 1 else [1 / 3, 2 / 3]
    ridges = []
    for place in places:
        # The crest stands 40-150 m above the ceiling wherever the foothills dip.
        height = ceiling + swell + float(rng.uniform(40.0, 150.0))
        passes = []
        offsets = rng.uniform(-0.3, 0.3, int(rng.integers(1, 3))) * side
        for offset in offsets:
            # A pass's lowest crest leaves 50-90 m of air under the ceiling above the clearance.
            saddle = ceiling - clearance - swell - float(rng.uniform(50.0, 90.0))
            passes.append(
                {
                    "offset": _r(offset),
                    "depth": _r(1.0 - saddle / height),
                    "width": _r(rng.uniform(0.05, 0.09) * side),
                }
            )
        ridges.append(
            {
                "through": _v([(place + rng.uniform(-0.04, 0.04)) * side, side / 2]),
                "angle_deg": _r(90.0 + rng.uniform(-15.0, 15.0)),
                "height": _r(height),
                "width": _r(rng.uniform(0.05, 0.08) * side),
                "passes": passes,
            }
        )
    start = np.array([0.05 * side, rng.uniform(0.2, 0.8) * side, 0.0])
    goal = np.array([0.95 * side, rng.uniform(0.2, 0.8) * side, 0.0])
    surface = {"cell": 25.0, "ridges": ridges, "waves": waves}
    # Masts in the valleys and passes (where the ground leaves 40 m under the ceiling above
    # the clearance), standing from below the lowest ground to 40-150 m above it.
    ground = synthetic_surface(surface, Where("terrain")).heights
    low = -swell - 10.0
    obstacles = []
    for _ in range(int(rng.integers(2, 6))):
        centre = rng.uniform(0.1, 0.9, 2) * side
        under = float(ground(centre[0], centre[1]))
        if under < ceiling - clearance - 40.0:
            top = under + rng.uniform(40.0, 150.0)
            obstacles.append(_cylinder(centre, rng.uniform(8.0, 20.0), low, top))
    data = _world_data([0, 0, low], [side, side, ceiling], start, goal, 0.0, obstacles)
    agl = [_r(clearance + rng.uniform(10.0, 40.0)) for _ in range(2)]
    return {
        **data,
        "origin": dict(TERRAIN_ORIGIN),
        "terrain": {"synthetic": surface},
        "terrain_clearance": _r(clearance),
        "start_agl": agl[0],
        "goal_agl": agl[1],
    }


def _world_data(low, high, start, goal, margin, obstacles) -> dict[str, Any]:
    return {
        "bounds": {"min": _v(low), "max": _v(high)},
        "start": _v(start),
        "goal": _v(goal),
        "safety_margin": float(margin),
        "obstacles": obstacles,
    }


KINDS: dict[str, _Kind] = {
    "paper": _Kind(
        "the paper's 10 m cube: 7 spheres and 2 cylinders near the line", _draw_paper, 0.2
    ),
    "clutter": _Kind("dense mixed spheres, capped cylinders and boxes, 10 m", _draw_clutter, 0.2),
    "passage": _Kind("walls across a 10 m cube, one small window each", _draw_passage, 0.2),
    "city": _Kind("box buildings on a street grid, 300 m, 2 m margin", _draw_city, 4.0),
    "forest": _Kind("vertical trunks of varied radius and height, 40 m", _draw_forest, 0.4),
    "overhang": _Kind("ceilings, walls and bridges across the way, 20 m", _draw_overhang, 0.4),
    "buildings": _Kind(
        "prism buildings (rotated; L, U, courtyard) on a street grid, 300 m", _draw_buildings, 3.0
    ),
    "terrain": _Kind(
        "ridges above the ceiling, valleys and passes, masts, 1.8-2.6 km", _draw_terrain, 20.0
    ),
}


# ----------------------------------------------------------------------------------------------
# Generation


def check_kind(kind: str) -> _Kind:
    try:
        return KINDS[kind]
    except KeyError:
        raise InputError(f"KIND: unknown world kind {kind!r} (known: {', '.join(KINDS)})") from None


def generate_world(kind: str, seed: int) -> GeneratedWorld:
    """The world of ``kind`` drawn from ``seed`` (>= 0): valid, blocked and solvable."""
    spec = check_kind(kind)
    if seed < 0:
        raise InputError(f"--seed: must be >= 0, got {seed}")
    # One stream per (kind, seed): the kind's name enters the seed, so kinds never share draws.
    rng = np.random.default_rng([seed, zlib.crc32(kind.encode())])
    name = f"{kind}-{seed}"
    for attempt in range(1, MAX_ATTEMPTS + 1):
        data = {"name": name, **spec.draw(rng)}
        text = world_text(kind, seed, spec.summary, data)
        try:
            world = world_from_data(yaml.load(text, Loader=_LOADER), source=name)
        except InputError:
            continue  # start or goal not free: draw again
        if segment_free(world, world.start, world.goal):
            continue
        if not grid_connects(world, spec.cell):
            continue
        return GeneratedWorld(kind, seed, text, world, attempt)
    raise RuntimeError(f"{name}: no valid world in {MAX_ATTEMPTS} draws")  # a generator bug


def world_text(kind: str, seed: int, summary: str, data: dict[str, Any]) -> str:
    """The world file: a comment naming kind and seed, then the fields, one obstacle a line."""
    lines = [
        f"# Generated world: kind {kind}, seed {seed} (uavplan world generate {kind} --seed {seed}).",
        f"# {summary}. Straight start-goal line blocked; solvable (checked on a grid).",
        f"name: {data['name']}",
        f"bounds: {{min: {_flow(data['bounds']['min'])}, max: {_flow(data['bounds']['max'])}}}",
        f"start: {_flow(data['start'])}",
        f"goal: {_flow(data['goal'])}",
        f"safety_margin: {data['safety_margin']!r}",
    ]
    for key in ("origin", "terrain", "terrain_clearance", "start_agl", "goal_agl"):
        if key in data:
            lines.append(f"{key}: {_flow(data[key])}")
    lines.append("obstacles:")
    for item in data["obstacles"]:
        ((shape, body),) = item.items()
        fields = ", ".join(f"{key}: {_flow(value)}" for key, value in body.items())
        lines.append(f"  - {shape}: {{{fields}}}")
    return "\n".join(lines) + "\n"


def _flow(value) -> str:
    if isinstance(value, dict):
        return "{" + ", ".join(f"{key}: {_flow(v)}" for key, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    return repr(float(value))


def grid_connects(world: World, cell: float) -> bool:
    """Whether start and goal are joined through cells of side ``cell`` that are wholly free
    (see the module docstring). Conservative: True means a free polyline exists."""
    counts = np.maximum(np.floor(world.extent / cell).astype(int), 1)
    size = world.extent / counts  # cells tile the bounds exactly; each side <= cell
    axes = [world.bounds_min[i] + (np.arange(counts[i]) + 0.5) * size[i] for i in range(3)]
    need = world.margin + 0.5 * float(np.linalg.norm(size))
    free = np.ones(tuple(counts), dtype=bool)
    # Obstacle by obstacle, only the cells within reach of its bounding box: a cell further
    # away has clearance above ``need`` from it.
    for alone, low, high in _single_obstacles(world):
        first = np.clip(np.ceil((low - need - world.bounds_min) / size - 0.5), 0, counts)
        last = np.clip(np.floor((high + need - world.bounds_min) / size - 0.5) + 1, 0, counts)
        block = tuple(slice(int(a), int(b)) for a, b in zip(first, last))
        if any(s.start >= s.stop for s in block):
            continue
        local = np.stack(np.meshgrid(*(ax[s] for ax, s in zip(axes, block)), indexing="ij"), -1)
        clear = signed_distance(alone, local.reshape(-1, 3)) >= need
        free[block] &= clear.reshape(local.shape[:3])
    if world.terrain is not None:
        free &= _above_ground(world.terrain, axes, size)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3, 3), dtype=bool))
    centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    flat = labels.reshape(-1)
    reach = 2.5 * float(size.max())
    start_labels = _entry_labels(world, world.start, centres, flat, reach)
    goal_labels = _entry_labels(world, world.goal, centres, flat, reach)
    return bool(start_labels & goal_labels)


def _above_ground(terrain: Terrain, axes: list[np.ndarray], size: np.ndarray) -> np.ndarray:
    """(NX, NY, NZ) True for the cells (centres on ``axes``, sides ``size``) whose bottom keeps
    the clearance above the highest ground under their footprint: every point in them does.
    The highest ground over a DEM cell is its highest corner (bilinear), so over a footprint
    it is the highest corner of the DEM cells the footprint meets."""
    h = terrain.heights
    corners = np.maximum(np.maximum(h[:-1, :-1], h[:-1, 1:]), np.maximum(h[1:, :-1], h[1:, 1:]))
    ny, nx = corners.shape

    def cells(centres: np.ndarray, half: float, first: float, step: float, count: int):
        low = np.floor((centres - half - first) / step).astype(np.intp)
        high = np.floor((centres + half - first) / step).astype(np.intp)
        return np.clip(low, 0, count - 1), np.clip(high, 0, count - 1)

    ix0, ix1 = cells(axes[0], size[0] / 2, terrain.x0, terrain.dx, nx)
    iy0, iy1 = cells(axes[1], size[1] / 2, terrain.y0, terrain.dy, ny)
    top = np.full((len(axes[0]), len(axes[1])), -np.inf)
    for a in range(int((ix1 - ix0).max()) + 1):
        for b in range(int((iy1 - iy0).max()) + 1):
            i = np.minimum(ix0 + a, ix1)
            j = np.minimum(iy0 + b, iy1)
            top = np.maximum(top, corners[j[None, :], i[:, None]])
    bottoms = axes[2] - size[2] / 2
    return bottoms[None, None, :] - top[:, :, None] >= terrain.clearance


def _single_obstacles(world: World):
    """Each obstacle as a world of its own, with its bounding box (3,), (3,)."""
    s, c, b = world.spheres, world.cylinders, world.boxes
    empty = World(world.bounds_min, world.bounds_max, world.start, world.goal)
    for centre, radius in zip(s.centers, s.radii):
        alone = replace(empty, spheres=Spheres(centre[None], np.array([radius])))
        yield alone, centre - radius, centre + radius
    for centre, radius, low, high in zip(c.centers, c.radii, c.z_min, c.z_max):
        cylinder = Cylinders(centre[None], np.array([radius]), np.array([low]), np.array([high]))
        alone = replace(empty, cylinders=cylinder)
        yield alone, np.array([*(centre - radius), low]), np.array([*(centre + radius), high])
    for low, high in zip(b.mins, b.maxs):
        yield replace(empty, boxes=Boxes(low[None], high[None])), low, high
    p = world.prisms
    for index in range(len(p)):
        alone = Prisms(
            (p.shells[index],),
            (p.holes[index],),
            p.z_min[index : index + 1],
            p.z_max[index : index + 1],
        )
        yield (
            replace(empty, prisms=alone),
            np.array([*p.xy_low[index], p.z_min[index]]),
            np.array([*p.xy_high[index], p.z_max[index]]),
        )


def _entry_labels(
    world: World, point: np.ndarray, centres: np.ndarray, labels: np.ndarray, reach: float
) -> set[int]:
    """Labels of the free cells near ``point`` that it sees by an exact segment test."""
    near = np.flatnonzero((labels > 0) & (np.linalg.norm(centres - point, axis=1) <= reach))
    if len(near) == 0:
        return set()
    seen = segments_free(world, np.broadcast_to(point, (len(near), 3)), centres[near])
    return {int(v) for v in labels[near[seen]]}

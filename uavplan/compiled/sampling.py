"""The samplers' rejection loop compiled (``uavplan.planning.samplers._rejection``): a region's
batch drawn from the search's own ``np.random.Generator`` (numba draws numpy's bits and advances
the same generator), its candidates tested against the bounds and the obstacles, the first free
one returned with its signed distances, in one kernel call.

The draws are numpy's in numpy's order: a batch as one numpy call draws it (``rng.uniform(lo,
hi, (n, 3))`` is n·3 scalar draws in C order, ``rng.standard_normal((n, 3))`` then
``rng.random((n, 1))`` for a ball, ``rng.random((3, n))`` for a cylinder), all of it before any
test. The frames are applied as ``samplers.rotate`` writes them out (not ``@``, whose BLAS bits
a kernel cannot promise). Prisms and the ground are the compiled engine's own formulas
(``uavplan.compiled.prisms``, ``uavplan.compiled.terrain``), per point.

Also here: the per-point helpers the steering kernel shares (``uavplan.compiled.steering``):
a point's signed distances (``PointField``'s formula kind by kind, whose bits equal the general
one's), CPython's ``math.dist`` and numpy's pairwise sum.
"""

from __future__ import annotations

import math
from collections.abc import Collection

import numpy as np

from uavplan.compiled import jit
from uavplan.compiled._points import kind_distance
from uavplan.compiled.prisms import _capped, _horizontal_distance, _vertical
from uavplan.compiled.terrain import CompiledTerrain, ground_at
from uavplan.geometry import TOLERANCE, geometry_of
from uavplan.planning.samplers import (
    BOX,
    CYLINDER,
    EDGE_BOX,
    EDGE_ELLIPSOID,
    ELLIPSOID,
    semi_lengths,
)

# What the kernel found: a free point (with its distances), only blocked candidates (the last
# one), or no candidate in the bounds at all (the centre of the bounds stands in).
FREE, BLOCKED, EMPTY = 0, 1, 2

# The ground's numbers (``space_of``): its grid's origin and spacing, the height above it a
# free point keeps (``Terrain.points_clear``), its clearance and the divisor of
# ``Terrain.distance_bound``.
X0, Y0, DX, DY, NEED, CLEARANCE, ROOT, GROUND_SIZE = range(8)

_TWO_PI = 2.0 * np.pi
_T27 = 134217729.0  # 2**27 + 1: Veltkamp's splitter


@jit
def point_distances(
    x, y, z, centers, half, counts, start, step, inv_length2, slope, first, count, z_min, z_max,
    out, inflation=-np.inf,
):  # fmt: skip
    """Fill ``out`` (M,) with the signed distances of point (x, y, z) to the spheres, cylinders
    and boxes (``PointField._split_distances`` for one point), then to the prisms (their edge
    arrays: ``compiled.prisms.edge_arrays``), as ``PointField.signed_distances`` orders them.
    Returns whether the point keeps ``inflation`` from every obstacle (``points_free``),
    stopping at the first that it does not (``out`` is complete only when True: the callers
    keep the distances of free points alone); the default never stops."""
    spheres = counts[0]
    first_box = spheres + counts[1]
    analytic = first_box + counts[2]
    for m in range(analytic):
        s0 = x - centers[m, 0]
        s1 = y - centers[m, 1]
        s2 = z - centers[m, 2]
        out[m] = kind_distance(s0 * s0, s1 * s1, s2 * s2, m, spheres, first_box, half)
        if not out[m] >= inflation:  # a nan too: numpy's min propagates it
            return False
    if first is not None:  # None: no prisms (a variant compiled without their code)
        for j in range(first.shape[0]):
            horizontal = _horizontal_distance(
                x, y, j, start, step, inv_length2, slope, first, count
            )
            out[analytic + j] = _capped(horizontal, _vertical(z, z_min[j], z_max[j]))
            if not out[analytic + j] >= inflation:
                return False
    return True


@jit
def height_above(x, y, z, heights, ground):
    """The height of (x, y, z) above the ground (``Terrain.height_above``; ``ground``: the
    ground's numbers, ``space_of``)."""
    return z - ground_at(heights, ground[X0], ground[Y0], ground[DX], ground[DY], x, y)


@jit
def clear_of_ground(x, y, z, heights, ground):
    """``Terrain.points_clear`` for one point: True without terrain (``heights`` None)."""
    if heights is None:
        return True
    return height_above(x, y, z, heights, ground) >= ground[NEED]


@jit
def inside(x, y, z, low, high):
    """``Geometry.contains`` for one point: inside the bounds ``low``..``high``, inclusive."""
    return (
        x >= low[0] and y >= low[1] and z >= low[2] and x <= high[0] and y <= high[1] and z <= high[2]
    )


@jit
def dist(a0, a1, a2, b0, b1, b2):
    """CPython's ``math.dist`` of two 3-D points, bit for bit: its ``vector_norm`` (scaled by
    a power of two, squares split exactly, the sum compensated, one correction step)."""
    x0, x1, x2 = abs(a0 - b0), abs(a1 - b1), abs(a2 - b2)
    if x0 != x0 or x1 != x1 or x2 != x2:
        return np.nan
    largest = max(x0, max(x1, x2))
    if largest == np.inf:
        return largest
    if largest == 0.0:
        return 0.0
    exponent = math.frexp(largest)[1]
    if exponent < -1023:  # subnormal differences: CPython divides by the largest instead
        csum, frac1 = 1.0, 0.0
        for x in (x0 / largest, x1 / largest, x2 / largest):
            x = x * x
            old = csum
            csum += x
            frac1 += (old - csum) + x
        return largest * math.sqrt(csum - 1.0 + frac1)
    scale = math.ldexp(1.0, -exponent)
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    for x in (x0 * scale, x1 * scale, x2 * scale):
        t = x * _T27
        hi = t - (t - x)
        lo = x - hi
        x = hi * hi
        old = csum
        csum += x
        frac1 += (old - csum) + x
        x = 2.0 * hi * lo
        old = csum
        csum += x
        frac2 += (old - csum) + x
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * _T27
    hi = t - (t - h)
    lo = h - hi
    x = -hi * hi
    old = csum
    csum += x
    frac1 += (old - csum) + x
    x = -2.0 * hi * lo
    old = csum
    csum += x
    frac2 += (old - csum) + x
    x = -lo * lo
    old = csum
    csum += x
    frac3 += (old - csum) + x
    x = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + x / (2.0 * h)) / scale


@jit
def _pairwise_block(values, start, count):
    """numpy's pairwise sum of at most 128 values: 8 running sums, then the rest in order."""
    if count < 8:
        total = 0.0
        for i in range(start, start + count):
            total += values[i]
        return total
    r0, r1, r2, r3 = values[start], values[start + 1], values[start + 2], values[start + 3]
    r4, r5, r6, r7 = values[start + 4], values[start + 5], values[start + 6], values[start + 7]
    i = 8
    while i < count - count % 8:
        k = start + i
        r0 += values[k]
        r1 += values[k + 1]
        r2 += values[k + 2]
        r3 += values[k + 3]
        r4 += values[k + 4]
        r5 += values[k + 5]
        r6 += values[k + 6]
        r7 += values[k + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < count:
        total += values[start + i]
        i += 1
    return total


@jit
def _left_half(count):
    """Where numpy's pairwise sum splits ``count`` values: half, less its remainder mod 8."""
    half = count // 2
    return half - half % 8


@jit
def pairwise_sum(values, start, count):
    """numpy's sum of the contiguous values[start:start + count]: blocks of up to 128 summed
    by ``_pairwise_block``, longer runs halved and their halves' sums added (numpy's
    recursion, run on an explicit stack: numba's cache cannot hold a recursive kernel)."""
    if count <= 128:
        return _pairwise_block(values, start, count)
    starts = np.empty(64, np.int64)
    counts = np.empty(64, np.int64)
    stages = np.zeros(64, np.int64)  # 0: not split yet, 1: left half pending, 2: right
    lefts = np.empty(64)
    top = 0
    starts[0], counts[0] = start, count
    total = 0.0
    returned = False
    while True:
        if returned:
            if top < 0:
                return total
            if stages[top] == 1:  # the left half's sum is in: the right half next
                lefts[top] = total
                stages[top] = 2
                half = _left_half(counts[top])
                top += 1
                starts[top], counts[top], stages[top] = starts[top - 1] + half, counts[top - 1] - half, 0
                returned = False
            else:
                total = lefts[top] + total
                top -= 1
            continue
        if counts[top] <= 128:
            total = _pairwise_block(values, starts[top], counts[top])
            top -= 1
            returned = True
        else:
            stages[top] = 1
            top += 1
            starts[top], counts[top], stages[top] = starts[top - 1], _left_half(counts[top - 1]), 0


@jit
def _rotate_into(frame, origin, l0, l1, l2, out, row):
    """out[row] = origin (3,) + the (3, 3) frame applied to (l0, l1, l2) (``samplers.rotate``:
    per coordinate (F_i0·l0 + F_i1·l1) + F_i2·l2)."""
    for i in range(3):
        out[row, i] = origin[i] + ((l0 * frame[i, 0] + l1 * frame[i, 1]) + l2 * frame[i, 2])


@jit
def _ellipsoid(normals, radii, frame, centre, semi0, semi1, low, high, out):
    """``_clip_to_bounds(ellipsoid_points(...))`` from its draws (``normals`` (K, 3),
    ``radii`` (K,) uniform) into out: the rows kept."""
    kept = 0
    for n in range(normals.shape[0]):
        n0, n1, n2 = normals[n, 0], normals[n, 1], normals[n, 2]
        norm = math.sqrt((n0 * n0 + n1 * n1) + n2 * n2)
        radius = radii[n] ** (1.0 / 3.0)
        l0 = n0 / norm * radius * semi0
        l1 = n1 / norm * radius * semi1
        l2 = n2 / norm * radius * semi1
        _rotate_into(frame, centre, l0, l1, l2, out, kept)
        if inside(out[kept, 0], out[kept, 1], out[kept, 2], low, high):
            kept += 1
    return kept


@jit
def _cylinder(draws, frame, root, c_min, radius, low, high, out):
    """``samplers._in_cylinder`` from its (3, K) uniform draws into out: the rows kept."""
    kept = 0
    for n in range(draws.shape[1]):
        spread = radius * math.sqrt(draws[1, n])
        angle = draws[2, n] * _TWO_PI
        l0 = draws[0, n] * c_min
        _rotate_into(frame, root, l0, spread * math.cos(angle), spread * math.sin(angle), out, kept)
        if inside(out[kept, 0], out[kept, 1], out[kept, 2], low, high):
            kept += 1
    return kept


@jit
def _outside_axis_cylinder(frame, root, c_min, radius, out, count):
    """Keep out[:count]'s rows outside the centre cylinder (``~_in_axis_cylinder``), in order;
    returns how many."""
    kept = 0
    local = np.empty(3)
    for n in range(count):
        d0 = out[n, 0] - root[0]
        d1 = out[n, 1] - root[1]
        d2 = out[n, 2] - root[2]
        for k in range(3):
            local[k] = (d0 * frame[0, k] + d1 * frame[1, k]) + d2 * frame[2, k]
        axial = local[0] >= 0 and local[0] <= c_min
        if not (axial and math.hypot(local[1], local[2]) <= radius):
            for j in range(3):
                out[kept, j] = out[n, j]
            kept += 1
    return kept


@jit
def round_kernel(
    kind, drawn_a, drawn_b, frame, centre, root, semi0, semi1, c_min, radius, batch,
    low, high, inflation, centers, half, counts, start, step, inv_length2, slope, first, count,
    z_min, z_max, heights, ground, point, distances,
):  # fmt: skip
    """One round of ``samplers._rejection`` from its draws (``draws``) for a region of ``kind``
    of a pair (its (3, 3) frame, centre, root a, semi-axes and C_min) and the centre cylinder's
    radius. Returns FREE (the first free candidate into ``point`` (3,), its signed distances
    into ``distances`` (M,)), BLOCKED (the last candidate into ``point``) or EMPTY (no
    candidate: the ellipsoid's or cylinder's all outside the bounds)."""
    rows = drawn_a.shape[1] if kind == CYLINDER else drawn_a.shape[0]
    out = np.empty((rows, 3))
    if kind == CYLINDER:
        drawn = _cylinder(drawn_a, frame, root, c_min, radius, low, high, out)
    elif kind == BOX or kind == EDGE_BOX:  # rng.uniform(low, high): low + (high − low)·u
        drawn = rows
        for n in range(rows):
            for j in range(3):
                out[n, j] = low[j] + (high[j] - low[j]) * drawn_a[n, j]
    else:
        drawn = _ellipsoid(drawn_a, drawn_b, frame, centre, semi0, semi1, low, high, out)
    if kind == EDGE_BOX or kind == EDGE_ELLIPSOID:
        drawn = min(_outside_axis_cylinder(frame, root, c_min, radius, out, drawn), batch)
    for n in range(drawn):
        x, y, z = out[n, 0], out[n, 1], out[n, 2]
        if (
            inside(x, y, z, low, high)
            and clear_of_ground(x, y, z, heights, ground)
            and point_distances(
                x, y, z, centers, half, counts, start, step, inv_length2, slope, first, count,
                z_min, z_max, distances, inflation,
            )
        ):  # fmt: skip
            point[0], point[1], point[2] = x, y, z
            return FREE
    if drawn == 0:
        return EMPTY
    for j in range(3):
        point[j] = out[drawn - 1, j]
    return BLOCKED


_NO_DRAWS = np.zeros(0)


def draws(rng: np.random.Generator, kind: int, batch: int):
    """One round's draws of a ``kind`` region, in the order ``samplers._draw`` makes them: the
    bounds' (count, 3) uniforms (``rng.uniform(low, high)`` draws ``rng.random`` and scales it;
    with arrays for ``low`` and ``high`` it costs ten times more), the ellipsoid's normals and
    radii, the cylinder's (3, count) uniforms; the edge regions draw four times the batch."""
    count = batch if kind in (BOX, ELLIPSOID, CYLINDER) else 4 * batch
    if kind == BOX or kind == EDGE_BOX:
        return rng.random((count, 3)), _NO_DRAWS
    if kind == CYLINDER:
        return rng.random((3, count)), _NO_DRAWS
    return rng.standard_normal((count, 3)), rng.random(count)


def space_of(field, geometry) -> tuple:
    """The kernels' arguments for the obstacles and the ground of ``geometry`` (whose compiled
    point field is ``field``): the analytic shapes' centres, half-extents and kinds, the
    prisms' eight edge arrays, the ground's heights and its numbers (``X0`` … ``ROOT``). Without
    prisms their arrays are None, without terrain the ground's: the kernels compile a variant
    without that code (``warm_up``). ``CompiledPointField.kernel_space`` holds them."""
    prisms = field._prisms.arrays if len(field.prisms) else (None,) * 8
    heights = ground = None
    terrain = geometry.terrain
    if terrain is not None:
        arrays = CompiledTerrain.of(terrain).kernel_arrays
        heights = arrays.heights
        ground = np.zeros(GROUND_SIZE)
        ground[X0 : DY + 1] = arrays.frame
        ground[NEED] = terrain.clearance - TOLERANCE * geometry.scale  # Terrain.points_clear
        ground[CLEARANCE] = terrain.clearance
        ground[ROOT] = math.sqrt(1.0 + terrain.steepest**2)  # Terrain.distance_bound
    return (field._centers, field._half, field._counts, *prisms, heights, ground)


def rejection(world, rng: np.random.Generator, region, batch: int, rounds: int):
    """``samplers._rejection`` of ``region`` (a ``samplers.Region``): each round's draws made
    by numpy (passing the generator into a kernel costs more than the draws), the rest in one
    kernel call. Returns (the point (3,), its (M,) distances) when a candidate is free,
    (the last candidate, None) when none is, (None, None) when no round had any."""
    geometry = geometry_of(world)
    kind, pair, radius = region
    field = geometry.point_field
    space = field.kernel_space
    semi0, semi1 = semi_lengths(pair) if kind in (ELLIPSOID, EDGE_ELLIPSOID) else (0.0, 0.0)
    point, distances = np.empty(3), np.empty(field.obstacle_columns)
    delta = geometry.margin - TOLERANCE * geometry.scale  # geometry.inflation
    last = None
    for _ in range(rounds):
        first, second = draws(rng, kind, batch)
        found = round_kernel(
            kind, first, second, pair.frame, pair.centre, pair.root_a, semi0, semi1,
            pair.c_min, radius, batch, geometry.bounds_min, geometry.bounds_max, delta,
            *space, point, distances,
        )  # fmt: skip
        if found == FREE:
            return point, distances
        if found == BLOCKED:
            last = point.copy()
    return last, None


def warm_up_worlds(needs: Collection[str] = ()) -> list:
    """Compiled 10 m worlds of one sphere, one cylinder and one box, for the warm-ups here and
    in ``steering``: one for each variant of the kernels a world of ``needs`` ("prisms",
    "terrain") may call (without prisms or ground always; with them when needed)."""
    from uavplan.geometry import Boxes, Cylinders, Spheres
    from uavplan.prisms import Prisms
    from uavplan.terrain import Terrain
    from uavplan.world import World

    square = Prisms(
        (np.array([[4.0, 6.0], [6.0, 6.0], [6.0, 8.0], [4.0, 8.0]]),), ((),), np.zeros(1),
        np.full(1, 4.0),
    )  # fmt: skip
    ground = Terrain(0.0, 0.0, 5.0, 5.0, np.zeros((3, 3)), clearance=0.2)
    variants = [(False, False)]
    if "prisms" in needs:
        variants.append((True, False))
    if "terrain" in needs:
        variants.append((False, True))
    if "prisms" in needs and "terrain" in needs:
        variants.append((True, True))
    return [
        World(
            np.zeros(3),
            np.full(3, 10.0),
            np.full(3, 0.5),
            np.full(3, 9.5),
            0.5,
            spheres=Spheres(np.full((1, 3), 2.0), np.ones(1)),
            cylinders=Cylinders(np.full((1, 2), 5.0), np.ones(1), np.zeros(1), np.full(1, 3.0)),
            boxes=Boxes(np.full((1, 3), 7.0), np.full((1, 3), 8.0)),
            prisms=square if prisms else Prisms.empty(),
            terrain=ground if terrain else None,
            engine="compiled",
        )
        for prisms, terrain in variants
    ]


def warm_up(needs: Collection[str] = ()) -> None:
    """Compile (or load from the cache) the round kernel for the worlds of ``needs``
    (``warm_up_worlds``), every region kind (one signature serves them all)."""
    from uavplan.planning.pair import SearchPair
    from uavplan.planning.samplers import Region

    for world in warm_up_worlds(needs):
        pair = SearchPair(world, world.start, world.goal, ("a", "b"))
        pair.bound = 1.5 * pair.c_min
        rng = np.random.default_rng(0)
        for kind in (BOX, ELLIPSOID, CYLINDER, EDGE_BOX, EDGE_ELLIPSOID):
            rejection(world, rng, Region(kind, pair, 1.0), 8, 8)

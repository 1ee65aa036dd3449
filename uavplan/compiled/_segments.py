"""Kernels of the segment tests: ``SegmentChecker``'s broad phase, prefilters and exact tests
for spheres, cylinders and boxes (``uavplan.geometry``), segment by segment with an early exit.

Every formula is numpy's, term by term in numpy's order: einsum's 3-term products add as
(x0·y0 + x2·y2) + x1·y1 on contiguous rows, ``sum(-1)`` of 3 as (x0 + x1) + x2, ``4.0 * a * c``
as (4.0·a)·c. The pair tests only numpy can answer bit for bit (the rim tori: LAPACK's
eigenvalues; prisms: their own module) are handed back as pending pairs.
"""

from __future__ import annotations

import math

import numpy as np

from uavplan.compiled import jit

# What a pair test says: free, hit, or "ask numpy" (a rim torus).
FREE, HIT, PENDING = 0, 1, 2

# The columns of the per-obstacle table ``obstacles_free`` reads (built by
# ``CompiledSegmentChecker``): the bounding sphere's centre and squared radius, the exact
# squared radius (spheres), the bounding box; from SHAPE on, the kind's own numbers: a
# cylinder's centre x, y, radius, z_min, z_max and squared reach from the axis (the
# prefilter), a box's mins and maxs, then from PLANES its prefilter boxes, slab by slab six
# numbers (the low corner, then the high one).
CENTER, BOUND2, EXACT2, BOX_LOW, BOX_HIGH, SHAPE = 0, 3, 4, 5, 8, 11
PLANES = SHAPE + 6
MAX_SLABS = 5
OBSTACLE_COLUMNS = PLANES + 6 * MAX_SLABS
# The parameters: delta, the certificate's offset, the grid's cell (0: no grid) and origin.
DELTA, OFFSET, CELL, ORIGIN = 0, 1, 2, 3
# The integers: the counts of spheres, cylinders, boxes and prisms, the grid's dims, the box
# prefilter's slabs, and how many of the grid array's entries are its starts (its items follow).
SPHERES, CYLINDERS, BOXES, DIMS, SLABS, STARTS, INTS = 0, 1, 2, 4, 7, 8, 9


@jit
def _maximum(x, y):
    """np.maximum of two floats (nan propagates)."""
    return x if (x >= y or x != x) else y


@jit
def _minimum(x, y):
    """np.minimum of two floats (nan propagates)."""
    return x if (x <= y or x != x) else y


@jit
def _into_unit(x):
    return _minimum(_maximum(x, 0.0), 1.0)


@jit
def _dot3(x0, x1, x2, y0, y1, y2):
    """np.einsum("pj,pj->p") of one row: (x0·y0 + x2·y2) + x1·y1."""
    return (x0 * y0 + x2 * y2) + x1 * y1


# ----------------------------------------------------------------------------------------------
# Cylinders (geometry._radial_span, _vertical_span, _entered, _pairs_hit_cylinders)


@jit
def _radial_span(ax, ay, dx, dy, cx, cy, radius):
    """(t0, t1, ok): the line is inside the infinite vertical cylinder for t0 < t < t1."""
    qx = ax - cx
    qy = ay - cy
    qa = dx * dx + dy * dy
    qb = 2.0 * (qx * dx + qy * dy)
    qc = qx * qx + qy * qy - radius * radius
    disc = qb * qb - 4.0 * qa * qc
    if qa > 0:
        root = math.sqrt(_maximum(disc, 0.0))
        safe_qa = 2.0 * qa
        return (-qb - root) / safe_qa, (-qb + root) / safe_qa, disc > 0
    return -np.inf, np.inf, qc < 0


@jit
def _vertical_span(az, dz, z_low, z_high):
    """(lo, hi, ok): the line is inside the open slab z_low..z_high for lo < t < hi."""
    if dz != 0:
        s0 = (z_low - az) / dz
        s1 = (z_high - az) / dz
        return _minimum(s0, s1), _maximum(s0, s1), True
    return -np.inf, np.inf, (az > z_low) and (az < z_high)


@jit
def _entered(t0, t1, radial_ok, lo_z, hi_z, vertical_ok):
    lo = _maximum(_maximum(t0, lo_z), 0.0)
    hi = _minimum(_minimum(t1, hi_z), 1.0)
    return radial_ok and vertical_ok and (lo < hi)


@jit
def _xy_gap2(ax, ay, dx, dy, cx, cy):
    """geometry._xy_gap2 of one pair."""
    qx = cx - ax
    qy = cy - ay
    dd = dx * dx + dy * dy
    t = (qx * dx + qy * dy) / dd if dd > 0 else 0.0
    t = _into_unit(t)
    gx = qx - t * dx
    gy = qy - t * dy
    return gx * gx + gy * gy


@jit
def _cylinder_verdict(ax, ay, az, dx, dy, dz, cx, cy, r, z0, z1, delta, rims):
    """geometry._pairs_hit_cylinders of one pair: FREE, HIT, or PENDING with ``rims`` (2,)
    set to which rim tori (low, high) numpy must test."""
    rims[0] = False
    rims[1] = False
    if delta <= 0:
        t0, t1, rok = _radial_span(ax, ay, dx, dy, cx, cy, r + delta)
        lo, hi, vok = _vertical_span(az, dz, z0 - delta, z1 + delta)
        return HIT if _entered(t0, t1, rok, lo, hi, vok) else FREE
    t0, t1, rok = _radial_span(ax, ay, dx, dy, cx, cy, r + delta)
    lo, hi, vok = _vertical_span(az, dz, z0 - delta, z1 + delta)
    if not _entered(t0, t1, rok, lo, hi, vok):  # the holder of every piece
        return FREE
    lo, hi, vok = _vertical_span(az, dz, z0, z1)
    if _entered(t0, t1, rok, lo, hi, vok):  # widened
        return HIT
    s0, s1, sok = _radial_span(ax, ay, dx, dy, cx, cy, r)
    lo, hi, vok = _vertical_span(az, dz, z0 - delta, z1 + delta)
    if _entered(s0, s1, sok, lo, hi, vok):  # stretched
        return HIT
    lo, hi, vok = _vertical_span(az, dz, z0 - delta, z0 + delta)
    rims[0] = _entered(t0, t1, rok, lo, hi, vok)
    lo, hi, vok = _vertical_span(az, dz, z1 - delta, z1 + delta)
    rims[1] = _entered(t0, t1, rok, lo, hi, vok)
    return PENDING if (rims[0] or rims[1]) else FREE


# ----------------------------------------------------------------------------------------------
# Boxes (geometry._box_verdicts, _pairs_hit_boxes)


@jit
def _box_verdict(a, d, row, slabs):
    """geometry._box_verdicts of one pair: FREE, HIT, or PENDING (undecided: the exact test
    decides). ``row``: the box's table row (its ``slabs`` prefilter boxes from PLANES)."""
    first_meets = False
    for s in range(slabs):
        first = -np.inf
        last = np.inf
        base = PLANES + 6 * s
        for axis in range(3):
            step = d[axis] if d[axis] != 0 else 1e-300
            to_low = (row[base + axis] - a[axis]) / step
            to_high = (row[base + 3 + axis] - a[axis]) / step
            if step > 0:
                first = to_low if axis == 0 else _maximum(first, to_low)
                last = to_high if axis == 0 else _minimum(last, to_high)
            else:
                first = to_high if axis == 0 else _maximum(first, to_high)
                last = to_low if axis == 0 else _minimum(last, to_low)
        meets = _maximum(first, 0.0) <= _minimum(last, 1.0)
        if s == 0:
            first_meets = meets
        elif meets:
            return HIT
    return PENDING if first_meets else FREE


@jit
def _box_hit(a, d, row, delta):
    """geometry._pairs_hit_boxes of one pair: the exact squared distance against ``delta``
    (``row``: the box's table row, its mins and maxs from SHAPE)."""
    shrink = _maximum(-delta, 0.0)
    reach = _maximum(delta, 0.0)
    low = np.empty(3)
    high = np.empty(3)
    edges = np.empty(8)
    edges[0] = 0.0
    for j in range(3):
        low[j] = row[SHAPE + j] + shrink
        high[j] = row[SHAPE + 3 + j] - shrink
        if d[j] != 0:
            edges[1 + j] = _into_unit((low[j] - a[j]) / d[j])
            edges[4 + j] = _into_unit((high[j] - a[j]) / d[j])
        else:
            edges[1 + j] = 0.0
            edges[4 + j] = 0.0
    edges[7] = 1.0
    # Insertion sort: np.sort's values (only equal zeros' signs may swap, and no zero's sign
    # reaches the squared gaps below).
    for i in range(1, 8):
        value = edges[i]
        k = i - 1
        while k >= 0 and edges[k] > value:
            edges[k + 1] = edges[k]
            k -= 1
        edges[k + 1] = value
    gap = np.inf
    for i in range(7):
        e0 = edges[i]
        e1 = edges[i + 1]
        mid = 0.5 * (e0 + e1)
        dd = 0.0
        pull = 0.0
        for j in range(3):
            at_mid = a[j] + mid * d[j]
            below = at_mid < low[j]
            above = at_mid > high[j]
            bound = low[j] if below else high[j]
            active = below or above
            term_dd = d[j] * d[j] if active else 0.0
            term_pull = d[j] * (bound - a[j]) if active else 0.0
            # sum(-1) of three: (x0 + x1) + x2
            dd = term_dd if j == 0 else dd + term_dd
            pull = term_pull if j == 0 else pull + term_pull
        t = pull / dd if dd > 0 else mid
        t = _minimum(_maximum(t, e0), e1)
        piece = 0.0
        for j in range(3):
            at_t = a[j] + t * d[j]
            excess = _maximum(_maximum(low[j] - at_t, at_t - high[j]), 0.0)
            square = excess * excess
            piece = square if j == 0 else piece + square
        gap = _minimum(gap, piece) if i > 0 else piece
    return (gap <= 0.0) or (gap < reach * reach)


# ----------------------------------------------------------------------------------------------
# The whole test


@jit
def _grow_tori(array, count):
    """``array`` (count, 5) with room for as many rows again (element by element: a slice
    assignment takes numba seconds to compile)."""
    bigger = np.empty((2 * count, 5))
    for i in range(count):
        for j in range(5):
            bigger[i, j] = array[i, j]
    return bigger


@jit
def _grow_pairs(array, count):
    """``array`` (count, 2) int64 with room for as many rows again."""
    bigger = np.empty((2 * count, 2), dtype=np.int64)
    for i in range(count):
        bigger[i, 0] = array[i, 0]
        bigger[i, 1] = array[i, 1]
    return bigger


@jit
def obstacles_free(a, b, distances_a, distances_b, table, params, ints, grid):
    """``SegmentChecker.obstacles_free`` for (K, 3) ``a``, ``b``, less the pairs only numpy
    can judge. Returns ``(free, tori, prisms)``: (K,) bool; the rim tori to test, (T, 5) rows
    (segment, centre x, y, z, major radius); and the prism pairs, (Q, 2) int64 rows (segment,
    prism); both listed only for segments no pair has hit.

    ``distances_a``, ``distances_b``: (K or 1, M) end distances, or (1, 0) when unknown. The
    world: ``table`` (M, OBSTACLE_COLUMNS), ``params``, ``ints`` (see the names above) and
    ``grid``, ``ObstacleGrid``'s starts then its items, used when the cell is positive;
    otherwise every obstacle is a candidate (the same answers, see ``SegmentChecker.free``).
    """
    count = a.shape[0]
    obstacles = table.shape[0]
    spheres = ints[SPHERES]
    first_box = spheres + ints[CYLINDERS]
    first_prism = first_box + ints[BOXES]
    delta = params[DELTA]
    certificate_offset = params[OFFSET]
    grid_cell = params[CELL]
    slabs = ints[SLABS]
    items = ints[STARTS]  # where the grid's items begin
    use_distances = distances_a.shape[1] > 0
    free = np.ones(count, dtype=np.bool_)
    tori = np.empty((8, 5))
    n_tori = 0
    pairs = np.empty((8, 2), dtype=np.int64)
    n_pairs = 0
    rims = np.zeros(2, dtype=np.bool_)
    d = np.empty(3)
    lo = np.empty(3)
    hi = np.empty(3)
    use_grid = grid_cell > 0
    # The last segment (+1) that met obstacle m, so that the grid's repeats are tested once.
    seen = np.zeros(obstacles if use_grid else 0, dtype=np.int64)
    row_a = distances_a.shape[0] > 1
    row_b = distances_b.shape[0] > 1
    for k in range(count):
        for j in range(3):
            d[j] = b[k, j] - a[k, j]
        for j in range(3):
            end = a[k, j] + d[j]  # numpy's b = a + d
            lo[j] = _minimum(a[k, j], end)
            hi[j] = _maximum(a[k, j], end)
        ak = a[k]
        dd = _dot3(d[0], d[1], d[2], d[0], d[1], d[2])
        reach = math.sqrt(dd) + certificate_offset
        first_torus = n_tori
        first_pair = n_pairs
        hit = False
        if use_grid:
            samples = np.int64(math.sqrt(dd) / grid_cell) + 2
            visits = samples
        else:
            samples = 0
            visits = 1
        for visit in range(visits):
            if use_grid:
                t = visit / (samples - 1)
                cell = np.int64(0)
                for j in range(3):
                    index = np.int64(
                        math.floor((ak[j] + t * d[j] - params[ORIGIN + j]) / grid_cell)
                    )
                    index = min(max(index, 0), ints[DIMS + j] - 1)
                    cell = cell * ints[DIMS + j] + index if j else index
                start = items + grid[cell]
                stop = items + grid[cell + 1]
            else:
                start = 0
                stop = obstacles
            for item in range(start, stop):
                m = grid[item] if use_grid else item
                if use_grid:
                    if seen[m] == k + 1:
                        continue
                    seen[m] = k + 1
                if use_distances:
                    total = distances_a[k if row_a else 0, m] + distances_b[k if row_b else 0, m]
                    if not total < reach:
                        continue
                row = table[m]
                # The broad phase: bounding sphere and bounding box (_pairs_center_gap2).
                o0 = row[CENTER] - ak[0]
                o1 = row[CENTER + 1] - ak[1]
                o2 = row[CENTER + 2] - ak[2]
                t = _dot3(o0, o1, o2, d[0], d[1], d[2])
                t = _into_unit(t / dd if dd > 0 else 0.0)
                g0 = o0 - t * d[0]
                g1 = o1 - t * d[1]
                g2 = o2 - t * d[2]
                gap = _dot3(g0, g1, g2, g0, g1, g2)
                if not gap < row[BOUND2]:
                    continue
                if not (
                    lo[0] <= row[BOX_HIGH]
                    and lo[1] <= row[BOX_HIGH + 1]
                    and lo[2] <= row[BOX_HIGH + 2]
                    and hi[0] >= row[BOX_LOW]
                    and hi[1] >= row[BOX_LOW + 1]
                    and hi[2] >= row[BOX_LOW + 2]
                ):
                    continue
                if m < spheres:
                    hit = gap < row[EXACT2]
                elif m < first_box:
                    cx, cy, r = row[SHAPE], row[SHAPE + 1], row[SHAPE + 2]
                    z0, z1 = row[SHAPE + 3], row[SHAPE + 4]
                    if _xy_gap2(ak[0], ak[1], d[0], d[1], cx, cy) >= row[SHAPE + 5]:
                        continue
                    verdict = _cylinder_verdict(
                        ak[0], ak[1], ak[2], d[0], d[1], d[2], cx, cy, r, z0, z1, delta, rims
                    )
                    hit = verdict == HIT
                    if verdict == PENDING:
                        for rim in range(2):
                            if rims[rim]:
                                if n_tori == tori.shape[0]:
                                    tori = _grow_tori(tori, n_tori)
                                tori[n_tori, 0] = k
                                tori[n_tori, 1] = cx
                                tori[n_tori, 2] = cy
                                tori[n_tori, 3] = z0 if rim == 0 else z1
                                tori[n_tori, 4] = r
                                n_tori += 1
                elif m < first_prism:
                    verdict = _box_verdict(ak, d, row, slabs)
                    if verdict == PENDING:
                        hit = _box_hit(ak, d, row, delta)
                    else:
                        hit = verdict == HIT
                else:
                    if n_pairs == pairs.shape[0]:
                        pairs = _grow_pairs(pairs, n_pairs)
                    pairs[n_pairs, 0] = k
                    pairs[n_pairs, 1] = m - first_prism
                    n_pairs += 1
                if hit:
                    break
            if hit:
                break
        if hit:
            free[k] = False
            # A hit settles the segment: its pending pairs need no test.
            n_tori = first_torus
            n_pairs = first_pair
    return free, tori[:n_tori], pairs[:n_pairs]

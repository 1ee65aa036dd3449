"""The growth step's proposal compiled, from X_rand to a verdict in one kernel call: the APF
guidance (``planning.guidance.APFGuidance.guide``, eq. 10-20), the nearest node, the step
(``planning.steps.FixedStep`` or ``FuzzyStep`` with ``FuzzyStepTable.mu_scalar``), X_new's
signed distances and the free-point tests of ``Search._propose``, each in numpy's (or
CPython's) order of operations.

What the numpy code computes in Python floats is computed here in the same order: ``math.dist``
is CPython's (``sampling.dist``), ``x ** t`` is the C library's ``pow`` (as CPython's float
power), numpy's sums are pairwise (``sampling.pairwise_sum``) or row after row (``sum(axis=0)``),
``@`` of two 3-vectors adds in order. Prisms and the ground are the compiled engine's own
kernels (``compiled.prisms``, ``compiled.terrain``). ``Proposer.of`` says None (numpy's path)
for what the kernel does not cover: other guidance and steps.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import NamedTuple

import numpy as np

from uavplan.compiled import jit, trees
from uavplan.compiled._points import normals as obstacle_normals
from uavplan.compiled._segments import _maximum, _minimum
from uavplan.compiled.prisms import normals_kernel as prism_normals
from uavplan.compiled.sampling import (
    CLEARANCE,
    DX,
    DY,
    ROOT,
    X0,
    Y0,
    dist,
    height_above,
    inside,
    pairwise_sum,
    point_distances,
)
from uavplan.compiled.terrain import normal_kernel
from uavplan.geometry import geometry_of, inflation

# The guidance's numbers (``guide`` of ``Proposer``): none or APF, then APF's parameters.
NO_GUIDANCE, APF = 0, 1
G_KIND, K_ATT, K_REP, ETA, INFLUENCE, EXPONENT, UNIT, MAX_SHIFT, GUIDE_SIZE = range(9)
# The step's numbers: fixed or fuzzy, its lengths and sensing radius, then the fuzzy table's
# scalars (``FuzzyStepTable._scalar``: the axes' ends, inverse spacings, last cells, columns).
FIXED, FUZZY = 0, 1
S_KIND, LENGTH, MIN_LENGTH, SENSING, D0, D1, INV_HD, LAST_I, R0, R1, INV_HR, LAST_J, COLS = range(
    13
)
STEP_SIZE = 13
# The world's numbers: the margin, the inflation (the margin less the tolerance), the squared
# length below which a step is no step (``Search.tiny``²).
MARGIN, INFLATION, TINY2, WORLD_SIZE = range(4)


@jit
def _rows_into(out, first_row, rows):
    """out[first_row:first_row + len(rows)] = rows, (K, 3) (a loop: a slice assignment costs
    seconds of compile)."""
    for i in range(rows.shape[0]):
        for j in range(3):
            out[first_row + i, j] = rows[i, j]


@jit
def _ground_gap(point, heights, ground):
    """``geometry.ground_gap`` of one point: ``Terrain.distance_bound``."""
    above = height_above(point[0], point[1], point[2], heights, ground)
    return (above - ground[CLEARANCE]) / ground[ROOT]


@jit
def _apf_guide(
    point, distances, target, guide, world, low, high, mixing, centers, half, counts, start,
    step, inv_length2, slope, first, count, z_min, z_max, heights, ground, out,
):  # fmt: skip
    """``APFGuidance.guide``: X_guided (3,) into ``out`` for X_rand ``point`` (3,) with its (M,)
    signed ``distances``; the ground, if any, repels as one more surface (the last ρ)."""
    unit = guide[UNIT]
    count_m = distances.shape[0]
    rho = np.empty(count_m + 1)
    for m in range(count_m):
        rho[m] = (distances[m] - world[MARGIN]) / unit
    surfaces = count_m
    if heights is not None:  # the ground: the last ρ
        rho[count_m] = _ground_gap(point, heights, ground) / unit
        surfaces += 1
    distance = dist(target[0], target[1], target[2], point[0], point[1], point[2])
    unit_g = np.zeros(3)
    if distance > 0:
        for j in range(3):
            unit_g[j] = (target[j] - point[j]) / distance
    rho_g = distance / unit
    force = np.empty(3)
    for j in range(3):
        force[j] = guide[K_ATT] * rho_g * unit_g[j]  # eq. 14
    rho0 = guide[INFLUENCE] / unit
    analytic = counts[0] + counts[1] + counts[2]
    k = shapes = prisms = 0
    for m in range(surfaces):
        if rho[m] <= rho0:
            k += 1
            shapes += m < analytic
            prisms += analytic <= m < count_m
    if k:
        # n̂ of each near surface, in the order of ρ: the shapes', the prisms', the ground's.
        near_shapes = np.empty(shapes, np.int64)
        near_prisms = np.empty(prisms, np.int64)
        shapes = prisms = 0
        for m in range(count_m):
            if rho[m] <= rho0:
                if m < analytic:
                    near_shapes[shapes] = m
                    shapes += 1
                else:
                    near_prisms[prisms] = m - analytic
                    prisms += 1
        normal = np.empty((k, 3))
        if shapes:
            _rows_into(normal, 0, obstacle_normals(point, near_shapes, centers, mixing, half))
        if first is not None:
            if prisms:
                rows = prism_normals(
                    start, step, inv_length2, slope, first, count, z_min, z_max, point,
                    near_prisms,
                )  # fmt: skip
                _rows_into(normal, shapes, rows)
        if heights is not None:
            if shapes + prisms < k:  # the ground is near
                up = normal_kernel(heights, ground[X0], ground[Y0], ground[DX], ground[DY], point)
                for j in range(3):
                    normal[k - 1, j] = up[j]
        t = guide[EXPONENT]
        power_t = math.pow(rho_g, t)  # CPython's float ** int: the C library's pow
        power_t1 = math.pow(rho_g, t - 1.0)
        rep1 = np.zeros(3)
        rep2 = np.empty(k)
        i = 0
        for m in range(surfaces):
            if rho[m] > rho0:
                continue
            r = _maximum(rho[m], 1e-3 * rho0)
            excess = 1.0 / r - 1.0 / rho0
            scale = guide[K_REP] * excess * power_t / (r * r)  # eq. 19
            for j in range(3):
                rep1[j] += scale * normal[i, j]
            rep2[i] = 0.5 * t * guide[K_REP] * (excess * excess) * power_t1  # eq. 20
            i += 1
        total = pairwise_sum(rep2, 0, k)
        for j in range(3):
            force[j] = (force[j] + rep1[j]) + total * unit_g[j]
    shift = np.empty(3)
    for j in range(3):
        shift[j] = guide[ETA] * force[j] * unit
    length = math.sqrt((shift[0] * shift[0] + shift[1] * shift[1]) + shift[2] * shift[2])
    if length > guide[MAX_SHIFT]:
        factor = guide[MAX_SHIFT] / length
        for j in range(3):
            shift[j] *= factor
    for j in range(3):
        out[j] = _minimum(_maximum(point[j] + shift[j], low[j]), high[j])


@jit
def _py_max(a, b):
    """Python's ``max(a, b)``: b only when it is larger."""
    return b if b > a else a


@jit
def _py_min(a, b):
    """Python's ``min(a, b)``: b only when it is smaller."""
    return b if b < a else a


@jit
def _mu(step, table, density, distance):
    """``FuzzyStepTable.mu_scalar``: the bilinear table at (ObsDensity, PointDist)."""
    d0, d1, r0, r1 = step[D0], step[D1], step[R0], step[R1]
    d = d0 if density < d0 else (d1 if density > d1 else density)
    r = r0 if distance < r0 else (r1 if distance > r1 else distance)
    fd = (d - d0) * step[INV_HD]
    fr = (r - r0) * step[INV_HR]
    i = min(int(fd), int(step[LAST_I]))
    j = min(int(fr), int(step[LAST_J]))
    td = fd - i
    tr = fr - j
    cols = int(step[COLS])
    k = i * cols + j
    v00, v01 = table[k], table[k + 1]
    v10, v11 = table[k + cols], table[k + cols + 1]
    return (v00 * (1 - tr) + v01 * tr) * (1 - td) + (v10 * (1 - tr) + v11 * tr) * td


@jit
def _step_length(
    step, table, world, nearest, nearest_distances, guided, target, c_min, heights, ground
):
    """The step's length from X_nearest toward X_guided (``FixedStep``: its length;
    ``FuzzyStep``: μ·span clamped, μ from ``coefficient``; the ground, if any, counts as one
    more obstacle)."""
    if step[S_KIND] == FIXED:
        return step[LENGTH]
    count = nearest_distances.shape[0]
    weights = np.empty(count + 1)
    radius = step[SENSING]
    for m in range(count):
        gap = _maximum(nearest_distances[m] - world[MARGIN], 0.0)
        weights[m] = _minimum(_maximum(1.0 - gap / radius, 0.0), 1.0)
    if heights is not None:
        gap = _py_max(_ground_gap(nearest, heights, ground), 0.0)
        weights[count] = _minimum(_maximum(1.0 - gap / radius, 0.0), 1.0)
        count += 1
    weight = pairwise_sum(weights, 0, count)
    density = 5.0 * _py_min(_py_max(weight / 5.0, 0.0), 1.0)  # normalise_density
    to_target = dist(nearest[0], nearest[1], nearest[2], target[0], target[1], target[2])
    distance = 10.0 * _py_min(_py_max(to_target / c_min, 0.0), 1.0)  # normalise_distance
    mu = _mu(step, table, density, distance)
    span = dist(guided[0], guided[1], guided[2], nearest[0], nearest[1], nearest[2])
    return _py_min(_py_max(mu * span, step[MIN_LENGTH]), step[LENGTH])


@jit
def propose_kernel(
    point, distances, known, guided, target, positions, size, order, nearest, tree_distances,
    c_min, guide, step, table, world, low, high, mixing, centers, half, counts, start, edge, inv2,
    slope, first, count, z_min, z_max, heights, ground, x_new, new_distances,
):  # fmt: skip
    """``Search._propose`` from X_rand (``point`` (3,); ``distances`` (M,) its signed distances
    when ``known``): X_guided (``guided``: APF applies), X_nearest (``nearest``, or when -1 the
    node of ``positions[:size]`` nearest to X_guided, its squares added in ``trees.ORDERS[
    order]``), X_new into ``x_new`` (3,) and its distances into ``new_distances`` (M,). Returns
    the nearest node's index if X_new is a free step away, else −1 − that index."""
    toward = np.empty(3)
    if guided and guide[G_KIND] == APF:
        if not known:
            point_distances(
                point[0], point[1], point[2], centers, half, counts, start, edge, inv2, slope,
                first, count, z_min, z_max, distances,
            )  # fmt: skip
        _apf_guide(
            point, distances, target, guide, world, low, high, mixing, centers, half, counts,
            start, edge, inv2, slope, first, count, z_min, z_max, heights, ground, toward,
        )  # fmt: skip
    else:
        for j in range(3):
            toward[j] = point[j]
    if nearest < 0:
        nearest = trees.nearest_kernel(positions, size, toward, order)
    origin = positions[nearest]
    length = _step_length(
        step, table, world, origin, tree_distances[nearest], toward, target, c_min, heights, ground
    )
    span = dist(origin[0], origin[1], origin[2], toward[0], toward[1], toward[2])
    if span <= length:  # steps._toward
        for j in range(3):
            x_new[j] = toward[j]
    else:
        for j in range(3):
            x_new[j] = origin[j] + (toward[j] - origin[j]) * (length / span)
    d0, d1, d2 = x_new[0] - origin[0], x_new[1] - origin[1], x_new[2] - origin[2]
    if (
        (d0 * d0 + d1 * d1) + d2 * d2 <= world[TINY2]
        or not inside(x_new[0], x_new[1], x_new[2], low, high)
        or not point_distances(
            x_new[0], x_new[1], x_new[2], centers, half, counts, start, edge, inv2, slope,
            first, count, z_min, z_max, new_distances, world[INFLATION],
        )  # the distances of a rejected X_new are not needed: the first too close one ends it
    ):  # fmt: skip
        return -1 - nearest
    return nearest


class Proposer(NamedTuple):
    """A search's proposal kernel with its world's and strategy's numbers, made once."""

    guide: np.ndarray  # (GUIDE_SIZE,)
    step: np.ndarray  # (STEP_SIZE,)
    table: np.ndarray  # the fuzzy table's (Gd·Gr,) values (empty for a fixed step)
    world: np.ndarray  # (WORLD_SIZE,)
    low: np.ndarray
    high: np.ndarray
    mixing: np.ndarray  # the point field's (M', 3, 3), for the shapes' normals
    space: tuple  # the world's obstacles and ground (``sampling.space_of``)
    columns: int  # M, the obstacles' count (shapes and prisms)

    @staticmethod
    def of(world, strategy, tiny: float) -> Proposer | None:
        """The proposer for ``strategy``'s guidance and step in ``world`` (``tiny``: the
        shortest step, ``Search.tiny``); None where the kernel does not cover them."""
        from uavplan.planning.guidance import APFGuidance, NoGuidance
        from uavplan.planning.steps import FixedStep, FuzzyStep

        guidance, step = strategy.guidance, strategy.step
        if trees.SQUARES_ORDER < 0:
            return None
        guide = np.zeros(GUIDE_SIZE)
        if type(guidance) is APFGuidance:
            guide[:] = (
                APF, guidance.k_att, guidance.k_rep, guidance.eta, guidance.influence,
                guidance.exponent, guidance.unit, guidance.max_shift,
            )  # fmt: skip
        elif type(guidance) is not NoGuidance:
            return None
        numbers = np.zeros(STEP_SIZE)
        table = np.zeros(0)
        if type(step) is FixedStep:
            numbers[S_KIND], numbers[LENGTH] = FIXED, step.length
        elif type(step) is FuzzyStep:
            d0, d1, inv_hd, last_i, r0, r1, inv_hr, last_j, cols, flat = step.table._scalar
            numbers[:] = (
                FUZZY, step.max_length, step.min_length, step.sensing_radius, d0, d1, inv_hd,
                last_i, r0, r1, inv_hr, last_j, cols,
            )  # fmt: skip
            table = np.array(flat, dtype=np.float64)
        else:
            return None
        geometry = geometry_of(world)
        field = geometry.point_field
        numbers_of_world = np.array([geometry.margin, inflation(world), tiny**2])
        low = np.ascontiguousarray(geometry.bounds_min, dtype=np.float64)
        high = np.ascontiguousarray(geometry.bounds_max, dtype=np.float64)
        return Proposer(
            guide, numbers, table, numbers_of_world, low, high, field._mixing,
            field.kernel_space, field.obstacle_columns,
        )  # fmt: skip

    def propose(
        self, tree, point, distances, guided: bool, is_target: bool, target, nearest, c_min
    ):
        """``Search._steer`` in one kernel call: (the nearest node, X_new (3,) or None when it
        is not a free step away, its (M,) signed distances) for the tree's X_rand ``point``
        with its ``distances`` (or None), ``guided`` or not, toward ``target``, from
        ``nearest`` (None: the node nearest to X_guided). A step toward the target from a
        node known to be blocked is computed all the same (the caller drops it)."""
        count = self.columns
        known = distances is not None
        x_new, new_distances = np.empty(3), np.empty(count)
        found = propose_kernel(
            point, distances if known else np.empty(count), known, guided, target,
            tree.positions, tree.size, trees.SQUARES_ORDER, -1 if nearest is None else nearest,
            tree.distances, c_min, self.guide, self.step, self.table, self.world, self.low,
            self.high, self.mixing, *self.space, x_new, new_distances,
        )  # fmt: skip
        if found < 0:
            return -1 - found, None, None
        return found, x_new, new_distances


def warm_up(needs: Collection[str] = ()) -> None:
    """Compile (or load from the cache) the proposal kernel for the worlds of ``needs``
    (``sampling.warm_up_worlds``; one signature serves every guidance and step)."""
    from uavplan.compiled.sampling import warm_up_worlds
    from uavplan.planning.fuzzy_table import load_fuzzy_step_table
    from uavplan.planning.guidance import APFGuidance
    from uavplan.planning.pair import SearchPair
    from uavplan.planning.samplers import UniformSampler
    from uavplan.planning.search import Strategy
    from uavplan.planning.steps import FuzzyStep

    strategy = Strategy(
        trees=2,
        sampler=UniformSampler(),
        guidance=APFGuidance(),
        step=FuzzyStep(load_fuzzy_step_table(), 0.2, 1.5, 1.5),
        rewire_radius=2.0,
    )
    point = np.array([3.8, 5.0, 1.0])  # near every surface: the repulsion's terms too
    for world in warm_up_worlds(needs):
        pair = SearchPair(world, world.start, world.goal, ("a", "b"))
        proposer = Proposer.of(world, strategy, 1e-8)
        proposer.propose(pair.trees[0], point, None, True, False, pair.root_b, None, pair.c_min)

"""The growth step's proposal compiled, from X_rand to a verdict in one kernel call: the APF
guidance (``planning.guidance.APFGuidance.guide``, eq. 10-20), the nearest node, the step
(``planning.steps.FixedStep`` or ``FuzzyStep`` with ``FuzzyStepTable.mu_scalar``), X_new's
signed distances and the free-point tests of ``Search._propose``, each in numpy's (or
CPython's) order of operations.

What the numpy code computes in Python floats is computed here in the same order: ``math.dist``
is CPython's (``sampling.dist``), ``x ** t`` is the C library's ``pow`` (as CPython's float
power), numpy's sums are pairwise (``sampling.pairwise_sum``) or row after row (``sum(axis=0)``),
``@`` of two 3-vectors adds in order. ``Proposer.of`` says None (numpy's path) for what the
kernel does not cover: other guidance or steps, worlds with prisms or terrain.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from uavplan.compiled import jit, trees
from uavplan.compiled._points import normals as obstacle_normals
from uavplan.compiled._segments import _maximum, _minimum
from uavplan.compiled.sampling import dist, inside, keeps_margin, pairwise_sum, point_distances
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
def _apf_guide(point, distances, target, guide, world, low, high, centers, mixing, half, out):
    """``APFGuidance.guide``: X_guided (3,) into ``out`` for X_rand ``point`` (3,) with its (M,)
    signed ``distances``."""
    unit = guide[UNIT]
    count = distances.shape[0]
    rho = np.empty(count)
    for m in range(count):
        rho[m] = (distances[m] - world[MARGIN]) / unit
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
    k = 0
    for m in range(count):
        k += rho[m] <= rho0
    if k:
        near = np.empty(k, np.int64)
        k = 0
        for m in range(count):
            if rho[m] <= rho0:
                near[k] = m
                k += 1
        normal = obstacle_normals(point, near, centers, mixing, half)
        t = guide[EXPONENT]
        power_t = math.pow(rho_g, t)  # CPython's float ** int: the C library's pow
        power_t1 = math.pow(rho_g, t - 1.0)
        rep1 = np.zeros(3)
        rep2 = np.empty(k)
        for i in range(k):
            r = _maximum(rho[near[i]], 1e-3 * rho0)
            excess = 1.0 / r - 1.0 / rho0
            scale = guide[K_REP] * excess * power_t / (r * r)  # eq. 19
            for j in range(3):
                rep1[j] += scale * normal[i, j]
            rep2[i] = 0.5 * t * guide[K_REP] * (excess * excess) * power_t1  # eq. 20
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
def _step_length(step, table, world, nearest, nearest_distances, guided, target, c_min):
    """The step's length from X_nearest toward X_guided (``FixedStep``: its length;
    ``FuzzyStep``: μ·span clamped, μ from ``coefficient``)."""
    if step[S_KIND] == FIXED:
        return step[LENGTH]
    count = nearest_distances.shape[0]
    weights = np.empty(count)
    radius = step[SENSING]
    for m in range(count):
        gap = _maximum(nearest_distances[m] - world[MARGIN], 0.0)
        weights[m] = _minimum(_maximum(1.0 - gap / radius, 0.0), 1.0)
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
    c_min, guide, step, table, world, low, high, centers, mixing, half, counts, x_new, new_distances,
):  # fmt: skip
    """``Search._propose`` from X_rand (``point`` (3,); ``distances`` (M,) its signed distances
    when ``known``): X_guided (``guided``: APF applies), X_nearest (``nearest``, or when -1 the
    node of ``positions[:size]`` nearest to X_guided, its squares added in ``trees.ORDERS[
    order]``), X_new into ``x_new`` (3,) and its distances into ``new_distances`` (M,). Returns
    the nearest node's index if X_new is a free step away, else −1 − that index."""
    toward = np.empty(3)
    if guided and guide[G_KIND] == APF:
        if not known:
            point_distances(point[0], point[1], point[2], centers, half, counts, distances)
        _apf_guide(point, distances, target, guide, world, low, high, centers, mixing, half, toward)
    else:
        for j in range(3):
            toward[j] = point[j]
    if nearest < 0:
        nearest = trees.nearest_kernel(positions, size, toward, order)
    origin = positions[nearest]
    length = _step_length(
        step, table, world, origin, tree_distances[nearest], toward, target, c_min
    )
    span = dist(origin[0], origin[1], origin[2], toward[0], toward[1], toward[2])
    if span <= length:  # steps._toward
        for j in range(3):
            x_new[j] = toward[j]
    else:
        for j in range(3):
            x_new[j] = origin[j] + (toward[j] - origin[j]) * (length / span)
    point_distances(x_new[0], x_new[1], x_new[2], centers, half, counts, new_distances)
    d0, d1, d2 = x_new[0] - origin[0], x_new[1] - origin[1], x_new[2] - origin[2]
    if (
        (d0 * d0 + d1 * d1) + d2 * d2 <= world[TINY2]
        or not inside(x_new[0], x_new[1], x_new[2], low, high)
        or not keeps_margin(new_distances, world[INFLATION])
    ):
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
    centers: np.ndarray
    mixing: np.ndarray
    half: np.ndarray
    counts: np.ndarray

    @staticmethod
    def of(world, strategy, tiny: float) -> Proposer | None:
        """The proposer for ``strategy``'s guidance and step in ``world`` (``tiny``: the
        shortest step, ``Search.tiny``); None where the kernel does not cover them."""
        from uavplan.compiled.sampling import supports
        from uavplan.planning.guidance import APFGuidance, NoGuidance
        from uavplan.planning.steps import FixedStep, FuzzyStep

        guidance, step = strategy.guidance, strategy.step
        if not supports(world) or trees.SQUARES_ORDER < 0:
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
            guide, numbers, table, numbers_of_world, low, high,
            field._centers, field._mixing, field._half, field._counts,
        )  # fmt: skip

    def propose(
        self, tree, point, distances, guided: bool, is_target: bool, target, nearest, c_min
    ):
        """``Search._steer`` in one kernel call: (the nearest node, X_new (3,) or None when it
        is not a free step away, its (M,) signed distances) for the tree's X_rand ``point``
        with its ``distances`` (or None), ``guided`` or not, toward ``target``, from
        ``nearest`` (None: the node nearest to X_guided). A step toward the target from a
        node known to be blocked is computed all the same (the caller drops it)."""
        count = len(self.half)
        known = distances is not None
        x_new, new_distances = np.empty(3), np.empty(count)
        found = propose_kernel(
            point, distances if known else np.empty(count), known, guided, target,
            tree.positions, tree.size, trees.SQUARES_ORDER, -1 if nearest is None else nearest,
            tree.distances, c_min, self.guide, self.step, self.table, self.world, self.low,
            self.high, self.centers, self.mixing, self.half, self.counts, x_new, new_distances,
        )  # fmt: skip
        if found < 0:
            return -1 - found, None, None
        return found, x_new, new_distances


def warm_up() -> None:
    """Compile (or load from the cache) the proposal kernel (one signature serves every
    guidance and step), on ``sampling``'s warm-up world."""
    from uavplan.compiled.sampling import warm_up_world
    from uavplan.planning.fuzzy_table import load_fuzzy_step_table
    from uavplan.planning.guidance import APFGuidance
    from uavplan.planning.pair import SearchPair
    from uavplan.planning.samplers import UniformSampler
    from uavplan.planning.search import Strategy
    from uavplan.planning.steps import FuzzyStep

    world = warm_up_world()
    pair = SearchPair(world, world.start, world.goal, ("a", "b"))
    strategy = Strategy(
        trees=2,
        sampler=UniformSampler(),
        guidance=APFGuidance(),
        step=FuzzyStep(load_fuzzy_step_table(), 0.2, 1.5, 1.5),
        rewire_radius=2.0,
    )
    proposer = Proposer.of(world, strategy, 1e-8)
    point = np.array([2.0, 2.0, 3.5])  # near the sphere: the repulsion's terms too
    proposer.propose(pair.trees[0], point, None, True, False, pair.root_b, None, pair.c_min)

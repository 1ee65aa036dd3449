"""The growth step's insert, compiled: the near set, the segment tests, choose-parent, the
tree's writes and the rewiring of ``Search._insert`` and ``Search._rewire`` in one kernel call,
with the same values bit for bit and the same ``MotionValidator`` counts.

The kernel composes the compiled world's kernels into the whole ``SegmentChecker.free`` (the
obstacles of ``_segments``, the prisms' pairs of ``prisms``, the ground of ``terrain``) and the
turn and pitch rows of ``kinematics``. Where an answer is only numpy's — a rim torus pair, or an
angle within the kinematic kernels' band of its limit — it says so: before anything is written
(``ASK``: the caller runs numpy's insert instead), or, for an onward turn in the rewiring loop,
at the node it reached (``RESUME``: the caller finishes the loop with numpy's code).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uavplan.compiled import (
    CODES,
    CUBE,
    FLOAT,
    INDICES,
    INT,
    ROWS,
    VALUES,
    as_rows,
    as_values,
    jit,
    trees,
)
from uavplan.compiled import prisms as compiled_prisms
from uavplan.compiled import terrain as compiled_terrain
from uavplan.compiled._segments import obstacles_free
from uavplan.compiled.kinematics import _UNDECIDED, pitch_code, turn_code
from uavplan.compiled.prisms import pairs_hit_kernel
from uavplan.compiled.terrain import segments_clear_kernel
from uavplan.kinematics import _BAND_DEG
from uavplan.terrain import TOLERANCE

# What the insert kernel returns: the new node (≥ 0), or one of these.
NO_PARENT, ASK, RESUME = -1, -2, -3

# ``settings`` (VALUES): the search's tiny length, the limits as the kinematic kernels take
# them, whether every pitch passes, the einsum order of ``trees``.
TINY, CLIMB, DESCENT, YAW, BAND, ANY_PITCH, ORDER, SETTINGS = 0, 1, 2, 3, 4, 5, 6, 7
# ``ground`` (VALUES): whether there is terrain, its highest node, frame and clearance need.
HAS_GROUND, HIGHEST, FRAME, NEED, GROUND = 0, 1, 2, 6, 7
# ``out`` (INDICES): the counts' increments (MotionCounts' first six fields), then the new
# node, the rewires made, where a RESUME stopped and how many rewiring candidates there are.
SEGMENT_CALLS, SEGMENTS, EDGE_CALLS, EDGES, TURN_CALLS, TURNS = 0, 1, 2, 3, 4, 5
NEW, REWIRES, STOPPED, CANDIDATES, OUT = 6, 7, 8, 9, 10


@jit
def segments_free(a, b, distances_a, distances_b, world, free):
    """Fill ``free`` (K,) with ``SegmentChecker.free`` of segments a[k]→b[k] ((K, 3) each;
    ``distances_a`` (K, M), ``distances_b`` (1, M)) in the world's arrays ``world`` (see
    ``World``); return True, with ``free`` undefined, where a rim torus pair needs numpy."""
    table, params, ints, grid = world[0], world[1], world[2], world[3]
    count = a.shape[0]
    for k in range(count):
        free[k] = True
    if table.shape[0] > 0:
        hits, tori, pairs = obstacles_free(a, b, distances_a, distances_b, table, params, ints, grid)
        if tori.shape[0] > 0:
            return True
        for k in range(count):
            free[k] = hits[k]
        kept = 0
        for q in range(pairs.shape[0]):
            kept += free[pairs[q, 0]]
        if kept:
            starts = np.empty((kept, 3))
            steps = np.empty((kept, 3))
            which = np.empty(kept, dtype=np.int64)
            rows = np.empty(kept, dtype=np.int64)
            n = 0
            for q in range(pairs.shape[0]):
                k = pairs[q, 0]
                if free[k]:
                    for j in range(3):
                        starts[n, j] = a[k, j]
                        steps[n, j] = b[k, j] - a[k, j]
                    which[n] = pairs[q, 1]
                    rows[n] = k
                    n += 1
            hit = pairs_hit_kernel(
                world[4], world[5], world[6], world[7], world[8], world[9], world[10], world[11],
                starts, steps, which, params[0],
            )  # fmt: skip
            for q in range(kept):
                if hit[q]:
                    free[rows[q]] = False
    ground = world[13]
    if ground[HAS_GROUND] > 0:
        kept = 0
        for k in range(count):
            kept += free[k]
        if kept:
            low = np.empty((kept, 3))
            high = np.empty((kept, 3))
            rows = np.empty(kept, dtype=np.int64)
            n = 0
            for k in range(count):
                if free[k]:
                    for j in range(3):
                        low[n, j] = a[k, j]
                        high[n, j] = b[k, j]
                    rows[n] = k
                    n += 1
            clear = segments_clear_kernel(
                world[12], world[14], ground[HIGHEST], ground[FRAME], ground[FRAME + 1],
                ground[FRAME + 2], ground[FRAME + 3], ground[NEED], low, high,
            )  # fmt: skip
            for n in range(kept):
                free[rows[n]] = clear[n]
    return False


@jit
def _edge_code(positions, start, x, side, settings):
    """The pitch code of the edge positions[start]→x ((3,)) of a tree on ``side`` (flown
    x→positions[start] in tree b)."""
    if settings[ANY_PITCH] > 0:
        return 1
    s = positions[start]
    if side == 0:
        return pitch_code(
            s[0], s[1], s[2], x[0], x[1], x[2], settings[CLIMB], settings[DESCENT], settings[BAND]
        )
    return pitch_code(
        x[0], x[1], x[2], s[0], s[1], s[2], settings[CLIMB], settings[DESCENT], settings[BAND]
    )


@jit
def _and(code, other):
    """Two codes and-ed: 0 if either is 0, else undecided if either is, else 1."""
    if code == 0 or other == 0:
        return 0
    return _UNDECIDED if (code == _UNDECIDED or other == _UNDECIDED) else 1


@jit
def _hang(first_child, last_child, next_sibling, node, parent):
    """``Tree._hang``: append ``node`` to ``parent``'s list (children, or partner entries)."""
    next_sibling[node] = -1
    last = last_child[parent]
    if last < 0:
        first_child[parent] = node
    else:
        next_sibling[last] = node
    last_child[parent] = node


@jit
def _unhang(first_child, last_child, next_sibling, node, parent):
    """``Tree._unhang``."""
    previous = -1
    child = first_child[parent]
    while child != node:
        previous = child
        child = next_sibling[child]
    following = next_sibling[node]
    if previous < 0:
        first_child[parent] = following
    else:
        next_sibling[previous] = following
    if following < 0:
        last_child[parent] = previous


@jit
def _rewire(tree, node, new_parent, new_cost, stack):
    """``Tree.rewire`` (but its count of rewires): ``node`` below ``new_parent`` at
    ``new_cost``, its subtree's costs and branch following (``stack``: scratch of the
    tree's capacity)."""
    parent, branch, cost, first_child, last_child, next_sibling = (
        tree[2], tree[3], tree[4], tree[5], tree[6], tree[7]
    )
    _unhang(first_child, last_child, next_sibling, node, parent[node])
    _hang(first_child, last_child, next_sibling, node, new_parent)
    parent[node] = new_parent
    change = new_cost - cost[node]
    root_branch = node if new_parent == 0 else branch[new_parent]
    stack[0] = node
    top = 1
    while top:
        top -= 1
        current = stack[top]
        cost[current] += change
        branch[current] = root_branch
        child = first_child[current]
        while child >= 0:
            stack[top] = child
            top += 1
            child = next_sibling[child]


@jit
def _turns_along(entry, following, rows, x_new, here, yaw, band):
    """The turn code at ``here`` from ``x_new`` onward to each row of ``rows`` on the linked
    list from ``entry`` over ``following`` (a node's children or its partners), and how many."""
    code = 1
    count = 0
    while entry >= 0:
        p = rows[entry]
        code = _and(code, turn_code(x_new[0], x_new[1], here[0], here[1], p[0], p[1], yaw, band))
        count += 1
        entry = following[entry]
    return code, count


@jit
def _onward_code(tree, node, x_new, settings, out):
    """The turns at ``node`` from ``x_new`` on to its children and partners (``Tree.onward``):
    1 if all are within the yaw limit, 0 if one is not, undecided else; counts the call in
    ``out`` unless undecided (numpy's loop then judges, and counts, it)."""
    positions, first_child, next_sibling = tree[0], tree[5], tree[7]
    partner_first, partner_next, partner_rows = tree[8], tree[9], tree[1]
    here = positions[node]
    yaw, band = settings[YAW], settings[BAND]
    code, count = _turns_along(first_child[node], next_sibling, positions, x_new, here, yaw, band)
    partner_code, partners = _turns_along(
        partner_first[node], partner_next, partner_rows, x_new, here, yaw, band
    )
    code, count = _and(code, partner_code), count + partners
    if count and code != _UNDECIDED:
        out[TURN_CALLS] += 1
        out[TURNS] += count
    return code


@jit(inline="always")
def _insert(tree, size, x_new, new_distances, nearest, radius2, also, also_distances, side,
            settings, world, also_free, out, scratch, rewire_costs):  # fmt: skip
    positions, distances, parent, branch, cost = tree[0], tree[10], tree[2], tree[3], tree[4]
    first_child, last_child, next_sibling = tree[5], tree[6], tree[7]
    order = np.int64(settings[ORDER])
    tiny = settings[TINY]
    # The near set (``Tree.squared_distances`` within the radius, the nearest node appended).
    near = scratch[0]
    squared = np.empty(size + 1)
    n = 0
    has_nearest = False
    for k in range(size):
        s = trees._squared(positions, k, x_new, order)
        if s <= radius2:
            near[n] = k
            squared[n] = s
            n += 1
            has_nearest = has_nearest or k == nearest
    if not has_nearest:
        near[n] = nearest
        squared[n] = trees._squared(positions, nearest, x_new, order)
        n += 1
    extra = also.shape[0]
    count = n + extra
    columns = distances.shape[1]
    a = np.empty((count, 3))
    b = np.empty((count, 3))
    ends = np.empty((count, columns))
    for i in range(count):
        for j in range(3):
            a[i, j] = positions[near[i], j] if i < n else also[i - n, j]
            b[i, j] = x_new[j]
        for j in range(columns):
            ends[i, j] = distances[near[i], j] if i < n else also_distances[i - n, j]
    free = np.empty(count, dtype=np.uint8)
    if segments_free(a, b, ends, new_distances.reshape((1, columns)), world, free):
        return ASK
    # Choose-parent: the free, flyable edge near→X_new of least cost through it.
    valid = np.empty(n, dtype=np.bool_)
    distance = np.empty(n)
    best = -1
    least = np.inf
    yaw, band = settings[YAW], settings[BAND]
    for i in range(n):
        distance[i] = np.sqrt(squared[i])
        valid[i] = False
        if not free[i]:
            continue
        node = near[i]
        code = _edge_code(positions, node, x_new, side, settings)
        up = parent[node]
        if up >= 0 and code != 0:
            p, h = positions[up], positions[node]
            code = _and(code, turn_code(p[0], p[1], h[0], h[1], x_new[0], x_new[1], yaw, band))
        if code == _UNDECIDED:
            return ASK
        valid[i] = code == 1
        if valid[i]:
            through = cost[node] + distance[i]
            if best < 0 or through < least:
                best, least = i, through
    out[SEGMENT_CALLS] += 1
    out[SEGMENTS] += count
    out[EDGE_CALLS] += 1
    out[EDGES] += n
    for i in range(extra):
        also_free[i] = free[n + i]
    if best < 0:
        return NO_PARENT
    # The rewiring's candidates and their edges new→node (flown from X_new's parent), judged
    # before anything is written, so that an undecided one can still leave it all to numpy.
    candidates = scratch[1]
    ok = scratch[2]
    chosen = near[best]
    m = 0
    for i in range(n):
        if i != best and free[i] and least + distance[i] < cost[near[i]] - tiny:
            node = near[i]
            candidates[m] = node
            rewire_costs[m] = least + distance[i]
            p, h = positions[chosen], positions[node]
            code = _edge_code(positions, node, x_new, 1 - side, settings)
            code = _and(code, turn_code(p[0], p[1], x_new[0], x_new[1], h[0], h[1], yaw, band))
            if code == _UNDECIDED:
                return ASK
            ok[m] = code
            m += 1
    # ``Tree.add``.
    new = size
    for j in range(3):
        positions[new, j] = x_new[j]
    for j in range(columns):
        distances[new, j] = new_distances[j]
    parent[new] = chosen
    branch[new] = new if chosen == 0 else branch[chosen]
    cost[new] = least
    _hang(first_child, last_child, next_sibling, new, chosen)
    out[NEW] = new
    out[CANDIDATES] = m
    if m == 0:
        return new
    out[EDGE_CALLS] += 1
    out[EDGES] += m
    stack = scratch[3]
    for index in range(m):
        if not ok[index]:
            continue
        node = candidates[index]
        if rewire_costs[index] >= cost[node] - tiny:
            continue
        code = _onward_code(tree, node, x_new, settings, out)
        if code == _UNDECIDED:
            out[STOPPED] = index
            return RESUME
        if code == 0:
            continue
        _rewire(tree, node, new, rewire_costs[index], stack)
        out[REWIRES] += 1
    return new


@jit(ROWS, ROWS, INDICES, INDICES, VALUES, INDICES, INDICES, INDICES, INDICES, INDICES, ROWS,
     INT, VALUES, VALUES, INT, FLOAT, ROWS, ROWS, INT, VALUES,
     ROWS, VALUES, INDICES, INDICES, ROWS, ROWS, VALUES, VALUES, INDICES, INDICES, VALUES, VALUES,
     CUBE, VALUES, ROWS,
     CODES, INDICES, INDICES, VALUES)  # fmt: skip
def insert_kernel(
    positions, distances, parent, branch, cost, first_child, last_child, next_sibling,
    partner_first, partner_next, partner_rows,
    size, x_new, new_distances, nearest, radius2, also, also_distances, side, settings,
    table, params, ints, grid, p_start, p_step, p_inv, p_slope, p_first, p_count, p_low, p_high,
    cells, ground, blocks,
    also_free, out, scratch, rewire_costs,
):  # fmt: skip
    """``Search._insert`` of X_new (``x_new`` (3,), ``new_distances`` (M,)) into the tree of
    ``positions`` ... ``partner_rows`` (``Tree``'s arrays, room for one more node) of ``size``
    nodes: returns the new node (written, its ``size`` not counted), ``NO_PARENT``, ``ASK`` (nothing
    written) or ``RESUME``. ``also_free`` (L,) gets whether each segment X_new→also[l] is
    free, ``out`` (OUT,) the counts and the rest (see its names), ``scratch`` (4 × capacity)
    and ``rewire_costs`` (capacity,) the rewiring's candidates (``scratch[1]``), flags
    (``scratch[2]``) and costs. The world: ``World``'s arrays."""
    tree = (positions, partner_rows, parent, branch, cost, first_child, last_child,
            next_sibling, partner_first, partner_next, distances)  # fmt: skip
    world = (table, params, ints, grid, p_start, p_step, p_inv, p_slope, p_first, p_count,
             p_low, p_high, cells, ground, blocks)  # fmt: skip
    for j in range(OUT):
        out[j] = 0
    out[STOPPED] = -1
    scratch2 = scratch.reshape((4, scratch.shape[0] // 4))
    return _insert(tree, size, x_new, new_distances, nearest, radius2, also, also_distances,
                   side, settings, world, also_free, out, scratch2, rewire_costs)  # fmt: skip


class World(NamedTuple):
    """A compiled segment checker's world as the growth kernels take it: the obstacles'
    ``table``, ``params``, ``ints`` and ``grid`` (``_segments.obstacles_free``), the prisms'
    eight edge arrays, the ground's ``cells``, ``ground`` (GROUND,) and ``blocks``."""

    table: np.ndarray
    params: np.ndarray
    ints: np.ndarray
    grid: np.ndarray
    prisms: tuple[np.ndarray, ...]
    cells: np.ndarray
    ground: np.ndarray
    blocks: np.ndarray

    @staticmethod
    def of(checker) -> World:
        """The arrays of ``checker``, a ``CompiledSegmentChecker``."""
        ground = np.zeros(GROUND)
        cells, blocks = np.zeros((1, 1, 4)), np.zeros((1, 1))
        if checker.terrain is not None:
            arrays = compiled_terrain.CompiledTerrain.of(checker.terrain).kernel_arrays
            cells, blocks = arrays.cells, arrays.blocks
            ground[HAS_GROUND] = 1.0
            ground[HIGHEST] = arrays.highest
            ground[FRAME : FRAME + 4] = arrays.frame
            ground[NEED] = checker.terrain.clearance - TOLERANCE * checker.scale
        table, params, ints, grid = checker._world
        prisms = compiled_prisms.CompiledPrisms.of(checker._prisms).arrays
        return World(table, params, ints, grid, prisms, cells, ground, blocks)

    def arguments(self) -> tuple:
        return (self.table, self.params, self.ints, self.grid, *self.prisms, self.cells,
                self.ground, self.blocks)  # fmt: skip


class Inserted(NamedTuple):
    """What the compiled insert did: the new node (None: no valid parent), whether each link
    end's segment is free (L,), and the rewiring loop left to numpy's code (None: done), as
    (nodes (R,), costs (R,), ok (R,), the index to go on from)."""

    new: int | None
    also_free: np.ndarray
    resume: tuple[np.ndarray, np.ndarray, np.ndarray, int] | None


class CompiledGrowth:
    """The growth step's compiled parts for one search: its world's arrays, its limits, and
    the validator's counts to add the kernels' increments to. ``asked`` and ``resumed`` count
    the inserts left to numpy's code (a rim torus, an angle at its limit's band)."""

    def __init__(self, checker, motion, tiny: float):
        self.world = World.of(checker).arguments()
        limits = motion.limits
        settings = np.zeros(SETTINGS)
        settings[TINY] = tiny
        # The limits as ``kinematics.turn_within`` and ``pitch_within`` take them.
        settings[CLIMB] = limits.max_climb_deg + 1e-9
        settings[DESCENT] = limits.max_descent_deg + 1e-9
        settings[YAW] = limits.max_yaw_deg + 1e-9
        settings[BAND] = _BAND_DEG
        settings[ANY_PITCH] = float(motion.any_pitch)
        settings[ORDER] = trees.SQUARES_ORDER
        self.settings = settings
        self.counts = motion.counts
        self.out = np.zeros(OUT, dtype=np.int64)
        self.scratch = np.empty(0, dtype=np.int64)
        self.costs = np.empty(0)
        self.asked = 0
        self.resumed = 0

    @staticmethod
    def of(motion, tiny: float) -> CompiledGrowth | None:
        """The compiled growth of a search whose validator is ``motion``, or None where its
        parts are not all compiled (numpy's code then runs)."""
        from uavplan.compiled import kinematics
        from uavplan.compiled.geometry import CompiledSegmentChecker

        compiled = (
            type(motion.checker) is CompiledSegmentChecker
            and motion.kernels.turn_within is kinematics.turn_within
            and motion.kernels.pitch_within is kinematics.pitch_within
            and trees.SQUARES_ORDER >= 0
        )
        return CompiledGrowth(motion.checker, motion, tiny) if compiled else None

    def _room(self, capacity: int) -> None:
        if len(self.costs) < capacity:
            self.scratch = np.empty(4 * capacity, dtype=np.int64)
            self.costs = np.empty(capacity)

    def _count(self) -> None:
        out, counts = self.out, self.counts
        counts.segment_calls += int(out[SEGMENT_CALLS])
        counts.segments += int(out[SEGMENTS])
        counts.edge_calls += int(out[EDGE_CALLS])
        counts.edges += int(out[EDGES])
        counts.turn_calls += int(out[TURN_CALLS])
        counts.turns += int(out[TURNS])

    def insert(
        self,
        tree,
        side: int,
        x_new: np.ndarray,
        distances: np.ndarray,
        nearest: int,
        radius2: float,
        also: np.ndarray,
        also_distances: np.ndarray,
    ) -> Inserted | None:
        """``Search._insert`` of X_new (3,) with its (M,) ``distances`` into ``tree`` (a
        ``Tree``), stepped from ``nearest``, with the near set's squared radius ``radius2``
        and the link ends ``also`` (L, 3) (their distances (L, M)); None when numpy's insert
        must run instead (nothing was written or counted)."""
        tree.make_room()
        capacity = len(tree.cost)
        self._room(capacity)
        also_free = np.empty(len(also), dtype=np.uint8)
        out, scratch = self.out, self.scratch
        code = insert_kernel(
            tree.positions, tree.distances, tree.parent, tree.branch, tree.cost,
            tree.first_child, tree.last_child, tree.next_sibling, tree.partner_first,
            tree.partner_next, tree.partner_rows, tree.size, as_values(x_new),
            as_values(distances), nearest, radius2, as_rows(also), as_rows(also_distances),
            side, self.settings, *self.world, also_free, out, scratch, self.costs,
        )  # fmt: skip
        if code == ASK:
            self.asked += 1
            return None
        self._count()
        also_free = also_free.view(bool)
        if code == NO_PARENT:
            return Inserted(None, also_free, None)
        tree.size += 1
        tree.rewires += int(out[REWIRES])
        resume = None
        if code == RESUME:
            self.resumed += 1
            count = int(out[CANDIDATES])
            width = len(scratch) // 4
            nodes = scratch[width : width + count].copy()
            ok = scratch[2 * width : 2 * width + count] == 1
            resume = (nodes, self.costs[:count].copy(), ok, int(out[STOPPED]))
        return Inserted(int(out[NEW]), also_free, resume)

    def link(self, pair, side: int, node: int, candidates, connect2: float) -> Linked:
        """``Search._link`` of ``node`` of tree ``side`` of ``pair`` (a ``SearchPair``) but its
        ``refresh_best``; ``candidates``: None, or (ends (L,), lengths (L,), free (L,))."""
        tree_a, tree_b = pair.trees
        tree, other = pair.trees[side], pair.trees[1 - side]
        if candidates is None:
            ends, lengths, free, given = _NO_ENDS, _NO_LENGTHS, _NO_FLAGS, 0
            first = other.size
        else:
            ends, lengths, free = candidates
            ends = np.ascontiguousarray(ends, dtype=np.int64)
            lengths, free = as_values(lengths), np.ascontiguousarray(free).view(np.uint8)
            given, first = 1, len(ends)
        # Room for every link this call may make: to the other tree, then back into this one.
        most = first + tree.size
        pair._reserve(most)
        tree_a.reserve_partners(most)
        tree_b.reserve_partners(most)
        state = np.array(
            [pair.link_count, tree_a.partner_count, tree_b.partner_count, -1], dtype=np.int64
        )
        out = self.out
        code = link_kernel(
            tree_a.positions, tree_a.distances, tree_a.parent, tree_a.cost, tree_a.partner_first,
            tree_a.partner_last, tree_a.partner_next, tree_a.partner_rows, tree_a.size,
            tree_b.positions, tree_b.distances, tree_b.parent, tree_b.cost, tree_b.partner_first,
            tree_b.partner_last, tree_b.partner_next, tree_b.partner_rows, tree_b.size,
            pair._link_a, pair._link_b, pair._link_length, side, node, ends, lengths, free, given,
            connect2, self.settings, *self.world, state, out,
        )  # fmt: skip
        if code == ASK:
            self.asked += 1
            return Linked(True, None)
        self._count()
        pair.link_count = int(state[LINKS])
        tree_a.partner_count = int(state[PARTNERS])
        tree_b.partner_count = int(state[PARTNERS + 1])
        if code == SECOND:
            self.resumed += 1
            return Linked(False, int(state[REACHED]))
        return Linked(False, None)


# What the link kernel returns: done, ASK (nothing written: numpy's ``_link`` runs), or
# SECOND (the links from X_new are made; those back from the node reached are numpy's).
DONE, SECOND = 0, -4
# ``state`` (INDICES): the pair's link count, tree a's and tree b's partner counts, the node
# reached by the links from X_new (-1: none).
LINKS, PARTNERS, REACHED, STATE = 0, 1, 3, 4


@jit
def _append_partner(tree, slot, state, node, x):
    """``Tree.add_partners`` of one ``x`` (3,) to ``node`` of ``tree`` (partners counted in
    ``state[slot]``)."""
    partner_first, partner_last, partner_next, partner_rows = tree[4], tree[5], tree[6], tree[7]
    entry = state[slot]
    for j in range(3):
        partner_rows[entry, j] = x[j]
    _hang(partner_first, partner_last, partner_next, entry, node)  # the same linked list
    state[slot] += 1


@jit(inline="always")
def _links_from(tree, slot, other, other_size, other_slot, node, ends, lengths, free, given,
                side, connect2, settings, world, own, far, link_length, state, out):  # fmt: skip
    """``Search._links_from`` of ``node`` of ``tree`` (side ``side``) to ``other``: the links
    made (``own``, ``far``, ``link_length``, the partners, ``state``), the other tree's end of
    the cheapest one returned (-1: none), or ``ASK`` with nothing written. ``given``: ``ends``
    (L,), ``lengths`` (L,) and ``free`` (L,) are the candidates already tested."""
    positions, distances, parent = tree[0], tree[1], tree[2]
    o_positions, o_distances, o_parent, o_cost = other[0], other[1], other[2], other[3]
    x = positions[node]
    n = ends.shape[0]
    if not given:
        order = np.int64(settings[ORDER])
        ends = np.empty(other_size, dtype=np.int64)
        lengths = np.empty(other_size)
        n = 0
        for k in range(other_size):
            s = trees._squared(o_positions, k, x, order)
            if s <= connect2:
                ends[n] = k
                lengths[n] = np.sqrt(s)
                n += 1
        if n == 0:
            return -1
        columns = distances.shape[1]
        a = np.empty((n, 3))
        b = np.empty((n, 3))
        ends_distances = np.empty((n, columns))
        for i in range(n):
            for j in range(3):
                a[i, j] = o_positions[ends[i], j]
                b[i, j] = x[j]
            for j in range(columns):
                ends_distances[i, j] = o_distances[ends[i], j]
        free = np.empty(n, dtype=np.uint8)
        if segments_free(a, b, ends_distances, distances[node].reshape((1, columns)), world, free):
            return ASK
        out[SEGMENT_CALLS] += 1
        out[SEGMENTS] += n
    if n == 0:
        return -1
    tested = 0
    for i in range(n):
        tested += free[i]
    if tested == 0:
        return -1
    # The edges node→end, flown from the node's parent and on to the end's.
    ok = np.zeros(n, dtype=np.bool_)
    up = parent[node]
    yaw, band = settings[YAW], settings[BAND]
    climb, descent = settings[CLIMB], settings[DESCENT]
    for i in range(n):
        if not free[i]:
            continue
        end = ends[i]
        e = o_positions[end]
        code = 1
        if settings[ANY_PITCH] == 0:
            if side == 0:
                code = pitch_code(x[0], x[1], x[2], e[0], e[1], e[2], climb, descent, band)
            else:
                code = pitch_code(e[0], e[1], e[2], x[0], x[1], x[2], climb, descent, band)
        if up >= 0 and code != 0:
            p = positions[up]
            code = _and(code, turn_code(p[0], p[1], x[0], x[1], e[0], e[1], yaw, band))
        onward = o_parent[end]
        if onward >= 0 and code != 0:
            f = o_positions[onward]
            code = _and(code, turn_code(x[0], x[1], e[0], e[1], f[0], f[1], yaw, band))
        if code == _UNDECIDED:
            return ASK
        ok[i] = code == 1
    out[EDGE_CALLS] += 1
    out[EDGES] += tested
    reached = -1
    least = np.inf
    for i in range(n):
        if not ok[i]:
            continue
        end = ends[i]
        count = state[LINKS]
        own[count] = node
        far[count] = end
        link_length[count] = lengths[i]
        state[LINKS] = count + 1
        _append_partner(tree, slot, state, node, o_positions[end])
        through = o_cost[end] + lengths[i]
        if reached < 0 or through < least:
            reached, least = end, through
    for i in range(n):
        if ok[i]:
            _append_partner(other, other_slot, state, ends[i], x)
    return reached


@jit(ROWS, ROWS, INDICES, VALUES, INDICES, INDICES, INDICES, ROWS, INT,
     ROWS, ROWS, INDICES, VALUES, INDICES, INDICES, INDICES, ROWS, INT,
     INDICES, INDICES, VALUES, INT, INT, INDICES, VALUES, CODES, INT, FLOAT, VALUES,
     ROWS, VALUES, INDICES, INDICES, ROWS, ROWS, VALUES, VALUES, INDICES, INDICES, VALUES, VALUES,
     CUBE, VALUES, ROWS, INDICES, INDICES)  # fmt: skip
def link_kernel(
    positions_a, distances_a, parent_a, cost_a, first_a, last_a, next_a, rows_a, size_a,
    positions_b, distances_b, parent_b, cost_b, first_b, last_b, next_b, rows_b, size_b,
    link_a, link_b, link_length, side, node, ends, lengths, free, given, connect2, settings,
    table, params, ints, grid, p_start, p_step, p_inv, p_slope, p_first, p_count, p_low, p_high,
    cells, ground, blocks, state, out,
):  # fmt: skip
    """``Search._link`` of ``node`` of tree ``side`` of a pair (trees a and b by their arrays
    and sizes, ``link_a``, ``link_b``, ``link_length`` its link arrays, all with room for the
    links to be made), but its ``refresh_best``: ``DONE``, ``ASK`` (nothing written) or
    ``SECOND`` (the links back from ``state[REACHED]`` are left to numpy). ``given``: the
    candidates ``ends``, ``lengths``, ``free`` (L,) are tested already. ``state`` (STATE,),
    ``out`` (OUT,): see their names."""
    tree_a = (positions_a, distances_a, parent_a, cost_a, first_a, last_a, next_a, rows_a)
    tree_b = (positions_b, distances_b, parent_b, cost_b, first_b, last_b, next_b, rows_b)
    world = (table, params, ints, grid, p_start, p_step, p_inv, p_slope, p_first, p_count,
             p_low, p_high, cells, ground, blocks)  # fmt: skip
    for j in range(OUT):
        out[j] = 0
    state[REACHED] = -1
    # From X_new into the other tree, then back from the node it reached into this one (no
    # candidates given): one call site, so that the kernel compiles it once.
    trees_ = (tree_a, tree_b)
    links = (link_a, link_b)
    slots = (PARTNERS, PARTNERS + 1)
    sizes = (size_a, size_b)
    here = side
    counted = out.copy()
    for turn in range(2):
        there = 1 - here
        reached = _links_from(trees_[here], slots[here], trees_[there], sizes[there],
                              slots[there], node, ends, lengths, free, given, here, connect2,
                              settings, world, links[here], links[there], link_length, state,
                              out)  # fmt: skip
        if reached == ASK:
            if turn == 0:
                return ASK
            for j in range(OUT):
                out[j] = counted[j]
            return SECOND
        if reached < 0:
            return DONE
        if turn == 0:
            state[REACHED] = reached
            counted = out.copy()
            node, given, here = reached, 0, there
    return DONE


class Linked(NamedTuple):
    """What the compiled link did: ``asked``: nothing (numpy's ``_link`` is to run instead);
    ``back_from``: None, or the other tree's node numpy's ``_links_from`` is to link back from
    (the links from X_new are made)."""

    asked: bool
    back_from: int | None


_NO_ENDS = np.zeros(0, dtype=np.int64)
_NO_LENGTHS = np.zeros(0)
_NO_FLAGS = np.zeros(0, dtype=np.uint8)

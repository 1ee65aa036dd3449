"""A tree's near sets, compiled: ``Tree.squared_distances`` with the radius filter, and
``Tree.nearest``, with the same squared distances bit for bit.

numpy's ``einsum("ij,ij->i", offset, offset)`` adds a row's three squares in an order of its
own build, (x² + z²) + y² here: ``SQUARES_ORDER`` finds it once, on a fixed probe, among the
three orders, and the kernels add in that one. If numpy adds otherwise (none of the three
matches), the wrappers compute the squared distances with numpy itself and only filter them.
"""

from __future__ import annotations

import numpy as np

from uavplan.compiled import FLOAT, INDICES, INT, ROWS, VALUES, as_rows, as_values, jit

# The orders a row's squares may be added in: (x² + z²) + y², (x² + y²) + z², (y² + z²) + x².
ORDERS = ((0, 2, 1), (0, 1, 2), (1, 2, 0))


def squares_order() -> int:
    """The index in ``ORDERS`` of numpy's order for a 3-column einsum row sum, or -1."""
    rng = np.random.default_rng(0)
    offset = rng.normal(size=(512, 3)) * 10.0 ** rng.uniform(-4, 4, (512, 3))
    expected = np.einsum("ij,ij->i", offset, offset)
    squares = offset * offset
    for index, (a, b, c) in enumerate(ORDERS):
        added = (squares[:, a] + squares[:, b]) + squares[:, c]
        if np.array_equal(added.view(np.int64), expected.view(np.int64)):
            return index
    return -1


SQUARES_ORDER = squares_order()


@jit
def _squared(positions, k, point, order):
    """``positions[k]``'s squared distance to ``point``, its squares added in ``ORDERS[order]``."""
    x = positions[k, 0] - point[0]
    y = positions[k, 1] - point[1]
    z = positions[k, 2] - point[2]
    if order == 0:
        return (x * x + z * z) + y * y
    if order == 1:
        return (x * x + y * y) + z * z
    return (y * y + z * z) + x * x


@jit(ROWS, INT, VALUES, INT, VALUES)
def squared_kernel(positions, size, point, order, squared):
    """Fill ``squared`` (≥ size,) with the squared distances from positions[:size] ((N, 3)) to
    ``point`` (3,). (The caller allocates: numpy makes an array faster than numba returns one.)"""
    for k in range(size):
        squared[k] = _squared(positions, k, point, order)


@jit(ROWS, INT, VALUES, FLOAT, INT, INDICES, VALUES)
def near_kernel(positions, size, point, radius2, order, near, squared):
    """Fill near[:K] with the ascending indices k < size whose squared distance to ``point`` is
    ≤ ``radius2``, and squared[:K] with those distances; return K."""
    count = 0
    for k in range(size):
        distance = _squared(positions, k, point, order)
        if distance <= radius2:
            near[count] = k
            squared[count] = distance
            count += 1
    return count


@jit(ROWS, INT, VALUES, INT)
def nearest_kernel(positions, size, point, order):
    """The first index k < size of the least squared distance to ``point`` (numpy's argmin:
    a nan is least), or -1 when size is 0."""
    best = -1
    least = np.inf
    for k in range(size):
        squared = _squared(positions, k, point, order)
        if squared != squared:
            return k
        if best < 0 or squared < least:
            best = k
            least = squared
    return best


def squared_distances(positions: np.ndarray, size: int, point: np.ndarray) -> np.ndarray:
    """(size,) ``Tree.squared_distances``: positions[:size] ((N, 3)) to ``point`` (3,)."""
    if SQUARES_ORDER < 0:
        offset = positions[:size] - point
        return np.einsum("ij,ij->i", offset, offset)
    squared = np.empty(size)
    squared_kernel(as_rows(positions), size, as_values(point), SQUARES_ORDER, squared)
    return squared


def near_within(
    positions: np.ndarray, size: int, point: np.ndarray, radius2: float
) -> tuple[np.ndarray, np.ndarray]:
    """The near set: (K,) ``near = (squared <= radius2).nonzero()[0]`` and (K,)
    ``squared[near]``, where ``squared`` is ``Tree.squared_distances(point)``."""
    if SQUARES_ORDER < 0:
        squared = squared_distances(positions, size, point)
        near = (squared <= radius2).nonzero()[0]
        return near, squared[near]
    near = np.empty(size, np.int64)
    squared = np.empty(size)
    count = near_kernel(
        as_rows(positions), size, as_values(point), float(radius2), SQUARES_ORDER, near, squared
    )
    return near[:count], squared[:count]


def nearest(positions: np.ndarray, size: int, point: np.ndarray) -> int:
    """``Tree.nearest``: ``int(Tree.squared_distances(point).argmin())``."""
    if SQUARES_ORDER < 0 or size <= 0:
        return int(squared_distances(positions, size, point).argmin())
    return int(nearest_kernel(as_rows(positions), size, as_values(point), SQUARES_ORDER))

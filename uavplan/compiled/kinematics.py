"""The turn and pitch checks of ``uavplan.kinematics``, compiled: the same booleans.

Each row's angle is computed as ``turn_angles`` and ``pitch_angles`` compute it, operation for
operation: the 2-term dot product as numpy's ``einsum`` adds it (from +0.0, so that it is never
-0.0: the sign of a zero steers atan2), ``hypot``, ``atan2``, ``degrees``. numpy's
``arctan2`` may be a SIMD version a few ulps away from libm's (AVX-512 builds), so a row whose
angle lies within ``_BAND_DEG`` of its limit is left undecided by the kernel and decided by the
numpy formula itself; every other row's answer cannot depend on those ulps.
"""

from __future__ import annotations

import math

import numpy as np

from uavplan.compiled import CODES, FLOAT, ROWS, as_rows, jit
from uavplan.kinematics import _BAND_DEG, KinematicLimits, pitch_angles, turn_angles

# A kernel's code for a row it leaves to numpy (True is 1, False 0).
_UNDECIDED = 2


@jit
def turn_code(px, py, hx, hy, fx, fy, limit, band):
    """One row of ``turn_codes``: the turn at (hx, hy) coming from (px, py) and going on to
    (fx, fy): 1 within ``limit`` degrees, 0 beyond, ``_UNDECIDED`` within ``band`` of it."""
    ix = hx - px
    iy = hy - py
    ox = fx - hx
    oy = fy - hy
    cross = ix * oy - iy * ox
    dot = 0.0 + ix * ox + iy * oy
    angle = math.degrees(abs(math.atan2(cross, dot)))
    if abs(angle - limit) <= band:
        return 2
    return 1 if angle <= limit else 0


@jit
def pitch_code(ax, ay, az, bx, by, bz, climb, descent, band):
    """One row of ``pitch_codes``: segment a→b pitches at most ``climb`` degrees up and
    ``descent`` down (1), not (0), or within ``band`` of either (``_UNDECIDED``)."""
    dx = bx - ax
    dy = by - ay
    dz = bz - az
    pitch = math.degrees(math.atan2(dz, math.hypot(dx, dy)))
    if abs(pitch - climb) <= band or abs(-pitch - descent) <= band:
        return 2
    return 1 if (pitch <= climb) and (-pitch <= descent) else 0


@jit(ROWS, ROWS, ROWS, FLOAT, FLOAT, CODES)
def turn_codes(previous, here, following, limit, band, codes):
    """Fill ``codes`` (N,): 1 where the turn at here[k] ((N, ≥2) each) is at most ``limit``
    degrees, 0 where not, ``_UNDECIDED`` within ``band`` of it; return how many are undecided.
    (The caller allocates ``codes``: numpy makes an array faster than numba returns one.)"""
    undecided = 0
    for k in range(here.shape[0]):
        code = turn_code(
            previous[k, 0], previous[k, 1], here[k, 0], here[k, 1],
            following[k, 0], following[k, 1], limit, band,
        )  # fmt: skip
        codes[k] = code
        undecided += code == 2
    return undecided


@jit(ROWS, ROWS, FLOAT, FLOAT, FLOAT, CODES)
def pitch_codes(a, b, climb, descent, band, codes):
    """Fill ``codes`` (N,): 1 where segment a[k]→b[k] ((N, 3) each) pitches at most ``climb``
    degrees up and ``descent`` down, 0 where not, ``_UNDECIDED`` within ``band`` of either;
    return how many are undecided."""
    undecided = 0
    for k in range(a.shape[0]):
        code = pitch_code(
            a[k, 0], a[k, 1], a[k, 2], b[k, 0], b[k, 1], b[k, 2], climb, descent, band
        )
        codes[k] = code
        undecided += code == 2
    return undecided


def turn_within(previous, here, following, limits: KinematicLimits) -> np.ndarray:
    """``uavplan.kinematics.turn_within``: True where the turn at ``here`` is within the yaw
    limit. (N, 3) arrays, or any shapes that broadcast ((P, 1, 3), (1, 1, 3), (1, Q, 3) →
    (P, Q))."""
    limit = limits.max_yaw_deg + 1e-9
    if (
        type(here) is np.ndarray
        and here.ndim == 2
        and type(previous) is np.ndarray
        and type(following) is np.ndarray
        and previous.shape == here.shape == following.shape
    ):
        shape = None
        previous, here, following = as_rows(previous), as_rows(here), as_rows(following)
    else:
        shape, (previous, here, following) = _broadcast_rows(previous, here, following)
    codes = np.empty(len(here), np.uint8)
    undecided = turn_codes(previous, here, following, limit, _BAND_DEG, codes)
    if undecided:
        rows = np.flatnonzero(codes == _UNDECIDED)
        codes[rows] = turn_angles(previous[rows], here[rows], following[rows]) <= limit
    return codes.view(bool) if shape is None else codes.view(bool).reshape(shape)


def pitch_within(a, b, limits: KinematicLimits) -> np.ndarray:
    """``uavplan.kinematics.pitch_within``: True where segment a→b climbs and descends within
    the limits. (N, 3) arrays, or shapes that broadcast."""
    climb = limits.max_climb_deg + 1e-9
    descent = limits.max_descent_deg + 1e-9
    if type(a) is np.ndarray and a.ndim == 2 and type(b) is np.ndarray and a.shape == b.shape:
        shape = None
        a, b = as_rows(a), as_rows(b)
    else:
        shape, (a, b) = _broadcast_rows(a, b)
    codes = np.empty(len(a), np.uint8)
    undecided = pitch_codes(a, b, climb, descent, _BAND_DEG, codes)
    if undecided:
        rows = np.flatnonzero(codes == _UNDECIDED)
        pitch = pitch_angles(a[rows], b[rows])
        codes[rows] = (pitch <= climb) & (-pitch <= descent)
    return codes.view(bool) if shape is None else codes.view(bool).reshape(shape)


def _broadcast_rows(*arrays) -> tuple[tuple[int, ...], tuple[np.ndarray, ...]]:
    """The result's shape and the inputs broadcast against each other, as (N, D) kernel rows.
    The joins' pairings ((P, 1, D), (1, 1, D), (1, Q, D)) are repeated and tiled directly:
    ``np.broadcast_arrays`` costs tens of microseconds."""
    arrays = [np.asarray(array, float) for array in arrays]
    shapes = [array.shape for array in arrays]
    if len(arrays) == 3 and all(len(shape) == 3 for shape in shapes):
        (p, one, d), here, (one_, q, d_) = shapes
        if one == 1 and one_ == 1 and here == (1, 1, d) and d_ == d:
            before, point, after = (array.reshape(-1, d) for array in arrays)
            return (p, q), (
                np.repeat(before, q, axis=0),
                point.repeat(p * q, axis=0),
                np.tile(after, (p, 1)),
            )
    broadcast = np.broadcast_arrays(*arrays)
    shape = broadcast[0].shape
    return shape[:-1], tuple(
        np.array(array.reshape(-1, shape[-1]), order="C") for array in broadcast
    )

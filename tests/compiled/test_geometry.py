"""The compiled geometry against numpy's, the specification: the same segment verdicts on every
input (grazing, degenerate, with and without the ends' distances, 10 to 1,000 obstacles) and
the same bits for signed distances and normals."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from sampling_worlds import star_prisms
from terrain_reference import random_segments, random_terrain

from uavplan.geometry import GRID_MIN, Boxes, Cylinders, Geometry, Spheres
from uavplan.prisms import Prisms

pytest.importorskip("numba")

KINDS = ("spheres", "cylinders", "boxes", "mixed")


def _counts(rng, kind: str, count: int) -> tuple[int, int, int]:
    if kind == "mixed":
        split = np.sort(rng.integers(0, count + 1, 2))
        return int(split[0]), int(split[1] - split[0]), int(count - split[1])
    return tuple(count if kind == name else 0 for name in KINDS[:3])


def random_geometry(rng, kind: str, count: int, margin: float, prisms: int = 0, terrain=None):
    """A numpy-engine ``Geometry`` of ``count`` obstacles of ``kind`` (and ``prisms`` prisms),
    as dense as a 10 m world of 10 obstacles whatever the count."""
    side = 10.0 * (max(count + prisms, 10) / 10.0) ** (1.0 / 3.0)
    ns, nc, nb = _counts(rng, kind, count)
    spheres = Spheres(rng.uniform(0, side, (ns, 3)), rng.uniform(0.3, 1.5, ns))
    z_min = rng.uniform(0, 0.7 * side, nc)
    cylinders = Cylinders(
        rng.uniform(0, side, (nc, 2)),
        rng.uniform(0.3, 1.2, nc),
        z_min,
        z_min + rng.uniform(0.5, 5, nc),
    )
    low = rng.uniform(0, side, (nb, 3))
    boxes = Boxes(low, low + rng.uniform(0.3, 2.0, (nb, 3)))
    return Geometry(
        np.zeros(3),
        np.full(3, side),
        margin,
        side,
        spheres=spheres,
        cylinders=cylinders,
        boxes=boxes,
        prisms=star_prisms(rng, prisms, side) if prisms else Prisms.empty(),
        terrain=terrain,
    )


def compiled(geometry: Geometry) -> Geometry:
    return dataclasses.replace(geometry, engine="compiled")


def hard_segments(geometry: Geometry, rng, count: int) -> tuple[np.ndarray, np.ndarray]:
    """(count, 3) twice: random segments of every length; segments sharing an end (a tree's
    neighbour tests); ends pulled onto an inflated surface (±1e-7 m and on it); segments
    tangent to an inflated surface at a point (grazing, ±1e-7 m); zero-length segments."""
    field = geometry.point_field
    side = geometry.scale
    a = rng.uniform(-0.1 * side, 1.1 * side, (count, 3))
    b = a + rng.normal(0.0, rng.uniform(0.02, 0.4) * side, (count, 3))
    b[: count // 5] = b[0]
    m = field.signed_distances(a).shape[1]
    if m:
        # Onto the inflated surface of the nearest obstacle, then a tangent step from there.
        onto = np.flatnonzero(rng.random(count) < 0.5)
        distance = field.signed_distances(a[onto])
        nearest = distance.argmin(axis=1)
        normal = np.array([field.normals(p, [j])[0] for p, j in zip(a[onto], nearest)])
        depth = distance[np.arange(len(onto)), nearest] - geometry.margin
        nudge = rng.choice([-1e-7, 0.0, 1e-7, 1e-6], len(onto))
        a[onto] -= (depth + nudge)[:, None] * normal
        tangent = np.cross(normal, rng.normal(size=(len(onto), 3)))
        tangent *= rng.uniform(0.01, 0.3, (len(onto), 1)) * side
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True) + 1e-300
        graze = rng.random(len(onto)) < 0.5
        rows = onto[graze]
        b[rows] = a[rows] + tangent[graze]
        a[rows] -= tangent[graze]
    degenerate = rng.random(count) < 0.05
    b[degenerate] = a[degenerate]
    return a, b


def assert_same_verdicts(geometry: Geometry, a: np.ndarray, b: np.ndarray, rng) -> np.ndarray:
    """The compiled checker's ``free`` and ``obstacles_free`` equal numpy's, without the ends'
    distances, with them ((K, M) and (M,)), and with lower bounds of them."""
    numpy_checker = geometry.segment_checker
    checker = compiled(geometry).segment_checker
    assert type(checker).__name__ == "CompiledSegmentChecker"
    reference = numpy_checker.free(a, b)
    assert np.array_equal(checker.free(a, b), reference)
    assert np.array_equal(checker.obstacles_free(a, b), numpy_checker.obstacles_free(a, b))
    field = geometry.point_field
    da, db = field.signed_distances(a), field.signed_distances(b)
    assert np.array_equal(checker.free(a, b, da, db), numpy_checker.free(a, b, da, db))
    lowered = da - rng.uniform(0, 0.5, da.shape)
    assert np.array_equal(checker.free(a, b, lowered, db), numpy_checker.free(a, b, lowered, db))
    # One shared end, its distances (M,): a tree's neighbour test.
    shared = np.broadcast_to(a[0], b.shape)
    assert np.array_equal(
        checker.free(shared, b, da[0], db), numpy_checker.free(shared, b, da[0], db)
    )
    # The batch sizes the search makes: one segment, and a handful.
    for k in range(0, len(a), max(len(a) // 6, 1)):
        assert checker.free(a[k], b[k])[0] == reference[k]
        rows = slice(k, k + 8)
        assert np.array_equal(checker.free(a[rows], b[rows], da[rows], db[rows]), reference[rows])
    return reference


@pytest.mark.parametrize("seed", range(24))
def test_segment_verdicts_are_numpys(seed):
    rng = np.random.default_rng(24_000 + seed)
    kind = KINDS[seed % 4]
    count = (10, 100, 1000)[seed // 4 % 3]
    margin = (0.0, 0.05, 0.5, 2.0)[seed // 2 % 4]
    geometry = random_geometry(rng, kind, count, margin)
    assert (geometry.segment_checker.grid is not None) == (count >= GRID_MIN)
    a, b = hard_segments(geometry, rng, 300)
    reference = assert_same_verdicts(geometry, a, b, rng)
    assert 0 < reference.sum() < len(a)


@pytest.mark.parametrize("seed", range(4))
def test_cylinder_rims_and_box_edges_are_numpys(seed):
    # Segments aimed at the rims (where the tori decide) and at the boxes' edges and corners.
    rng = np.random.default_rng(24_100 + seed)
    geometry = random_geometry(rng, "mixed", 40, (0.05, 0.3, 1.0, 0.0)[seed])
    c, bx = geometry.cylinders, geometry.boxes
    angle = rng.uniform(0, 2 * np.pi, len(c.radii))
    rims = np.column_stack(
        [
            c.centers + c.radii[:, None] * np.column_stack([np.cos(angle), np.sin(angle)]),
            np.where(rng.random(len(c.radii)) < 0.5, c.z_min, c.z_max),
        ]
    )
    corners = np.where(rng.random(bx.mins.shape) < 0.5, bx.mins, bx.maxs)
    targets = np.concatenate([rims, corners])
    targets = np.repeat(targets, 10, axis=0) + rng.normal(
        0, geometry.margin + 0.05, (10 * len(targets), 3)
    )
    a = targets + rng.normal(0, 1.0, targets.shape)
    b = 2 * targets - a
    ending = rng.random(len(a)) < 0.1
    b[ending] = targets[ending]  # ending near a rim or corner
    level = rng.random(len(a)) < 0.1
    a[level, 2] = b[level, 2]  # horizontal
    assert_same_verdicts(geometry, a, b, rng)


@pytest.mark.parametrize("seed", range(3))
def test_prisms_and_terrain_go_through_the_seam(seed):
    rng = np.random.default_rng(24_200 + seed)
    geometry = random_geometry(rng, "mixed", 30, (0.0, 0.2, 1.0)[seed], prisms=12)
    a, b = hard_segments(geometry, rng, 300)
    reference = assert_same_verdicts(geometry, a, b, rng)
    assert 0 < reference.sum() < len(a)
    terrain = random_terrain(rng)
    ground = random_geometry(rng, "mixed", 20, 0.5, terrain=terrain)
    a, b = random_segments(rng, terrain, 200)
    assert_same_verdicts(ground, a, b, rng)


def test_empty_inputs():
    rng = np.random.default_rng(24_300)
    none = np.zeros((0, 3))
    for count in (0, 10, 100):
        geometry = random_geometry(rng, "mixed", count, 0.2)
        checker = compiled(geometry).segment_checker
        assert checker.free(none, none).shape == (0,)
        assert checker.free(none, none, np.zeros((0, count)), np.zeros((0, count))).shape == (0,)
        a = rng.uniform(0, 10, (5, 3))
        assert np.array_equal(checker.free(a, a), geometry.segment_checker.free(a, a))
        distances = compiled(geometry).point_field.signed_distances(none)
        assert distances.shape == (0, count)


def _assert_same_bits(x: np.ndarray, y: np.ndarray) -> None:
    assert x.dtype == y.dtype == np.float64 and x.shape == y.shape
    assert np.array_equal(x, y, equal_nan=True)
    assert x.tobytes() == y.tobytes()


@pytest.mark.parametrize("seed", range(12))
def test_signed_distances_have_numpys_bits(seed):
    rng = np.random.default_rng(24_400 + seed)
    kind = KINDS[seed % 4]
    count = (3, 10, 100, 1000)[seed // 4 % 4] if seed < 8 else (10, 300)[seed % 2]
    geometry = random_geometry(rng, kind, count, 0.3, prisms=4 if seed >= 8 else 0)
    field, fast = geometry.point_field, compiled(geometry).point_field
    points = rng.uniform(-1, geometry.scale + 1, (400, 3))
    # On the centres (sqrt of 0, a sphere's centre) and on the surfaces.
    points[:10] = field.centers[rng.integers(0, len(field.centers), 10)]
    # Every batch size: both of numpy's formulas (general below SPLIT_MIN pairs, split above).
    for rows in (1, 2, 7, 40, 400):
        chosen = points[rng.permutation(len(points))[:rows]]
        _assert_same_bits(fast.signed_distances(chosen), field.signed_distances(chosen))
    _assert_same_bits(fast.signed_distances(points[0]), field.signed_distances(points[0]))


@pytest.mark.parametrize("seed", range(6))
def test_normals_have_numpys_bits(seed):
    rng = np.random.default_rng(24_500 + seed)
    geometry = random_geometry(rng, KINDS[seed % 4], 30, 0.3, prisms=3 if seed >= 4 else 0)
    field, fast = geometry.point_field, compiled(geometry).point_field
    m = field.signed_distances(np.zeros(3)).shape[1]
    points = rng.uniform(-1, geometry.scale + 1, (60, 3))
    points[:5] = field.centers[rng.integers(0, len(field.centers), 5)]  # centres: +z or axes
    for point in points:
        for size in (1, 2, 5, m):
            chosen = rng.choice(m, size=size, replace=False)
            _assert_same_bits(fast.normals(point, chosen), field.normals(point, chosen))
    _assert_same_bits(fast.normals(points[0], []), field.normals(points[0], np.zeros(0, int)))


# ----------------------------------------------------------------------------------------------
# At the last bit: inputs whose verdict turns on one unit in the last place, so that a kernel
# that rounds one operation differently from numpy gives another answer.


def test_sphere_verdicts_at_the_last_bit():
    rng = np.random.default_rng(24_600)
    count, margin = 400, 0.3
    # One sphere per segment, 100 m apart: each segment meets only its own sphere.
    a = rng.uniform(0, 5, (count, 3))
    a[:, 0] += 100.0 * np.arange(count)
    d = rng.normal(0, 2, (count, 3))
    d[:20] = 0.0  # degenerate segments
    centre = a + rng.uniform(-0.2, 1.2, (count, 1)) * d + rng.normal(0, 1.5, (count, 3))
    gap = _reference_gap2(a, d, centre)
    scale = 100.0 * count
    delta = margin - 1e-9 * scale
    radius = np.sqrt(gap) - delta
    radius += rng.integers(-3, 4, count) * np.spacing(radius)
    geometry = Geometry(
        np.zeros(3), np.full(3, scale), margin, scale, spheres=Spheres(centre, radius)
    )
    threshold = np.square(np.maximum(radius + geometry.segment_checker.delta, 0.0))
    assert (threshold == gap).sum() > 20 and (threshold < gap).any() and (threshold > gap).any()
    reference = assert_same_verdicts(geometry, a, a + d, rng)
    assert 0 < reference.sum() < count


def _reference_gap2(a, d, centres):
    from uavplan.geometry import _pairs_center_gap2

    dd = np.einsum("kj,kj->k", d, d)
    return _pairs_center_gap2(a, d, dd, np.arange(len(a)), centres)


@pytest.mark.parametrize("seed", range(3))
def test_cylinder_and_box_pieces_have_numpys_bits(seed):
    # The kernels' pieces against numpy's, value for value: the radial and vertical spans and
    # the horizontal gap of the cylinder tests, and the box test at thresholds on its gap.
    from uavplan import geometry as reference
    from uavplan.compiled import _segments

    rng = np.random.default_rng(24_700 + seed)
    count = 300
    a = rng.normal(0, 3, (count, 3))
    d = rng.normal(0, 2, (count, 3))
    d[rng.random((count, 3)) < 0.1] = 0.0
    centres, radius = rng.normal(0, 2, (count, 2)), rng.uniform(0.1, 2, count)
    z_low = rng.normal(0, 2, count)
    z_high = z_low + rng.uniform(0.1, 3, count)
    spans = reference._radial_span(a, d, centres, radius)
    heights = reference._vertical_span(a, d, z_low, z_high)
    gaps = reference._xy_gap2(a, d, centres)
    for k in range(count):
        ax, ay, az = a[k]
        dx, dy, dz = d[k]
        radial = _segments._radial_span(ax, ay, dx, dy, *centres[k], radius[k])
        vertical = _segments._vertical_span(az, dz, z_low[k], z_high[k])
        for mine, theirs in ((radial, spans), (vertical, heights)):
            assert (
                np.array([mine[0], mine[1]]).tobytes()
                == np.array([theirs[0][k], theirs[1][k]]).tobytes()
            )
            assert mine[2] == theirs[2][k]
        assert np.float64(_segments._xy_gap2(ax, ay, dx, dy, *centres[k])).tobytes() == (
            gaps[k].tobytes()
        )
    # Boxes: deltas whose square straddles each pair's gap by a few units in the last place.
    low = rng.normal(0, 2, (count, 3))
    high = low + rng.uniform(0.1, 2, (count, 3))
    shrunk = reference._pairs_hit_boxes(a, d, low, high, -1e-12)
    for k in np.flatnonzero(~shrunk)[:60]:
        gap = _box_gap2(reference, a[k], d[k], low[k], high[k])
        row = np.zeros(_segments.OBSTACLE_COLUMNS)
        row[_segments.SHAPE : _segments.SHAPE + 6] = np.concatenate([low[k], high[k]])
        for step in range(-3, 4):
            delta = np.sqrt(gap) + step * np.spacing(np.sqrt(gap))
            theirs = reference._pairs_hit_boxes(
                a[k : k + 1], d[k : k + 1], low[k : k + 1], high[k : k + 1], delta
            )
            assert _segments._box_hit(a[k], d[k], row, delta) == theirs[0]


def _box_gap2(reference, a, d, low, high) -> float:
    """numpy's squared segment-box gap, found by bisection on its verdicts."""
    one = [x[None] for x in (a, d, low, high)]
    below, above = 0.0, 100.0
    for _ in range(80):
        middle = 0.5 * (below + above)
        below, above = (
            (below, middle) if reference._pairs_hit_boxes(*one, middle)[0] else (middle, above)
        )
    return above * above


def test_warm_up_compiles_every_kernel_of_the_module():
    from uavplan.compiled import _points, _segments, geometry

    geometry.warm_up()
    kernels = (_segments.obstacles_free, _points.general_distances, _points.split_distances)
    assert all(len(kernel.signatures) == 1 for kernel in (*kernels, _points.normals))

"""The exact geometry against dense brute-force sampling, and the hard cases by construction."""

from __future__ import annotations

import numpy as np
import pytest
from support import random_world

from uavplan import geometry
from uavplan.world import world_from_data


def brute_force_segment(world, a, b, samples=3001):
    """(collides, certain): dense sampling of the signed distance along a→b."""
    t = np.linspace(0.0, 1.0, samples)
    points = a + t[:, None] * (b - a)
    least = geometry.signed_distance(world, points).min()
    spacing = np.linalg.norm(b - a) / (samples - 1)
    if least < world.margin - 1e-7:
        return True, True
    # Signed distance is 1-Lipschitz: the true minimum is within spacing/2 of the sampled one.
    return False, least > world.margin + spacing / 2 + 1e-9


@pytest.mark.parametrize("seed", range(12))
def test_segments_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    world = random_world(rng, margin=[0.0, 0.25][seed % 2])
    a = rng.uniform(0, 10, (150, 3))
    b = a + rng.normal(0, 2.5, (150, 3))
    exact = ~geometry.segments_free(world, a, b)
    certain = 0
    for k in range(len(a)):
        truth, sure = brute_force_segment(world, a[k], b[k])
        if sure:
            certain += 1
            assert exact[k] == truth, (seed, k, a[k], b[k])
    assert certain > 0.95 * len(a)
    assert 0 < exact.sum() < len(a)


@pytest.mark.parametrize("seed", range(4))
def test_signed_distance_matches_sampled_surface(seed):
    rng = np.random.default_rng(100 + seed)
    world = random_world(rng)
    points = rng.uniform(-1, 11, (400, 3))
    nearest, distance = geometry.nearest_surface_points(world, points)
    assert np.allclose(distance, geometry.signed_distances(world, points))
    # |distance| is the distance to the returned surface point, which lies on the surface.
    assert np.allclose(np.linalg.norm(nearest - points[:, None, :], axis=-1), np.abs(distance))
    for m in range(distance.shape[1]):
        on_surface = geometry.signed_distances(world, nearest[:, m])[:, m]
        assert np.allclose(on_surface, 0.0, atol=1e-9)
    # No sampled surface point is nearer than the returned one.
    for m in range(distance.shape[1]):
        surface = _sample_surface(world, m, rng)
        brute = np.linalg.norm(points[:, None, :] - surface[None], axis=-1).min(axis=1)
        assert np.all(np.abs(distance[:, m]) <= brute + 1e-9)
        assert np.all(brute - np.abs(distance[:, m]) < 0.15)


def _sample_surface(world, index, rng, count=6000):
    """Points on obstacle ``index``'s surface: dense points projected onto it by the exact map."""
    lows = np.concatenate(
        [
            world.spheres.centers - world.spheres.radii[:, None],
            np.column_stack(
                [world.cylinders.centers - world.cylinders.radii[:, None], world.cylinders.z_min]
            ),
            world.boxes.mins,
        ]
    )
    highs = np.concatenate(
        [
            world.spheres.centers + world.spheres.radii[:, None],
            np.column_stack(
                [world.cylinders.centers + world.cylinders.radii[:, None], world.cylinders.z_max]
            ),
            world.boxes.maxs,
        ]
    )
    cloud = rng.uniform(lows[index] - 0.5, highs[index] + 0.5, (count, 3))
    nearest, _ = geometry.nearest_surface_points(world, cloud)
    return nearest[:, index]


def one_obstacle(obstacle, margin=0.0):
    return world_from_data(
        {
            "bounds": {"min": [-10, -10, -10], "max": [10, 10, 10]},
            "start": [-9, -9, -9],
            "goal": [9, 9, 9],
            "safety_margin": margin,
            "obstacles": [obstacle],
        }
    )


SPHERE = {"sphere": {"center": [0, 0, 0], "radius": 1.0}}
CYLINDER = {"cylinder": {"center": [0, 0], "radius": 1.0, "z_min": 0.0, "z_max": 2.0}}
BOX = {"box": {"min": [0, 0, 0], "max": [1, 1, 1]}}


@pytest.mark.parametrize("margin", [0.0, 0.3])
@pytest.mark.parametrize("nudge, collides", [(1e-6, False), (-1e-6, True)])
def test_grazing_segments(margin, nudge, collides):
    reach = 1.0 + margin + nudge
    cases = [
        # Tangent to the sphere.
        (SPHERE, [-3, reach, 0], [3, reach, 0]),
        # Tangent to the cylinder's side, and skimming its top cap.
        (CYLINDER, [-3, reach, 1], [3, reach, 1]),
        (CYLINDER, [-0.5, -0.5, 2 + margin + nudge], [0.5, 0.5, 2 + margin + nudge]),
        # Along a box face.
        (BOX, [-1, 0.5, 1 + margin + nudge], [2, 0.5, 1 + margin + nudge]),
    ]
    for obstacle, a, b in cases:
        world = one_obstacle(obstacle, margin)
        assert geometry.segment_free(world, np.array(a, float), np.array(b, float)) is not collides


@pytest.mark.parametrize("margin", [0.0, 0.3])
@pytest.mark.parametrize("nudge, collides", [(1e-6, False), (-1e-6, True)])
def test_segments_touching_at_an_end(margin, nudge, collides):
    cases = [
        (SPHERE, [0, 0, 5], [0, 0, 1 + margin + nudge]),
        (CYLINDER, [5, 0, 1], [1 + margin + nudge, 0, 1]),
        (BOX, [0.5, 0.5, 5], [0.5, 0.5, 1 + margin + nudge]),
    ]
    for obstacle, a, b in cases:
        world = one_obstacle(obstacle, margin)
        assert geometry.segment_free(world, np.array(a, float), np.array(b, float)) is not collides


@pytest.mark.parametrize("nudge, collides", [(1e-6, False), (-1e-6, True)])
def test_segment_passing_a_cylinder_rim(nudge, collides):
    """Diagonal past the rim of the top cap: only the inflated cylinder's torus decides."""
    margin = 0.5
    world = one_obstacle(CYLINDER, margin)
    # Closest approach to the rim circle (radius 1 at z = 2) along the outward diagonal
    # direction in the x-z plane, at distance margin + nudge.
    direction = np.array([1.0, 0.0, 1.0]) / np.sqrt(2)
    closest = np.array([1.0, 0.0, 2.0]) + (margin + nudge) * direction
    along = np.array([1.0, 0.0, -1.0]) / np.sqrt(2)
    a, b = closest - 2 * along, closest + 2 * along
    assert geometry.segment_free(world, a, b) is not collides
    # The radially widened and vertically stretched cylinders alone miss it.
    assert (
        geometry._pairs_enter_open_cylinder(
            a[None],
            (b - a)[None],
            np.zeros((1, 2)),
            np.array([1 + margin]),
            np.array([0.0]),
            np.array([2.0]),
        ).item()
        is False
    )


@pytest.mark.parametrize("nudge, collides", [(1e-6, False), (-1e-6, True)])
def test_segment_passing_a_box_edge(nudge, collides):
    margin = 0.4
    world = one_obstacle(BOX, margin)
    closest = np.array([1.0, 1.0, 0.5]) + (margin + nudge) * np.array([1, 1, 0]) / np.sqrt(2)
    along = np.array([1.0, -1.0, 0.3])
    assert geometry.segment_free(world, closest - along, closest + along) is not collides


def test_degenerate_and_vertical_segments():
    world = one_obstacle(CYLINDER, 0.2)
    inside = np.array([0.0, 0.0, 1.0])
    assert not geometry.segment_free(world, inside, inside)
    outside = np.array([3.0, 0.0, 1.0])
    assert geometry.segment_free(world, outside, outside)
    assert not geometry.segment_free(world, np.array([0.5, 0, -3.0]), np.array([0.5, 0, 5.0]))
    assert geometry.segment_free(world, np.array([1.3, 0, -3.0]), np.array([1.3, 0, 5.0]))


def test_points_free_respects_margin_and_bounds():
    world = one_obstacle(SPHERE, 0.5)
    points = np.array([[0, 0, 1.4], [0, 0, 1.6], [0, 0, 11.0]])
    assert geometry.points_free(world, points).tolist() == [False, True, False]
    assert geometry.clearance(world, points[:2]) == pytest.approx([-0.1, 0.1])


@pytest.mark.parametrize("seed", range(4))
def test_normals_point_from_the_nearest_surface_point(seed):
    # sd's gradient is the unit vector from the exact nearest surface point (away from it
    # inside): point − sd·normal must land on that point, for every shape, inside and out.
    rng = np.random.default_rng(200 + seed)
    world = random_world(rng)
    field = world.point_field
    points = rng.uniform(-1, 11, (300, 3))
    nearest, distance = geometry.nearest_surface_points(world, points)
    every = np.arange(distance.shape[1])
    inside = 0
    for k, point in enumerate(points):
        normals = field.normals(point, every)
        assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
        assert np.allclose(point - distance[k][:, None] * normals, nearest[k], atol=1e-9)
        inside += int((distance[k] < 0).any())
    assert inside > 0  # the inside branch was exercised
    # A subset of obstacles gives the same rows.
    some = every[::2]
    assert np.array_equal(field.normals(points[0], some), field.normals(points[0], every)[some])


def test_normal_at_a_sphere_centre_is_defined():
    world = one_obstacle(SPHERE)
    assert np.array_equal(world.point_field.normals(np.zeros(3), np.array([0])), [[0, 0, 1]])


@pytest.mark.parametrize("seed", range(3))
def test_orthonormal_frame_is_a_rotation_along_the_axis(seed):
    rng = np.random.default_rng(seed)
    axes = np.vstack([rng.normal(size=(200, 3)), np.eye(3), -np.eye(3)])
    for axis in axes / np.linalg.norm(axes, axis=1, keepdims=True):
        frame = geometry.orthonormal_frame(axis)
        assert np.allclose(frame.T @ frame, np.eye(3), atol=1e-12)
        assert np.allclose(frame[:, 0], axis) and np.linalg.det(frame) > 0


def _segments_near_surfaces(world, rng, count):
    """(count, 3) twice: segments of every length, many of them sharing an end (as a tree's
    neighbour tests do) and many ending close to an obstacle's surface."""
    a = rng.uniform(world.bounds_min, world.bounds_max, (count, 3))
    b = a + rng.normal(0.0, rng.uniform(0.02, 0.4) * world.scale, (count, 3))
    b[: count // 2] = b[0]
    # Pull some ends onto the inflated surface of their nearest obstacle, where the
    # certificate and the broad phase are closest to the exact test's boundary.
    field = world.point_field
    onto = rng.random(count) < 0.3
    distance = field.signed_distances(a[onto])
    nearest = distance.argmin(axis=1)
    normal = np.array([field.normals(p, [m])[0] for p, m in zip(a[onto], nearest)])
    depth = distance[np.arange(len(nearest)), nearest] - world.margin
    a[onto] -= (depth + rng.choice([-1e-7, 0.0, 1e-7], len(depth)))[:, None] * normal
    return a, b


@pytest.mark.parametrize("seed", range(6))
def test_broad_phase_and_certificate_keep_the_exact_answers(seed):
    # With many obstacles segments go through the grid; with the ends' distances, pairs
    # both ends keep clear of skip the exact test. Neither may change a single answer.
    rng = np.random.default_rng(300 + seed)
    for count in (6, 120):
        world = random_world(rng, margin=[0.0, 0.2, 0.05][seed % 3], count=count)
        checker = world.segment_checker
        assert (checker.grid is not None) == (count >= geometry.GRID_MIN)
        a, b = _segments_near_surfaces(world, rng, 400)
        reference = ~checker.collide_each(a, b).any(axis=1)
        assert 0 < reference.sum() < len(a)
        assert np.array_equal(checker.free(a, b), reference)
        with_distances = checker.free(
            a, b, geometry.signed_distances(world, a), geometry.signed_distances(world, b)
        )
        assert np.array_equal(with_distances, reference)
        # Lower bounds of the distances are as good (less is certified).
        lowered = geometry.signed_distances(world, a) - rng.uniform(0, 0.5, (len(a), count))
        assert np.array_equal(
            checker.free(a, b, lowered, geometry.signed_distances(world, b)), reference
        )


def test_grid_lists_every_obstacle_a_segment_enters():
    rng = np.random.default_rng(7)
    world = random_world(rng, margin=0.1, count=200)
    checker = world.segment_checker
    a = rng.uniform(0, 10, (300, 3))
    d = rng.normal(0, 3, (300, 3))
    k, m = checker.grid.segment_pairs(a, d)
    listed = set(zip(k.tolist(), m.tolist()))
    # Dense points along each segment: any that lies in an obstacle's bounds names a pair.
    t = np.linspace(0.0, 1.0, 400)
    points = a[:, None, :] + t[None, :, None] * d[:, None, :]
    inside = (
        ((points[:, :, None, :] >= checker.box_low) & (points[:, :, None, :] <= checker.box_high))
        .all(axis=-1)
        .any(axis=1)
    )
    needed = set(zip(*np.nonzero(inside)))
    assert needed and needed <= listed


def test_grid_of_large_overlapping_obstacles_stays_bounded(monkeypatch):
    # Boxes that each span most of the world would list every obstacle in every cell.
    monkeypatch.setattr(geometry, "MAX_GRID_ENTRIES", 20_000)
    rng = np.random.default_rng(11)
    low = rng.uniform(0, 2, (60, 3))
    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 9.9],
            "goal": [10, 10, 9.9],
            "safety_margin": 0.1,
            "obstacles": [
                {"box": {"min": lo.tolist(), "max": (lo + rng.uniform(6, 7.5, 3)).tolist()}}
                for lo in low
            ],
        }
    )
    checker = world.segment_checker
    assert len(checker.grid.items) <= 20_000
    a = rng.uniform(0, 10, (300, 3))
    b = a + rng.normal(0, 3, (300, 3))
    assert np.array_equal(checker.free(a, b), ~checker.collide_each(a, b).any(axis=1))


def _one_kind_world(world, kind):
    """``world`` with its obstacles of ``kind`` alone."""
    s, c, b = world.spheres, world.cylinders, world.boxes
    obstacles = {
        "sphere": [
            {"sphere": {"center": x.tolist(), "radius": float(r)}}
            for x, r in zip(s.centers, s.radii)
        ],
        "cylinder": [
            {"cylinder": {"center": x.tolist(), "radius": float(r), "z_min": lo, "z_max": hi}}
            for x, r, lo, hi in zip(c.centers, c.radii, c.z_min.tolist(), c.z_max.tolist())
        ],
        "box": [
            {"box": {"min": lo.tolist(), "max": hi.tolist()}} for lo, hi in zip(b.mins, b.maxs)
        ],
    }[kind]
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 1],
            "goal": [10, 10, 9],
            "safety_margin": world.margin,
            "obstacles": obstacles,
        }
    )


@pytest.mark.parametrize("kind", [None, "sphere", "cylinder", "box"])
@pytest.mark.parametrize("seed", range(6))
def test_distances_kind_by_kind_have_the_general_formulas_bits(seed, kind, monkeypatch):
    # Many point-obstacle pairs, and any in a world of one kind, go kind by kind; the values
    # must be the general formula's to the last bit (planners' decisions and fingerprints
    # depend on them).
    rng = np.random.default_rng(500 + seed)
    world = random_world(rng, margin=0.1, count=[5, 40, 150][seed % 3])
    if kind is not None:
        world = _one_kind_world(random_world(rng, margin=0.1, count=[15, 120, 450][seed % 3]), kind)
        assert world.point_field._one_kind
    field = world.point_field
    points = np.concatenate(
        [
            rng.uniform(-1, 11, (200, 3)),
            field.centers[rng.integers(len(field.centers), size=100)],  # at the centres
            field.centers[rng.integers(len(field.centers), size=100)]
            + rng.normal(0, 0.3, (100, 3)),
        ]
    )
    monkeypatch.setattr(geometry, "SPLIT_MIN", 0)
    split = field.signed_distances(points)
    monkeypatch.setattr(geometry, "SPLIT_MIN", 10**12)
    assert field.signed_distances(points).tobytes() == split.tobytes()
    general = field._general_distances(points)
    assert split.tobytes() == general.tobytes()
    # One point at a time too (the planners' commonest call).
    single = np.concatenate([field.signed_distances(p) for p in points[:50]])
    assert single.tobytes() == general[:50].tobytes()
    assert (general < 0).any() and (general > 0).any()


def _box_pairs(rng, count, delta, slack, scale=None):
    """(a, d, mins, maxs, scale): ``count`` segment-box pairs, a third random, the rest by
    construction: segments passing a box (its face, edge or corner) at distance reach, or at
    the prefilter's own thresholds (reach + slack, reach − slack), to within ±1e-7 .. ±1e-12
    relative; through the box or grazing it; zero-length, axis-parallel, on thin boxes."""
    scale = 10.0 ** rng.uniform(-1, 3) if scale is None else scale
    delta, slack = delta * scale, slack * scale  # given per unit of scale
    shrink, reach = max(-delta, 0.0), max(delta, 0.0)
    mins = rng.uniform(-scale, scale, (count, 3))
    size = rng.uniform(0, 0.4 * scale, (count, 3))
    size[rng.random((count, 3)) < 0.05] = 0.0  # flat and thin boxes
    maxs = mins + size
    a = rng.uniform(-1.5 * scale, 1.5 * scale, (count, 3))
    d = rng.normal(0, 0.4 * scale, (count, 3))
    built = rng.random(count) < 0.7
    # A point of the measured box (shrunk by -delta) on a face, an edge or a corner, and an
    # outward normal there; every tenth segment through a point inside the box.
    low, high = mins + shrink, maxs - shrink
    high = np.maximum(low, high)
    sign = rng.choice([-1.0, 1.0], (count, 3))
    active = rng.random((count, 3)) < rng.choice([0.0, 0.5, 1.0], (count, 1))
    active[np.arange(count), rng.integers(0, 3, count)] = True  # at least one axis
    near = np.where(active, np.where(sign > 0, high, low), rng.uniform(low, high))
    normal = np.where(active, sign * rng.uniform(0.1, 1.0, (count, 3)), 0.0)
    normal[active.sum(-1) == 1] = np.sign(normal[active.sum(-1) == 1])  # a face: exact
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    gap = rng.choice([reach, reach + slack, max(reach - slack, 0.0), 0.0, 0.5 * slack], count)
    gap = gap * (1.0 + rng.choice([0, 1e-7, -1e-7, 1e-9, -1e-9, 1e-12, -1e-12], count))
    gap += rng.choice([0.0, 1e-12 * scale, -1e-12 * scale], count)
    closest = near + gap[:, None] * normal
    # Along a direction perpendicular to the normal, centred on the closest point.
    along = d - np.einsum("pj,pj->p", d, normal)[:, None] * normal
    through = rng.random(count) < 0.1
    closest[through] = rng.uniform(low, high)[through]
    a[built] = (closest - rng.uniform(0, 1, (count, 1)) * along)[built]
    d[built] = along[built]
    flat = rng.random((count, 3)) < 0.15
    d[flat & ~built[:, None]] = 0.0  # axis-parallel (and, now and then, zero-length)
    d[rng.random(count) < 0.03] = 0.0
    return a, d, mins, maxs, scale


@pytest.mark.parametrize("seed", range(8))
def test_box_prefilter_gives_the_exact_tests_answers(seed):
    # The prefilter decides most segment-box pairs without the exact test; where it decides,
    # its answer must be the exact test's, bit for bit, whatever the sign of delta.
    rng = np.random.default_rng(900 + seed)
    decided = 0
    for delta_unit in (0.3, 0.02, 1.5e-6, 0.0, -1e-9, -0.05):
        a, d, mins, maxs, scale = _box_pairs(rng, 3000, delta_unit, 1e-6)
        delta, slack = delta_unit * scale, 1e-6 * scale
        exact = geometry._pairs_hit_boxes(a, d, mins, maxs, delta)
        planes = geometry._box_prefilter_planes(mins, maxs, delta, slack)
        hit, undecided = geometry._box_verdicts(a, d, *planes)
        assert not (hit & undecided).any()
        assert np.array_equal(hit, exact & ~undecided), delta_unit
        assert 0 < exact.sum() < len(a) and undecided.any()
        decided += (~undecided).sum()
    assert decided > 0.4 * 6 * 3000


@pytest.mark.parametrize("margin", [0.0, 0.4])
def test_segment_checker_box_answers_are_the_exact_tests(margin):
    rng = np.random.default_rng(950)
    world = one_obstacle(BOX, margin)
    checker = world.segment_checker
    scale = world.scale
    a, d, mins, maxs, _ = _box_pairs(rng, 3000, checker.delta / scale, 1e-6, scale)
    # Move each pair's box onto the world's one box (the segments with it).
    a = a - mins + world.boxes.mins[0]
    d = d * (world.boxes.maxs[0] - world.boxes.mins[0]) / np.maximum(maxs - mins, 1e-9)
    box = np.zeros(len(a), dtype=np.int64)
    exact = geometry._pairs_hit_boxes(
        a, d, world.boxes.mins[box], world.boxes.maxs[box], checker.delta
    )
    assert np.array_equal(checker._pairs_hit_boxes(a, d, box), exact)
    assert np.array_equal(checker.collide_each(a, a + d)[:, 0], exact)
    assert np.array_equal(checker.free(a, a + d), ~exact)
    # The same through the certificate's path (the ends' distances), which settles a
    # segment by the prefilter's hits before any exact test.
    b = a + d
    distances = [geometry.signed_distances(world, p) for p in (a, b)]
    assert np.array_equal(checker.free(a, b, *distances), ~exact)


def _exact_reference(world, a, b):
    """(K,) segments free by the exact tests alone: every pair, no prefilter of any kind."""
    checker = world.segment_checker
    k, m = np.divmod(np.arange(len(a) * checker.obstacle_count), checker.obstacle_count)
    d = b - a
    s, c, boxes = world.spheres, world.cylinders, world.boxes
    ns, nc = len(s.radii), len(c.radii)
    hit = np.zeros(len(k), dtype=bool)
    sphere = m < ns
    dd = np.einsum("kj,kj->k", d, d)
    gap = geometry._pairs_center_gap2(a, d, dd, k[sphere], s.centers[m[sphere]])
    hit[sphere] = gap < np.square(np.maximum(s.radii[m[sphere]] + checker.delta, 0.0))
    cyl = (m >= ns) & (m < ns + nc)
    j = m[cyl] - ns
    hit[cyl] = geometry._pairs_hit_cylinders(
        a[k[cyl]], d[k[cyl]], c.centers[j], c.radii[j], c.z_min[j], c.z_max[j], checker.delta
    )
    box = m >= ns + nc
    j = m[box] - ns - nc
    hit[box] = geometry._pairs_hit_boxes(
        a[k[box]], d[k[box]], boxes.mins[j], boxes.maxs[j], checker.delta
    )
    return ~hit.reshape(len(a), -1).any(axis=1)


@pytest.mark.parametrize("seed", range(4))
def test_checker_keeps_the_exact_tests_answers_among_many_boxes(seed):
    rng = np.random.default_rng(970 + seed)
    world = random_world(rng, margin=[0.0, 0.2][seed % 2], count=[10, 120][seed // 2])
    a, b = _segments_near_surfaces(world, rng, 600)
    reference = _exact_reference(world, a, b)
    assert 0 < reference.sum() < len(a)
    checker = world.segment_checker
    assert np.array_equal(checker.free(a, b), reference)
    assert np.array_equal(~checker.collide_each(a, b).any(axis=1), reference)
    distances = [geometry.signed_distances(world, p) for p in (a, b)]
    assert np.array_equal(checker.free(a, b, *distances), reference)


@pytest.mark.parametrize("seed", range(4))
def test_cylinder_parts_tested_on_the_rest_keep_the_union(seed):
    # The inflated cylinder's parts are tested only on the pairs the earlier parts left free;
    # the answers must be the union of all parts on all pairs (the plain definition).
    rng = np.random.default_rng(990 + seed)
    count = 4000
    centers = rng.uniform(-1, 1, (count, 2))
    radii = rng.uniform(0.2, 1.5, count)
    z_min = rng.uniform(-1, 1, count)
    z_max = z_min + rng.uniform(0.1, 3, count)
    # Segments aimed at the rims, the caps and the side, and at random.
    angle = rng.uniform(0, 2 * np.pi, count)
    rim = np.column_stack(
        [
            centers + radii[:, None] * np.column_stack([np.cos(angle), np.sin(angle)]),
            np.where(rng.random(count) < 0.5, z_min, z_max),
        ]
    )
    a = rim + rng.normal(0, 1.0, (count, 3))
    d = 2 * (rim + rng.normal(0, 0.3, (count, 3)) - a)
    d[rng.random((count, 3)) < 0.1] = 0.0
    for delta in (0.3, 0.05, -1e-8):
        union = geometry._pairs_enter_open_cylinder(a, d, centers, radii + delta, z_min, z_max)
        if delta > 0:
            union |= geometry._pairs_enter_open_cylinder(
                a, d, centers, radii, z_min - delta, z_max + delta
            )
            for rim_z in (z_min, z_max):  # as before the change, ring by ring on all pairs
                near = ~union & geometry._pairs_enter_open_cylinder(
                    a, d, centers, radii + delta, rim_z - delta, rim_z + delta
                )
                rim_centers = np.column_stack([centers[near], rim_z[near]])
                union[near] = geometry._pairs_enter_tori(
                    a[near], d[near], rim_centers, radii[near], delta
                )
        else:
            union = geometry._pairs_enter_open_cylinder(
                a, d, centers, radii + delta, z_min - delta, z_max + delta
            )
        hit = geometry._pairs_hit_cylinders(a, d, centers, radii, z_min, z_max, delta)
        assert np.array_equal(hit, union)
        assert 0.1 < hit.mean() < 0.9

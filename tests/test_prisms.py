"""Prisms: the exact distances and segment test against an independent reference (shapely's
polygon distances, sampled densely along segments), the hard cases by construction, and the
loader's one-line rejections."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from uavplan import geometry
from uavplan.errors import InputError
from uavplan.world import world_from_data

# Footprints in a unit frame: a rectangle, an L, a U, a courtyard (with a hole) and a star.
RECTANGLE = [[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]]
L_SHAPE = [[0, 0], [2, 0], [2, 0.8], [0.8, 0.8], [0.8, 2], [0, 2]]
U_SHAPE = [[0, 0], [2, 0], [2, 2], [1.4, 2], [1.4, 0.6], [0.6, 0.6], [0.6, 2], [0, 2]]
COURTYARD = ([[0, 0], [2, 0], [2, 2], [0, 2]], [[[0.6, 0.6], [0.6, 1.4], [1.4, 1.4], [1.4, 0.6]]])


def _star(rng, points=7):
    angle = (np.arange(points) + rng.uniform(0, 0.8, points)) * (2 * np.pi / points)
    radius = rng.uniform(0.4, 1.2, points)
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]).tolist()


def random_prism(rng, kind: int, centre) -> dict:
    """One prism of the given kind (0-4), rotated, scaled, reversed at random, at ``centre``."""
    holes: list = []
    shell = [RECTANGLE, L_SHAPE, U_SHAPE, COURTYARD[0], None][kind]
    if kind == 3:
        holes = COURTYARD[1]
    if shell is None:
        shell = _star(rng)
    angle, size = rng.uniform(0, 2 * np.pi), rng.uniform(1.5, 3.0)
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])

    def place(ring):
        ring = np.asarray(ring, float)
        ring = (ring - ring.mean(axis=0)) @ turn.T * size + centre[:2]
        return (ring[::-1] if rng.random() < 0.5 else ring).tolist()

    low = float(rng.uniform(-2, 1))
    body = {"footprint": place(shell), "z_min": low, "z_max": low + float(rng.uniform(1, 5))}
    if holes:
        body["holes"] = [place(hole) for hole in holes]
    return {"prism": body}


def prism_world(obstacles, margin=0.0, size=10.0):
    return world_from_data(
        {
            "bounds": {"min": [-size] * 3, "max": [size] * 3},
            "start": [-size] * 3,
            "goal": [size] * 3,
            "safety_margin": margin,
            "obstacles": obstacles,
        }
    )


def reference_distances(world, points):
    """(N, P) signed distances by shapely: boundary distance, signed by containment."""
    p = world.prisms
    out = np.empty((len(points), len(p)))
    for m, (shell, holes) in enumerate(zip(p.shells, p.holes)):
        polygon = shapely.Polygon(shell, holes)
        xy = shapely.points(points[:, :2])
        horizontal = shapely.distance(polygon.boundary, xy)
        horizontal = np.where(shapely.contains(polygon, xy), -horizontal, horizontal)
        mid, half = 0.5 * (p.z_min[m] + p.z_max[m]), 0.5 * (p.z_max[m] - p.z_min[m])
        vertical = np.abs(points[:, 2] - mid) - half
        r, v = np.maximum(horizontal, 0), np.maximum(vertical, 0)
        out[:, m] = np.hypot(r, v) + np.minimum(np.maximum(horizontal, vertical), 0)
    return out


def dense_verdicts(world, a, b, samples=801):
    """(collides, certain) per segment by sampling the reference distance densely: the true
    minimum lies within spacing/2 of the sampled one (the distance is 1-Lipschitz)."""
    t = np.linspace(0.0, 1.0, samples)
    points = (a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]).reshape(-1, 3)
    least = reference_distances(world, points).min(axis=1).reshape(len(a), samples).min(axis=1)
    spacing = np.linalg.norm(b - a, axis=1) / (samples - 1)
    collides = least < world.margin - 1e-7
    return collides, collides | (least > world.margin + spacing / 2 + 1e-9)


def random_prism_world(rng, count, margin):
    centres = rng.uniform(-6, 6, (count, 3))
    obstacles = [random_prism(rng, k % 5, centres[k]) for k in range(count)]
    return prism_world(obstacles, margin)


@pytest.mark.parametrize("seed", range(8))
def test_segments_match_the_dense_reference(seed):
    rng = np.random.default_rng(4000 + seed)
    world = random_prism_world(rng, 5, margin=[0.0, 0.3, 1.0, 2.0, 0.05][seed % 5])
    a = rng.uniform(-8, 8, (100, 3))
    b = a + rng.normal(0, 3.0, (100, 3))
    b[:20] = a[:20] + rng.normal(0, 0.2, (20, 3))  # short ones too
    exact = ~geometry.segments_free(world, a, b)
    truth, certain = dense_verdicts(world, a, b)
    assert certain.mean() > 0.9
    assert np.array_equal(exact[certain], truth[certain]), np.flatnonzero(
        certain & (exact != truth)
    )
    assert 0 < exact.sum() < len(a)
    # Pair by pair as the broad phase and certificate would ask: the same answers.
    checker = world.segment_checker
    ends = geometry.signed_distances(world, a), geometry.signed_distances(world, b)
    assert np.array_equal(~checker.free(a, b, *ends), exact)
    assert np.array_equal(checker.collide_each(a, b).any(axis=1), exact)


@pytest.mark.parametrize("seed", range(4))
def test_distances_and_nearest_points_match_the_reference(seed):
    rng = np.random.default_rng(5000 + seed)
    world = random_prism_world(rng, 6, margin=0.0)
    points = rng.uniform(-9, 9, (500, 3))
    exact = geometry.signed_distances(world, points)
    assert np.allclose(exact, reference_distances(world, points), rtol=0, atol=1e-9)
    assert (exact < 0).any()
    nearest, distance = geometry.nearest_surface_points(world, points)
    assert np.array_equal(distance, exact)
    assert np.allclose(np.linalg.norm(nearest - points[:, None], axis=-1), np.abs(distance))
    for m in range(distance.shape[1]):
        on_surface = reference_distances(world, nearest[:, m])[:, m]
        assert np.allclose(on_surface, 0.0, atol=1e-9)
    # The normals: point − sd·normal is the nearest point (what the APF pushes along).
    every = np.arange(distance.shape[1])
    for k in range(0, len(points), 25):
        normals = world.point_field.normals(points[k], every)
        assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
        assert np.allclose(points[k] - distance[k][:, None] * normals, nearest[k], atol=1e-9)
        some = every[k % 2 :: 2]
        assert np.array_equal(world.point_field.normals(points[k], some), normals[some])


def test_mixed_kinds_keep_their_order_and_answers():
    rng = np.random.default_rng(11)
    prisms = [random_prism(rng, k, rng.uniform(-5, 5, 3)) for k in range(5)]
    sphere = {"sphere": {"center": [7, 7, 7], "radius": 1.0}}
    box = {"box": {"min": [-8, 6, -8], "max": [-6, 8, -6]}}
    mixed = prism_world([sphere, *prisms, box], margin=0.2)
    alone = prism_world(prisms, margin=0.2)
    points = rng.uniform(-9, 9, (200, 3))
    distances = geometry.signed_distances(mixed, points)
    assert np.array_equal(distances[:, 2:], geometry.signed_distances(alone, points))
    normals = mixed.point_field.normals(points[0], np.arange(7))
    assert np.array_equal(normals[2:], alone.point_field.normals(points[0], np.arange(5)))
    a, b = rng.uniform(-9, 9, (300, 3)), rng.uniform(-9, 9, (300, 3))
    each = mixed.segment_checker.collide_each(a, b)
    assert np.array_equal(each[:, 2:], alone.segment_checker.collide_each(a, b))


# A unit square prism, 0..2 in z, for the cases by construction.
SQUARE = {"prism": {"footprint": [[0, 0], [1, 0], [1, 1], [0, 1]], "z_min": 0.0, "z_max": 2.0}}


@pytest.mark.parametrize("margin", [0.0, 0.3])
@pytest.mark.parametrize("nudge, collides", [(1e-6, False), (-1e-6, True)])
def test_grazing_walls_edges_and_corners(margin, nudge, collides):
    world = prism_world([SQUARE], margin)
    r = margin + nudge
    diagonal = r / np.sqrt(2)
    cases = [
        ([-3, -r, 1], [3, -r, 1]),  # along a wall
        ([0.5, 0.5, 2 + r], [0.7, 0.3, 2 + r]),  # over the roof
        ([-3, 5 + 2 * diagonal, 1], [5 + 2 * diagonal, -3, 1]),  # past a vertical edge
        ([0.5, -diagonal, 2 + diagonal + 5], [0.5, -diagonal, 2 + diagonal]),  # onto a roof edge
        ([1 + r / np.sqrt(3)] * 2 + [2 + r / np.sqrt(3)], [3, 3, 3]),  # ends at a corner
    ]
    for a, b in cases:
        free = geometry.segment_free(world, np.array(a, float), np.array(b, float))
        assert free != collides, (margin, nudge, a, b)


def test_courtyard_segments_and_through_walls():
    ring, holes = COURTYARD
    world = prism_world([{"prism": {"footprint": ring, "holes": holes, "z_min": 0, "z_max": 3}}])
    inside = np.array([[0.8, 0.8, 1.0], [1.2, 1.2, 2.0]])
    assert geometry.segments_free(world, inside[:1], inside[1:]).all()  # in the courtyard
    assert not geometry.segment_free(world, np.array([-1, 1, 1.0]), np.array([1, 1, 1.0]))
    # Through a wall, far from every edge: only the crossing test sees it.
    assert not geometry.segment_free(world, np.array([-1, 0.3, 1.5]), np.array([3, 0.3, 1.5]))
    # Down into the courtyard from above, and out through the roof.
    assert geometry.segment_free(world, np.array([1, 1, 5.0]), np.array([1, 1, 0.5]))
    assert not geometry.segment_free(world, np.array([0.3, 0.3, 5.0]), np.array([0.3, 0.3, 1]))


@pytest.mark.parametrize("margin", [0.0, 0.2])
def test_segments_through_vertices_only(margin):
    # Through a convex vertex in, a reflex vertex out: no proper crossing, midpoint outside.
    l_shape = [[2, 2], [8, 2], [8, 4], [4, 4], [4, 8], [2, 8]]
    world = prism_world([{"prism": {"footprint": l_shape, "z_min": 0, "z_max": 5}}], margin)
    assert not geometry.segment_free(world, np.array([1, 1, 2.0]), np.array([9, 9, 2.0]))
    # Along a wall from vertex to vertex, outside: touches only.
    along = geometry.segment_free(world, np.array([2, 1, 2.0]), np.array([2, 9, 2.0]))
    assert along == (margin == 0.0)


def test_round_trip_keeps_the_prisms():
    rng = np.random.default_rng(3)
    world = prism_world([random_prism(rng, 3, np.zeros(3))])
    again = world_from_data(world.to_dict())
    assert again.digest == world.digest
    assert np.array_equal(again.prisms.holes[0][0], world.prisms.holes[0][0])


PRISM_REJECTIONS = [
    ({"footprint": [[0, 0], [1, 0]]}, "obstacles[0].prism.footprint: has 2 vertices"),
    ({"footprint": [[0, 0], [1, 0], [2, 0]]}, "obstacles[0].prism.footprint: encloses no area"),
    (
        {"footprint": [[0, 0], [1, 1], [1, 0], [0, 1]]},
        "obstacles[0].prism.footprint: crosses itself",
    ),
    (
        {"holes": [[[5, 5], [6, 5], [6, 6]]]},
        "obstacles[0].prism.holes[0]: lies outside its footprint",
    ),
    (
        {"holes": [[[1, 1], [3, 1], [3, 3], [1, 3]]]},
        "obstacles[0].prism.holes[0]: crosses its footprint's outline",
    ),
    (
        {"holes": [[[0.2, 0.2], [1, 0.2], [1, 1]], [[0.5, 0.3], [1.5, 0.3], [1.5, 1.5]]]},
        "obstacles[0].prism.holes: do not form a valid polygon",
    ),
    ({"z_min": 3, "z_max": 3}, "obstacles[0].prism.z_max: must exceed z_min (3 <= 3)"),
    ({"footprint": [[0, 0], [1, "a"], [1, 1]]}, "obstacles[0].prism.footprint[1][1]: must be a"),
    ({"height": 3}, "obstacles[0].prism.height: unknown key"),
    ({"footprint": [[0, 0, 0], [1, 0], [1, 1]]}, "footprint[0]: must have 2 numbers, got 3"),
]


@pytest.mark.parametrize("change, message", PRISM_REJECTIONS)
def test_bad_prisms_are_one_line(change, message):
    body = {"footprint": [[0, 0], [2, 0], [2, 2], [0, 2]], "z_min": 0, "z_max": 2, **change}
    with pytest.raises(InputError) as caught:
        prism_world([{"prism": body}])
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_closed_rings_and_repeated_vertices_are_accepted():
    ring = [[0, 0], [2, 0], [2, 0], [2, 2], [0, 2], [0, 0]]
    world = prism_world([{"prism": {"footprint": ring, "z_min": 0, "z_max": 2}}])
    assert len(world.prisms.shells[0]) == 4


@pytest.mark.parametrize("margin", [0.0, 0.5, 1.0])
def test_lattice_segments_on_rectilinear_prisms(margin):
    # Integer ends on integer footprints: segments through vertices, along walls and over
    # roofs at their height, the degenerate cases random segments never hit.
    rng = np.random.default_rng(int(margin * 10))
    shapes = [
        [[0, 0], [4, 0], [4, 2], [2, 2], [2, 4], [0, 4]],
        [[-5, -5], [-1, -5], [-1, -1], [-2, -1], [-2, -4], [-4, -4], [-4, -1], [-5, -1]],
    ]
    obstacles = [{"prism": {"footprint": shape, "z_min": 0, "z_max": 3}} for shape in shapes]
    obstacles.append(
        {
            "prism": {
                "footprint": [[2, -6], [7, -6], [7, -1], [2, -1]],
                "holes": [[[3, -5], [6, -5], [6, -2], [3, -2]]],
                "z_min": -2,
                "z_max": 2,
            }
        }
    )
    world = prism_world(obstacles, margin)
    a = rng.integers(-7, 8, (300, 3)).astype(float)
    b = rng.integers(-7, 8, (300, 3)).astype(float)
    exact = ~geometry.segments_free(world, a, b)
    truth, certain = dense_verdicts(world, a, b)
    assert certain.mean() > 0.8
    assert np.array_equal(exact[certain], truth[certain]), np.flatnonzero(
        certain & (exact != truth)
    )


def reference_clearance(world, path, spacing=0.05):
    """Least reference distance less the margin along a polyline (dense points, shapely)."""
    worst = np.inf
    for a, b in zip(path[:-1], path[1:]):
        count = max(2, int(np.ceil(np.linalg.norm(b - a) / spacing)) + 1)
        points = a + np.linspace(0, 1, count)[:, None] * (b - a)
        worst = min(worst, float(reference_distances(world, points).min()) - world.margin)
    return worst


@pytest.mark.parametrize("preset", ["baifr", "bi-rrt-star"])
def test_planned_paths_through_the_bundled_block_keep_the_margin(preset):
    from pathlib import Path

    from uavplan.planning.planner import Setup, plan
    from uavplan.planning.presets import PlannerParameters, get_preset
    from uavplan.planning.problem import Budget
    from uavplan.postprocess import postprocess
    from uavplan.world import load_world

    world = load_world(Path(__file__).parent.parent / "envs" / "prisms" / "blocks.yaml")
    chosen = get_preset(preset)
    result, _ = plan(
        world,
        chosen,
        PlannerParameters(),
        Budget(1500, first_solution=True),
        0,
        Setup.for_preset(chosen),
    )
    assert result.path is not None
    done = postprocess(world, result.path)
    for stage in (result.path, done.pruned_path, done.smoothed_path, done.waypoints):
        assert reference_clearance(world, stage) >= -1e-7


def test_plot_draws_footprints_and_prisms(tmp_path):
    from uavplan.plot import _footprint_path, _prism_faces, plot_result

    world = prism_world(
        [{"prism": {"footprint": COURTYARD[0], "holes": COURTYARD[1], "z_min": 0, "z_max": 2}}]
    )
    target = plot_result(world, None, tmp_path / "all.png", view="all")
    assert target.read_bytes().startswith(b"\x89PNG")
    shell, holes = world.prisms.shells[0], world.prisms.holes[0]
    # The courtyard stays empty in the top view: the shell counter-clockwise, the hole
    # clockwise (either fill rule leaves it out); the floor and roof are triangles of the
    # footprint's area (4 − 0.64 m² each).
    path = _footprint_path(shell, holes)
    rings = [ring[:-1] for ring in path.to_polygons(closed_only=False)]
    signs = [np.sign(shapely.Polygon(ring).exterior.is_ccw - 0.5) for ring in rings]
    assert signs == [1, -1]
    faces = _prism_faces(shell, holes, 0.0, 2.0)
    assert len(faces) == 8 + sum(1 for f in faces[8:])  # 8 walls, then the caps
    roof = [f for f in faces[8:] if f[0, 2] == 2.0]
    area = sum(shapely.Polygon(f[:, :2]).area for f in roof)
    assert area == pytest.approx(4 - 0.64)

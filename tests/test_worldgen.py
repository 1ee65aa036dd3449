"""Generated worlds (issue 10): valid by the loader, reproducible by (kind, seed), straight
line blocked, solvable by the grid check, and the grid check itself able to say no."""

from __future__ import annotations

import numpy as np
import pytest
from support import dense_path_clearance
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.errors import InputError
from uavplan.geometry import segment_free
from uavplan.world import load_world, world_from_data
from uavplan.worldgen import KINDS, generate_world, grid_connects

SEEDS = range(6)
runner = CliRunner()


def same_world(a, b):
    for name in ("bounds_min", "bounds_max", "start", "goal"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert a.margin == b.margin
    assert np.array_equal(a.spheres.centers, b.spheres.centers)
    assert np.array_equal(a.spheres.radii, b.spheres.radii)
    for name in ("centers", "radii", "z_min", "z_max"):
        assert np.array_equal(getattr(a.cylinders, name), getattr(b.cylinders, name))
    assert np.array_equal(a.boxes.mins, b.boxes.mins)
    assert np.array_equal(a.boxes.maxs, b.boxes.maxs)
    assert len(a.prisms) == len(b.prisms)
    for ring_a, ring_b in zip(a.prisms.shells, b.prisms.shells):
        assert np.array_equal(ring_a, ring_b)
    assert np.array_equal(a.prisms.z_max, b.prisms.z_max)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_generated_worlds_are_valid_blocked_solvable_and_reproducible(kind, tmp_path):
    texts = set()
    for seed in SEEDS:
        generated = generate_world(kind, seed)
        world = generated.world
        assert generated.text.startswith(f"# Generated world: kind {kind}, seed {seed} ")
        # The text is a world file that loads to the very world returned.
        path = tmp_path / f"{kind}-{seed}.yaml"
        path.write_text(generated.text)
        same_world(load_world(path), world)
        assert world.name == f"{kind}-{seed}"
        assert not segment_free(world, world.start, world.goal)
        # The straight line really is blocked, by point distances alone.
        line = np.vstack([world.start, world.goal])
        assert dense_path_clearance(world, line, spacing=1e-3 * world.scale) < 0
        assert grid_connects(world, KINDS[kind].cell)
        # The same kind and seed, the same world, byte for byte.
        assert generate_world(kind, seed).text == generated.text
        texts.add(generated.text.split("\n", 2)[2])
    assert len(texts) == len(SEEDS)  # other seeds, other worlds


def test_kinds_differ_in_scale_and_seeds_never_collide_across_kinds():
    scales = {kind: generate_world(kind, 1).world.scale for kind in KINDS}
    assert scales["paper"] == pytest.approx(10.0)
    assert scales["city"] > 200 and 20 < scales["forest"] < 50
    assert generate_world("paper", 3).world.start.tolist() == [0.0, 0.0, 2.0]
    assert generate_world("paper", 3).world.goal.tolist() == [10.0, 10.0, 5.0]


def test_an_unlucky_draw_is_redrawn_from_the_seed_not_dropped():
    attempts = {seed: generate_world("paper", seed).attempts for seed in range(12)}
    redrawn = [seed for seed, count in attempts.items() if count > 1]
    assert redrawn, attempts  # some first draws fail (line clear or an end not free)
    for seed in redrawn:
        assert generate_world("paper", seed).attempts == attempts[seed]


def test_the_grid_check_refuses_a_sealed_wall_and_finds_a_window():
    def walled(*boxes):
        return world_from_data(
            {
                "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
                "start": [0, 5, 5],
                "goal": [10, 5, 5],
                "obstacles": [{"box": {"min": low, "max": high}} for low, high in boxes],
            }
        )

    assert not grid_connects(walled(([4.8, 0, 0], [5.2, 10, 10])), 0.2)
    # The same wall with a 0.6 m window (four boxes around it) is passable.
    window = [
        ([4.8, 0, 0], [5.2, 10, 2.0]),
        ([4.8, 0, 2.6], [5.2, 10, 10]),
        ([4.8, 0, 2.0], [5.2, 2.0, 2.6]),
        ([4.8, 2.6, 2.0], [5.2, 10, 2.6]),
    ]
    assert grid_connects(walled(*window), 0.2)
    # A window narrower than the margin demands is not.
    narrow = world_from_data({**walled(*window).to_dict(), "safety_margin": 0.35})
    assert not grid_connects(narrow, 0.2)


def test_unknown_kind_and_negative_seed_are_input_errors():
    with pytest.raises(InputError, match="unknown world kind"):
        generate_world("moon", 1)
    with pytest.raises(InputError, match="--seed"):
        generate_world("paper", -1)


def test_cli_writes_the_file_atomically_or_prints_it(tmp_path):
    target = tmp_path / "w.yaml"
    result = runner.invoke(app, ["world", "generate", "passage", "--seed", "7", "-o", str(target)])
    assert result.exit_code == 0, result.output
    assert target.read_text() == generate_world("passage", 7).text
    assert [p.name for p in tmp_path.iterdir()] == ["w.yaml"]  # no temporary left behind
    printed = runner.invoke(app, ["world", "generate", "passage", "--seed", "7"])
    assert printed.exit_code == 0 and printed.stdout == target.read_text()
    bad = runner.invoke(app, ["world", "generate", "moon", "--seed", "7"])
    assert bad.exit_code == 2 and "unknown world kind" in bad.output
    unwritable = runner.invoke(
        app, ["world", "generate", "city", "--seed", "1", "-o", str(tmp_path / "no" / "w.yaml")]
    )
    assert unwritable.exit_code == 2 and "cannot write" in unwritable.output


def test_building_worlds_have_rotated_non_convex_courtyard_and_too_tall_buildings():
    import shapely

    shapes = {"rotated": 0, "non-convex": 0, "courtyard": 0, "above the ceiling": 0}
    for seed in SEEDS:
        world = generate_world("buildings", seed).world
        p = world.prisms
        assert len(p) >= 16 and world.margin == 2.0
        for shell, holes, top in zip(p.shells, p.holes, p.z_max):
            edges = np.diff(np.vstack([shell, shell[:1]]), axis=0)
            if np.all(np.min(np.abs(edges), axis=1) > 1e-6):  # no edge along x or y
                shapes["rotated"] += 1
            polygon = shapely.Polygon(shell)
            if polygon.convex_hull.area > polygon.area * (1 + 1e-6):
                shapes["non-convex"] += 1
            shapes["courtyard"] += len(holes) > 0
            shapes["above the ceiling"] += top > world.bounds_max[2]
        # Streets narrower than blocks: between footprints side by side along x (their y
        # ranges overlap), the typical gap is less than the typical footprint's width.
        low, high = p.xy_low, p.xy_high
        gaps, widths = [], high[:, 0] - low[:, 0]
        for i in range(len(p)):
            overlap = np.minimum(high[i, 1], high[:, 1]) - np.maximum(low[i, 1], low[:, 1])
            right = np.flatnonzero((low[:, 0] > high[i, 0]) & (overlap > 10))
            if len(right):
                gaps.append(low[right, 0].min() - high[i, 0])
        assert gaps and np.median(gaps) < np.median(widths)
    assert all(count > 0 for count in shapes.values()), shapes

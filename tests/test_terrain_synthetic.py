"""The synthetic ground (``terrain: {synthetic: ...}``) and the ``terrain`` world kind: the
surface is rebuilt from the file alone, its digest follows its content, bad fields are one line,
and the kind's worlds cross a ridge above the ceiling through a pass."""

from __future__ import annotations

import math

import numpy as np
import pytest
from terrain_reference import reference_lowest

from uavplan.errors import InputError
from uavplan.fields import Where
from uavplan.run import RunSettings, plan_mission
from uavplan.settings import RunChoices
from uavplan.terrain import synthetic_surface
from uavplan.world import world_from_data
from uavplan.worldgen import generate_world

SURFACE = {
    "cell": 20.0,
    "ridges": [
        {
            "through": [500.0, 500.0],
            "angle_deg": 90.0,
            "height": 300.0,
            "width": 80.0,
            "passes": [{"offset": 100.0, "depth": 0.7, "width": 90.0}],
        }
    ],
    "waves": [{"amplitude": 5.0, "wavelength": 400.0, "angle_deg": 30.0, "phase": 1.0}],
}


def world_data(surface=SURFACE, **changes):
    return {
        "bounds": {"min": [0, 0, -10], "max": [1000, 1000, 250]},
        "start": [50, 500, 0],
        "goal": [950, 500, 0],
        "terrain": {"synthetic": surface},
        "terrain_clearance": 15.0,
        "start_agl": 30.0,
        "goal_agl": 30.0,
        **changes,
    }


def test_the_surface_is_its_formula_sampled_on_the_grid():
    world = world_from_data(world_data())
    terrain = world.terrain
    ny, nx = terrain.shape
    # The grid covers the bounds with one cell to spare, at the given cell or finer.
    assert terrain.x0 < 0 and terrain.x0 + (nx - 1) * terrain.dx > 1000
    assert terrain.dx <= 20.0 and terrain.dy <= 20.0
    # The nodes are the formula (to the millimetre): the ridge's crest, the pass's notch.
    surface = synthetic_surface(SURFACE, Where("test"))
    xs = terrain.x0 + terrain.dx * np.arange(nx)
    ys = terrain.y0 + terrain.dy * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys)
    assert np.abs(terrain.heights - surface.heights(gx, gy)).max() <= 5e-4
    crest = terrain.ground(np.array([[500.0, 900.0], [500.0, 600.0]]))
    assert crest[0] == pytest.approx(300.0, abs=6.0) and crest[1] < 0.4 * 300.0 + 6.0
    # No origin needed (the ground is in the local frame); start and goal sit above it.
    assert world.origin is None
    assert world.terrain.height_above(world.start[None])[0] == pytest.approx(30.0)


def test_the_world_rebuilds_from_its_data_and_the_digest_follows_the_ground():
    world = world_from_data(world_data())
    again = world_from_data(world.to_dict())
    assert np.array_equal(again.terrain.heights, world.terrain.heights)
    assert again.digest == world.digest
    higher = {**SURFACE, "ridges": [{**SURFACE["ridges"][0], "height": 300.5}]}
    assert world_from_data(world_data(higher)).digest != world.digest
    wavier = {**SURFACE, "waves": []}
    assert world_from_data(world_data(wavier)).digest != world.digest


@pytest.mark.parametrize(
    "change, expected",
    [
        ({"cell": 0}, "terrain.synthetic.cell: must be positive"),
        ({"cell": 0.1}, "terrain.synthetic: cell 0.1 m makes"),
        ({"hills": []}, "terrain.synthetic.hills: unknown key"),
        (
            {
                "ridges": [
                    {**SURFACE["ridges"][0], "passes": [{"offset": 0, "depth": 1.5, "width": 9}]}
                ]
            },
            "terrain.synthetic.ridges[0].passes[0].depth: must be within 0 and 1",
        ),
        ({"ridges": [{"through": [0, 0]}]}, "terrain.synthetic.ridges[0].angle_deg: missing"),
        ({"waves": [{**SURFACE["waves"][0], "wavelength": -1}]}, "wavelength: must be positive"),
    ],
)
def test_bad_synthetic_fields_are_one_line(change, expected):
    with pytest.raises(InputError, match=expected.replace("[", r"\[").replace("]", r"\]")) as error:
        world_from_data(world_data({**SURFACE, **change}), source="w.yaml")
    assert "\n" not in str(error.value)


def test_a_file_and_a_synthetic_ground_together_are_refused():
    data = world_data()
    data["terrain"] = {"synthetic": SURFACE, "file": "x.hgt"}
    with pytest.raises(InputError, match="terrain.file: unknown key"):
        world_from_data(data, source="w.yaml")


# ----------------------------------------------------------------------------------------------
# The terrain kind

SEEDS = range(16)


def _crest_above_ceiling(world) -> list[float]:
    """Per ridge, the fraction of its crest line inside the bounds whose ground is above the
    ceiling."""
    surface = synthetic_surface(world.terrain_spec["synthetic"], Where("test"))
    fractions = []
    for ridge in surface.ridges:
        angle = math.radians(ridge.angle_deg)
        t = np.linspace(-2 * world.scale, 2 * world.scale, 4001)
        xy = np.column_stack(
            [ridge.through[0] + t * math.cos(angle), ridge.through[1] + t * math.sin(angle)]
        )
        inside = np.all((xy >= world.bounds_min[:2]) & (xy <= world.bounds_max[:2]), axis=1)
        ground = world.terrain.ground(xy[inside])
        fractions.append(float((ground > world.bounds_max[2]).mean()))
    return fractions


def test_terrain_worlds_cross_a_ridge_above_the_ceiling_from_above_the_clearance():
    for seed in SEEDS:
        world = generate_world("terrain", seed).world
        terrain = world.terrain
        heights = terrain.height_above(np.vstack([world.start, world.goal]))
        assert (heights >= terrain.clearance + 10.0 - 1e-9).all(), seed
        fractions = _crest_above_ceiling(world)
        assert 1 <= len(fractions) <= 2 and min(fractions) >= 0.6, (seed, fractions)
        # At least one crest point is below the ceiling by more than the clearance: a pass.
        assert min(fractions) < 0.97
        # Start and goal on either side of every ridge (the crest line separates them).
        surface = synthetic_surface(world.terrain_spec["synthetic"], Where("test"))
        for ridge in surface.ridges:
            angle = math.radians(ridge.angle_deg)
            normal = np.array([-math.sin(angle), math.cos(angle)])
            sides = [(p[:2] - ridge.through) @ normal for p in (world.start, world.goal)]
            assert sides[0] * sides[1] < 0, seed


def test_terrain_worlds_differ_by_seed_and_repeat_by_seed():
    digests = {generate_world("terrain", seed).world.digest for seed in SEEDS}
    assert len(digests) == len(SEEDS)
    assert generate_world("terrain", 3).text == generate_world("terrain", 3).text


@pytest.mark.parametrize("planner", ["baifr", "bi-rrt-star"])
def test_the_planners_find_the_pass_on_most_seeds_in_a_small_budget(planner):
    solved = 0
    seeds = range(8)
    for seed in seeds:
        world = generate_world("terrain", seed).world
        choices = RunChoices(planner=planner, seed=seed, iterations=1500, first_solution=True)
        run = plan_mission(world, RunSettings.resolve(overrides=choices))
        if not run.solved:
            continue
        solved += 1
        s = run.stages
        for path in (s.raw_path, s.pruned_path, s.smoothed_path, s.waypoints):
            lowest = reference_lowest(world.terrain, path[:-1], path[1:])
            assert (lowest >= world.terrain.clearance - 1e-9 * world.scale).all(), seed
        # The path stays under the ceiling, so it went through a pass, not over a crest.
        assert s.raw_path[:, 2].max() <= world.bounds_max[2]
    assert solved >= len(seeds) - 1, solved

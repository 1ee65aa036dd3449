"""The terrain: DEM files read and resampled into the local frame, and the exact clearance
test along segments against an independent dense check."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pymap3d
import pytest
import yaml
from terrain_reference import (
    RIDGE_WORLD,
    random_segments,
    random_terrain,
    reference_lowest,
    world_scale,
    write_ridge_tile,
)
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.errors import InputError
from uavplan.geometry import points_free, segments_free, signed_distance
from uavplan.mission.geo import enu_to_geodetic
from uavplan.mission.items import Home
from uavplan.planning.middle import choose_middle_point
from uavplan.run import RunSettings, plan_mission
from uavplan.settings import RunChoices
from uavplan.terrain import HGT_VOID, LocalFrame, Terrain, local_terrain, read_dem
from uavplan.world import load_world, world_from_data

BAND = 1e-9


# ----------------------------------------------------------------------------------------------
# The segment test


def _random_cases(first_seed: int, count: int = 80):
    """(terrain, a, b) of 120 random segments over each of ``count`` random DEMs."""
    for seed in range(first_seed, first_seed + count):
        rng = np.random.default_rng(seed)
        terrain = random_terrain(rng)
        yield (terrain, *random_segments(rng, terrain, 120))


def test_lowest_heights_match_an_independent_dense_check():
    worst = 0.0
    for terrain, a, b in _random_cases(23_000):
        exact = terrain.lowest_heights(a, b)
        reference = reference_lowest(terrain, a, b)
        error = float(np.abs(exact - reference).max()) / world_scale(terrain)
        worst = max(worst, error)
    assert worst <= BAND


def test_clear_verdicts_agree_with_the_dense_check_outside_the_band():
    checked = 0
    for seed, (terrain, a, b) in enumerate(_random_cases(23_100)):
        scale = world_scale(terrain)
        clear = terrain.segments_clear(a, b, scale)
        margin = reference_lowest(terrain, a, b) - terrain.clearance
        decided = np.abs(margin) > BAND * scale
        assert np.array_equal(clear[decided], margin[decided] >= 0)
        checked += int(decided.sum())
        # Both verdicts occur, so the comparison means something.
        assert clear.any() or seed % 2
    assert checked > 9000


def test_the_minimum_inside_a_cell_is_found_not_only_at_cell_edges():
    # One saddle cell, ground 4uv (corners 0, 0, 0, 4).
    saddle = Terrain(x0=0.0, y0=0.0, dx=1.0, dy=1.0, heights=np.array([[0.0, 0.0], [0.0, 4.0]]))
    # Along the anti-diagonal the ground is 4t(1 - t), highest (1 m) in the middle: a level
    # segment at 1.5 m is 1.5 m above the ground at both ends and 0.5 m at its middle.
    a, b = np.array([[1.0, 0.0, 1.5]]), np.array([[0.0, 1.0, 1.5]])
    assert saddle.lowest_heights(a, b)[0] == pytest.approx(0.5, abs=1e-12)
    assert not saddle.segments_clear(a, b, 1.0)[0] or saddle.clearance < 0.5
    tall = Terrain(0.0, 0.0, 1.0, 1.0, saddle.heights, clearance=0.6)
    assert not tall.segments_clear(a, b, 1.0)[0]
    assert Terrain(0.0, 0.0, 1.0, 1.0, saddle.heights, clearance=0.4).segments_clear(a, b, 1.0)[0]
    # Along the main diagonal the ground is 4t², highest at the far end.
    a, b = np.array([[0.0, 0.0, 1.5]]), np.array([[1.0, 1.0, 1.5]])
    assert saddle.lowest_heights(a, b)[0] == pytest.approx(-2.5, abs=1e-12)
    # Over a hollow (-4t(1 - t) along the anti-diagonal) the least height is at the ends.
    hollow = Terrain(0.0, 0.0, 1.0, 1.0, np.array([[0.0, 0.0], [0.0, -4.0]]))
    a, b = np.array([[1.0, 0.0, 0.5]]), np.array([[0.0, 1.0, 0.5]])
    assert hollow.lowest_heights(a, b)[0] == pytest.approx(0.5, abs=1e-12)


def test_points_and_ground():
    rng = np.random.default_rng(23_200)
    terrain = random_terrain(rng)
    ny, nx = terrain.heights.shape
    nodes = np.array(
        [
            [terrain.x0 + i * terrain.dx, terrain.y0 + j * terrain.dy]
            for j in range(ny)
            for i in range(nx)
        ]
    )
    assert np.allclose(terrain.ground(nodes), terrain.heights.ravel(), atol=1e-9)
    points = np.column_stack([nodes, terrain.heights.ravel() + terrain.clearance])
    scale = world_scale(terrain)
    assert terrain.points_clear(points, scale).all()
    points[:, 2] -= 1e-6 * scale
    assert not terrain.points_clear(points, scale).any()
    assert np.allclose(terrain.vertical_clearance(points), -1e-6 * scale)


# ----------------------------------------------------------------------------------------------
# Reading DEMs


FRAME = LocalFrame(
    x_min=0.0, y_min=0.0, x_max=2000.0, y_max=1500.0, lat=36.5, lon=-84.2, alt_amsl=300.0
)


def _plane(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Integer heights linear in the post indices, so the bilinear DEM is this plane exactly."""
    return 200.0 + 2.0 * cols - 1.0 * rows


def write_hgt(path: Path, posts: int = 1201, voids: tuple[slice, slice] | None = None) -> Path:
    index = np.arange(posts)
    heights = _plane(index[:, None], index[None, :]).astype(">i2")
    if voids is not None:
        heights[voids] = HGT_VOID
    heights.tofile(path)
    return path


def _expected_ground(
    frame: LocalFrame, xy: np.ndarray, posts: int, north: float, west: float
) -> np.ndarray:
    lat, lon, _ = pymap3d.enu2geodetic(
        xy[:, 0], xy[:, 1], 0.0 * xy[:, 0], frame.lat, frame.lon, frame.alt_amsl
    )
    step = 1.0 / (posts - 1)
    return _plane((north - lat) / step, (lon - west) / step) - frame.alt_amsl


@pytest.mark.parametrize("posts", [1201, 3601])
def test_hgt_is_read_and_resampled_into_the_local_frame(tmp_path, posts):
    path = write_hgt(tmp_path / "N36W085.hgt", posts)
    dem = read_dem(path, "terrain.file")
    terrain = local_terrain(dem, FRAME, 20.0, False, "terrain.file")
    assert terrain.datum == "EGM96 geoid"
    assert terrain.dx == pytest.approx(np.cos(np.radians(36.5)) / (posts - 1) * 111_320.0, rel=0.05)
    xy = np.random.default_rng(23_300).uniform([0, 0], [2000, 1500], size=(200, 2))
    # The plane is bilinear in the posts, but the local grid is not aligned with them: the
    # resampled surface departs from the plane by the plane's curvature in x, y (tiny).
    assert np.allclose(
        terrain.ground(xy), _expected_ground(FRAME, xy, posts, 37.0, -85.0), atol=0.05
    )


def test_the_digest_of_a_dem_is_its_content(tmp_path):
    one = read_dem(write_hgt(tmp_path / "N36W085.hgt"), "terrain.file")
    other_dir = tmp_path / "other"
    other_dir.mkdir()
    same = read_dem(write_hgt(other_dir / "N36W085.hgt"), "terrain.file")
    changed = read_dem(write_hgt(tmp_path / "N36W084.hgt", voids=(slice(0, 1), slice(0, 1))), "t")
    assert one.sha256 == same.sha256 != changed.sha256


def test_npz_grid(tmp_path):
    rows, cols = np.mgrid[0:400, 0:500]
    step = 3.0 / 3600.0
    path = tmp_path / "grid.npz"
    np.savez(path, heights=_plane(rows, cols).astype(np.int16), north=36.6, west=-84.3, step=step)
    terrain = local_terrain(read_dem(path, "terrain.file"), FRAME, 0.0, False, "terrain.file")
    lat, lon, _ = pymap3d.enu2geodetic(1000.0, 700.0, 0.0, FRAME.lat, FRAME.lon, FRAME.alt_amsl)
    expected = _plane((36.6 - lat) / step, (lon + 84.3) / step) - FRAME.alt_amsl
    assert terrain.ground(np.array([[1000.0, 700.0]]))[0] == pytest.approx(expected, abs=0.05)


def _refusal(tmp_path, path: Path, frame: LocalFrame = FRAME, fill: bool = False) -> str:
    with pytest.raises(InputError) as caught:
        local_terrain(
            read_dem(path, "w.yaml: terrain.file"), frame, 10.0, fill, "w.yaml: terrain.file"
        )
    message = str(caught.value)
    assert "\n" not in message and message.startswith("w.yaml: terrain.file: ")
    return message


def test_a_truncated_hgt_is_one_line(tmp_path):
    path = write_hgt(tmp_path / "N36W085.hgt")
    path.write_bytes(path.read_bytes()[:-2])
    assert "truncated" in _refusal(tmp_path, path)


def test_an_hgt_with_a_bad_name_is_one_line(tmp_path):
    path = write_hgt(tmp_path / "tile.hgt")
    assert "south-west corner" in _refusal(tmp_path, path)


def test_a_dem_that_does_not_cover_the_bounds_is_one_line(tmp_path):
    path = write_hgt(tmp_path / "N36W086.hgt")  # 86W-85W: the bounds lie at 84.2W
    assert "does not cover the world's bounds" in _refusal(tmp_path, path)
    edge = LocalFrame(
        x_min=-500.0, y_min=0.0, x_max=500.0, y_max=100.0, lat=36.5, lon=-84.001, alt_amsl=0.0
    )
    assert "does not cover" in _refusal(tmp_path, write_hgt(tmp_path / "N36W085.hgt"), edge)


def test_voids_under_the_bounds_are_refused_or_filled(tmp_path):
    # Posts around (36.5N, 84.2W): row (37 - 36.5) * 1200 = 600, column 0.8 * 1200 = 960.
    path = write_hgt(tmp_path / "N36W085.hgt", voids=(slice(590, 600), slice(965, 975)))
    message = _refusal(tmp_path, path)
    assert "void posts under the world's bounds" in message and "voids: fill" in message
    terrain = local_terrain(read_dem(path, "t"), FRAME, 10.0, True, "t")
    assert terrain.voids_filled == 100
    assert np.isfinite(terrain.heights).all()
    # Voids away from the bounds are neither refused nor counted.
    far = write_hgt(tmp_path / "N36W084.hgt", voids=(slice(0, 50), slice(0, 50)))
    frame = LocalFrame(0.0, 0.0, 2000.0, 1500.0, 36.5, -83.2, 300.0)
    assert local_terrain(read_dem(far, "t"), frame, 10.0, False, "t").voids_filled == 0


def test_unknown_format_and_missing_file(tmp_path):
    (tmp_path / "dem.xyz").write_text("1 2 3")
    assert "unknown DEM format" in _refusal(tmp_path, tmp_path / "dem.xyz")
    with pytest.raises(InputError, match="no such file"):
        read_dem(tmp_path / "N00E000.hgt", "w.yaml: terrain.file")


# ----------------------------------------------------------------------------------------------
# GeoTIFF (the geo extra)


def _write_tiff(path: Path, crs, transform, heights: np.ndarray, nodata=None) -> Path:
    rasterio = pytest.importorskip("rasterio")
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=heights.shape[1],
        height=heights.shape[0],
        count=1,
        dtype="float32",
        crs=crs,
        transform=transform,
        nodata=nodata,
    ) as out:
        out.write(heights.astype("float32"), 1)
    return path


# rasterio.transform.from_origin itself warns of Affine * (rasterio 1.4).
@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_geotiff_in_geographic_and_projected_crs(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    from rasterio.transform import from_origin

    step = 1.0 / 3600.0
    rows, cols = np.mgrid[0:300, 0:400]
    heights = _plane(rows, cols)
    # Pixel centres: the first at (36.52N - step/2 ... ): the affine maps pixel corners.
    north, west = 36.52, -84.21
    path = _write_tiff(
        tmp_path / "dem.tif",
        "EPSG:4326",
        from_origin(west - step / 2, north + step / 2, step, step),
        heights,
    )
    frame = LocalFrame(0.0, 0.0, 500.0, 500.0, 36.5, -84.2, 300.0)
    terrain = local_terrain(read_dem(path, "t"), frame, 0.0, False, "t")
    lat, lon, _ = pymap3d.enu2geodetic(250.0, 250.0, 0.0, 36.5, -84.2, 300.0)
    expected = _plane((north - lat) / step, (lon - west) / step) - 300.0
    assert terrain.ground(np.array([[250.0, 250.0]]))[0] == pytest.approx(expected, abs=0.05)
    # The same area in UTM zone 16N (metres): a plane in easting and northing.
    from rasterio.warp import transform as warp

    (east,), (northing,) = warp("EPSG:4326", "EPSG:32616", [-84.2], [36.5])
    utm = _write_tiff(
        tmp_path / "utm.tif",
        "EPSG:32616",
        from_origin(east - 300, northing + 800, 10.0, 10.0),
        np.full((120, 120), 512.0),
    )
    terrain = local_terrain(read_dem(utm, "t"), frame, 0.0, False, "t")
    assert "EPSG:32616" in terrain.datum
    assert np.allclose(terrain.heights, 212.0)
    bare = _write_tiff(tmp_path / "bare.tif", None, from_origin(10, 10, 1, 1), heights)
    assert "no coordinate reference system" in _refusal(tmp_path, bare, frame)
    assert rasterio  # imported for the skip


# rasterio.transform.from_origin itself warns of Affine * (rasterio 1.4).
@pytest.mark.filterwarnings("ignore::PendingDeprecationWarning")
def test_geotiff_nodata_is_a_void(tmp_path):
    pytest.importorskip("rasterio")
    from rasterio.transform import from_origin

    step = 1.0 / 3600.0
    heights = np.full((300, 400), 500.0)
    heights[60:70, 40:50] = -9999.0
    path = _write_tiff(
        tmp_path / "dem.tif",
        "EPSG:4326",
        from_origin(-84.21, 36.52, step, step),
        heights,
        nodata=-9999.0,
    )
    frame = LocalFrame(0.0, 0.0, 500.0, 500.0, 36.5, -84.2, 300.0)
    assert "void posts" in _refusal(tmp_path, path, frame)


# ----------------------------------------------------------------------------------------------
# Terrain in a world


@pytest.fixture
def ridge(tmp_path) -> Path:
    write_ridge_tile(tmp_path / "N36W085.hgt")
    world = tmp_path / "ridge.yaml"
    world.write_text(RIDGE_WORLD)
    return world


def test_a_world_on_terrain(ridge):
    world = load_world(ridge)
    terrain = world.terrain
    assert terrain is not None and terrain.clearance == 20.0
    assert world.start[2] == pytest.approx(terrain.ground(world.start[None, :2])[0] + 30.0)
    assert 200.0 < terrain.highest < 301.0  # the crest: 250 m, and the plain's waves, 50 m
    # The ground is a surface for every test: below it nothing is free.
    crest = np.array([[900.0, 500.0, 100.0], [900.0, 500.0, 340.0]])
    assert points_free(world, crest).tolist() == [False, True]
    assert not segments_free(world, world.start[None], world.goal[None])[0]
    high = np.array([[100.0, 500.0, 340.0]]), np.array([[1900.0, 500.0, 340.0]])
    assert segments_free(world, *high)[0]
    # The ground counts in the signed distance (a vertical bound, exact in sign).
    assert signed_distance(world, crest)[0] < 0 < signed_distance(world, crest)[1]
    # Its round trip through the world-file format, and its digest.
    again = world_from_data(world.to_dict(), source=str(ridge))
    assert again.digest == world.digest
    assert np.array_equal(again.terrain.heights, terrain.heights)


def test_the_digest_covers_the_dem_content(ridge, tmp_path):
    digest = load_world(ridge).digest
    moved = tmp_path / "moved"
    moved.mkdir()
    write_ridge_tile(moved / "N36W085.hgt")
    (moved / "ridge.yaml").write_text(RIDGE_WORLD)
    assert load_world(moved / "ridge.yaml").digest == digest
    write_ridge_tile(moved / "N36W085.hgt", voids=(slice(0, 2), slice(0, 2)))
    assert load_world(moved / "ridge.yaml").digest != digest


def _stage_lowest(world, path: np.ndarray) -> float:
    return float(reference_lowest(world.terrain, path[:-1], path[1:]).min())


@pytest.mark.parametrize("planner", ["baifr", "bi-rrt-star"])
def test_every_output_stage_keeps_the_clearance(ridge, planner):
    world = load_world(ridge)
    band = 1e-9 * world.scale
    for seed in range(2):
        settings = RunSettings.resolve(
            overrides=RunChoices(planner=planner, seed=seed, iterations=300, time_s=60.0)
        )
        run = plan_mission(world, settings)
        assert run.solved and run.stages is not None
        stages = run.stages
        for path in (stages.raw_path, stages.pruned_path, stages.smoothed_path, stages.waypoints):
            assert _stage_lowest(world, path) >= world.terrain.clearance - band


def test_the_middle_point_keeps_above_the_ground(ridge):
    world = load_world(ridge)
    point, note = choose_middle_point(world, 0.05 * world.scale)
    assert point is not None, note
    assert world.terrain.height_above(point[None])[0] >= world.terrain.clearance


def _plan_fails(world: Path) -> str:
    result = CliRunner().invoke(app, ["plan", str(world), "-n", "10"])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.output, result.output
    return lines[0]


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"start_agl": 5}, "start: (100, 500, "),
        ({"goal_agl": -3}, "lies below the ground"),
        ({"start_agl": 19.0}, "19 m above the ground (at z = "),
        ({"terrain": {"file": "N36W085.hgt", "voids": "maybe"}}, "terrain.voids: must be one of"),
        ({"terrain": {"file": "N36W085.hgt", "colour": 1}}, "terrain.colour: unknown key"),
        ({"terrain": {"file": "missing.hgt"}}, "no such file"),
        ({"terrain": {"file": "dem.txt"}}, "unknown DEM format"),
        ({"terrain_clearance": -1}, "terrain_clearance: must not be negative"),
        ({"origin": None}, "needs the world's origin"),
        ({"terrain": None}, "terrain_clearance: needs a terrain"),
        ({"bounds": {"min": [0, 0, -100], "max": [200000, 1000, 500]}}, "does not cover"),
    ],
)
def test_bad_terrain_inputs_are_one_line_exit_2(ridge, change, expected):
    data = yaml.safe_load(ridge.read_text())
    for key, value in change.items():
        if value is None:
            del data[key]
        else:
            data[key] = value
    (ridge.parent / "dem.txt").write_text("1 2 3")
    ridge.write_text(yaml.safe_dump(data))
    line = _plan_fails(ridge)
    assert line.startswith(f"uavplan: {ridge}: "), line
    assert expected in line, line


def test_a_truncated_tile_and_voids_under_the_route_exit_2(ridge):
    tile = ridge.parent / "N36W085.hgt"
    tile.write_bytes(tile.read_bytes()[:-100])
    assert "truncated" in _plan_fails(ridge)
    # Voids at 36.5N 84.195W: row 600, column 966.
    write_ridge_tile(tile, voids=(slice(595, 600), slice(960, 966)))
    assert "void posts under the world's bounds" in _plan_fails(ridge)
    data = yaml.safe_load(ridge.read_text())
    data["terrain"]["voids"] = "fill"
    ridge.write_text(yaml.safe_dump(data))
    world = load_world(ridge)
    assert world.terrain.voids_filled == 30
    assert any("30 void DEM posts filled" in note for note in world.notes)


def test_the_potential_field_and_the_fuzzy_step_feel_the_ground(ridge):
    from uavplan.planning.fuzzy_table import load_fuzzy_step_table
    from uavplan.planning.guidance import APFGuidance
    from uavplan.planning.steps import FuzzyStep

    world = load_world(ridge)
    flat = dataclasses.replace(world, terrain=None)
    # Over the plain at (100, 500), 2 m above the clearance surface; the target level with it.
    ground = world.terrain.ground(np.array([[100.0, 500.0]]))[0]
    point = np.array([100.0, 500.0, ground + 22.0])
    target = point + [500.0, 0.0, 0.0]
    guidance = APFGuidance(influence=10.0, unit=world.scale / 10.0)
    # The attraction is level; the ground alone pushes up, along its normal.
    assert guidance.force(flat, point, target)[2] == pytest.approx(0.0, abs=1e-12)
    lifted = guidance.force(world, point, target)
    assert lifted[2] > 1e-3
    # Far above the ground (beyond the influence distance) nothing changes.
    high = point + [0.0, 0.0, 300.0]
    assert np.array_equal(
        guidance.force(world, high, high + 1), guidance.force(flat, high, high + 1)
    )
    step = FuzzyStep(load_fuzzy_step_table(), 1.0, 100.0, sensing_radius=50.0)
    distances = world.point_field.signed_distances(point)[0]
    near = step.coefficient(world, point, distances, target, 1800.0)
    assert near != step.coefficient(flat, point, distances, target, 1800.0)


def test_the_bundled_real_dem_is_matplotlibs_sample():
    import matplotlib

    root = Path(__file__).resolve().parent.parent / "envs" / "jacksboro"
    world = load_world(root / "jacksboro.yaml")
    assert world.terrain is not None and world.origin is not None
    source = Path(matplotlib.get_data_path()) / "sample_data" / "jacksboro_fault_dem.npz"
    with np.load(source) as sample, np.load(root / "jacksboro_3s.npz") as bundled:
        assert np.array_equal(sample["elevation"], bundled["heights"])
    # The ground at the origin is the sample's post there, less alt_amsl (bilinear between
    # posts: within the 4 posts around it).
    with np.load(root / "jacksboro_3s.npz") as bundled:
        row = (float(bundled["north"]) - world.origin.lat) / float(bundled["step"])
        col = (world.origin.lon - float(bundled["west"])) / float(bundled["step"])
        posts = bundled["heights"][int(row) : int(row) + 2, int(col) : int(col) + 2]
    ground = world.terrain.ground(np.zeros((1, 2)))[0] + world.origin.alt_amsl
    assert posts.min() - 1e-6 <= ground <= posts.max() + 1e-6


def test_a_terrain_world_rebuilds_from_its_data_anywhere(ridge, tmp_path):
    # A benchmark's worker rebuilds worlds from World.to_dict() with the world's key as source.
    world = load_world(ridge)
    elsewhere = world_from_data(world.to_dict(), source=str(tmp_path / "other" / "key.yaml"))
    assert elsewhere.digest == world.digest


def test_buildings_stand_on_the_terrain(ridge):
    # A 20 m square building, 10 m tall, on the ridge's slope east of the crest.
    world = load_world(ridge)
    anchor = Home.from_degrees(world.origin.lat, world.origin.lon, world.origin.alt_amsl)
    corners = np.array([[950.0, 480.0], [970.0, 480.0], [970.0, 500.0], [950.0, 500.0]])
    ring = enu_to_geodetic(np.column_stack([corners, np.zeros(4)]), anchor)[:, :2]
    feature = {
        "type": "Feature",
        "properties": {"height": 10},
        "geometry": {
            "type": "Polygon",
            "coordinates": [[*ring[:, ::-1].tolist(), ring[0, ::-1].tolist()]],
        },
    }
    (ridge.parent / "one.geojson").write_text(
        json.dumps({"type": "FeatureCollection", "features": [feature]})
    )
    data = yaml.safe_load(ridge.read_text())
    data["buildings"] = {"file": "one.geojson"}
    ridge.write_text(yaml.safe_dump(data))
    world = load_world(ridge)
    (z_min,), (z_max,) = world.prisms.z_min, world.prisms.z_max
    # Sampled ground under the footprint: the prism reaches below its lowest and 10 m above
    # its highest.
    xs, ys = np.meshgrid(np.linspace(950, 970, 21), np.linspace(480, 500, 21))
    under = world.terrain.ground(np.column_stack([xs.ravel(), ys.ravel()]))
    assert z_min <= under.min() and z_max >= under.max() + 10.0
    assert z_max - z_min < 10.0 + 3.0 * (under.max() - under.min()) + 60.0

"""The terrain in figures: hillshade, contours and the no-room hatch from the top, the skyline
from the front, a surface in 3-D, and the terrain profile along the flown line, checked by
the figure's artists and their data (not by pixels)."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.errors import InputError
from uavplan.plot import plot_figure, plot_result
from uavplan.world import world_from_data

CLEARANCE = 15.0
RIDGE = {"through": [500.0, 500.0], "angle_deg": 90.0, "height": 300.0, "width": 60.0}
WORLD = {
    "bounds": {"min": [0, 0, -10], "max": [1000, 1000, 200]},
    "start": [50, 500, 0],
    "goal": [950, 500, 0],
    "terrain": {"synthetic": {"cell": 20.0, "base": 2.0, "ridges": [RIDGE]}},
    "terrain_clearance": CLEARANCE,
    "start_agl": 30.0,
    "goal_agl": 30.0,
    "obstacles": [
        # The line passes under this slab (x 200-260) and over this mast (x 700-720).
        {"box": {"min": [200, 450, 120], "max": [260, 550, 150]}},
        {"cylinder": {"center": [710, 505], "radius": 10, "z_min": -10, "z_max": 60}},
        # Off the line: not in the profile.
        {"sphere": {"center": [100, 900, 50], "radius": 20}},
    ],
}
# The flown line: over the ridge's crest (x = 500, ground 302 m) is above the ceiling, so it
# crosses where the waypoints say; the profile does not judge it, it shows it.
WAYPOINTS = [[50, 500, 32], [230, 500, 90], [500, 500, 190], [710, 500, 100], [950, 500, 32]]


@pytest.fixture(scope="module")
def world():
    return world_from_data(WORLD, "ridge.yaml")


def result(points=WAYPOINTS):
    return {"planner": "baifr", "seed": 1, "path": points, "waypoints": points}


def artists(axes, gid):
    return [a for a in axes.get_children() if a.get_gid() == gid]


def legend_texts(figure):
    return [t.get_text() for legend in figure.legends for t in legend.get_texts()]


def polygon_vertices(collection) -> np.ndarray:
    return np.vstack([path.vertices for path in collection.get_paths()])


def test_the_profile_shows_ground_band_ceiling_obstacles_and_waypoints(world):
    figure = plot_figure(world, result(), view="profile")
    (axes,) = figure.axes
    points = np.asarray(WAYPOINTS, dtype=float)
    distance = np.concatenate(
        [[0.0], np.cumsum(np.linalg.norm(np.diff(points[:, :2], axis=0), axis=1))]
    )
    # The waypoints at their distance along the legs (horizontal) and their altitude.
    (marks,) = artists(axes, "waypoints")
    assert np.allclose(marks.get_offsets(), np.column_stack([distance, points[:, 2]]))
    (line,) = artists(axes, "flown line")
    assert line.get_xdata()[-1] == pytest.approx(900.0)
    assert np.interp(450.0, line.get_xdata(), line.get_ydata()) == pytest.approx(190.0)
    # The ground follows the terrain under the line: the crest at 450 m along it.
    (ground,) = artists(axes, "ground")
    top = polygon_vertices(ground)
    crest = top[np.argmax(top[:, 1])]
    assert crest[0] == pytest.approx(450.0, abs=10.0) and crest[1] == pytest.approx(302.0, abs=1.0)
    # The band is the ground raised by the clearance: its highest point the crest's + 15 m.
    (band,) = artists(axes, "clearance band")
    assert polygon_vertices(band)[:, 1].max() == pytest.approx(crest[1] + CLEARANCE, abs=1e-6)
    ground_at = {round(x, 6): y for x, y in top}
    for x, y in polygon_vertices(band):
        if round(x, 6) in ground_at and y > ground_at[round(x, 6)] + 1e-9:
            assert y == pytest.approx(ground_at[round(x, 6)] + CLEARANCE, abs=1e-9)
    (ceiling,) = artists(axes, "ceiling")
    assert list(ceiling.get_ydata()) == [200.0, 200.0]
    # Two obstacles crossed, each drawn over its stretch at its own heights; not the sphere.
    crossed = artists(axes, "obstacle")
    assert len(crossed) == 2
    extents = sorted(
        (float(v[:, 0].min()), float(v[:, 0].max()), float(v[:, 1].min()), float(v[:, 1].max()))
        for v in map(polygon_vertices, crossed)
    )
    slab, mast = extents
    assert slab[0] == pytest.approx(150.0, abs=3.0) and slab[1] == pytest.approx(210.0, abs=3.0)
    assert slab[2:] == (120.0, 150.0)
    # The mast's chord: x = 710 ± sqrt(10² − 5²), 660 m along the line, at a sample's spacing.
    chord = np.sqrt(10.0**2 - 5.0**2)
    assert mast[0] == pytest.approx(660.0 - chord, abs=1.5)
    assert mast[1] == pytest.approx(660.0 + chord, abs=1.5)
    assert mast[2:] == (-10.0, 60.0)
    texts = legend_texts(figure)
    assert f"clearance band ({CLEARANCE:g} m)" in texts and "waypoints (5)" in texts
    assert "obstacles the line passes (under, over or through)" in texts


def test_without_a_result_the_profile_follows_the_straight_line(world):
    figure = plot_figure(world, None, view="profile")
    (axes,) = figure.axes
    assert axes.get_title() == "terrain profile along the straight line start to goal"
    assert not artists(axes, "waypoints")
    (ground,) = artists(axes, "ground")
    assert polygon_vertices(ground)[:, 1].max() > world.bounds_max[2]  # the crest blocks it


def test_the_top_view_has_hillshade_contours_and_the_no_room_hatch(world):
    figure = plot_figure(world, result(), view="top")
    (axes,) = figure.axes
    (image,) = artists(axes, "hillshade")
    left, right, bottom, top = image.get_extent()
    assert left <= 0 and right >= 1000 and bottom <= 0 and top >= 1000
    # One shaded pixel per DEM node inside the bounds (the grid's padding ring left out).
    ny, nx = world.terrain.shape
    assert image.get_array().shape[:2] == (ny - 2, nx - 2)
    (contours,) = artists(axes, "contours")
    levels = np.asarray(contours.levels)
    assert levels.min() >= 2.0 - 1e-9 and levels.max() <= 302.0 + 1e-9 and len(levels) >= 5
    # Hatched: where the ground plus the clearance is above the 200 m ceiling (the crest).
    (hatched,) = artists(axes, "no room")
    outline = polygon_vertices(hatched)
    assert outline[:, 0].min() > 400 and outline[:, 0].max() < 600
    assert "ground + clearance above the ceiling" in legend_texts(figure)


def test_the_3d_view_has_the_ground_surface_cut_at_the_ceiling(world):
    figure = plot_figure(world, result(), view="3d")
    (axes,) = figure.axes
    (surface,) = artists(axes, "ground surface")
    # The surface's 3-D faces ((F, 4, 3) corners): mplot3d keeps them only in
    # this attribute (no public getter in matplotlib 3.11).
    z = np.asarray(surface._faces)[..., 2]
    assert z.max() == pytest.approx(200.0) and z.max() <= 200.0
    assert z.min() == pytest.approx(2.0, abs=0.5)


def test_the_front_view_has_the_skyline(world):
    figure = plot_figure(world, None, view="front")
    (axes,) = figure.axes
    (skyline,) = artists(axes, "skyline")
    assert polygon_vertices(skyline)[:, 1].max() == pytest.approx(302.0, abs=0.5)


def test_a_flat_world_has_no_ground_in_any_view():
    flat = world_from_data(
        {k: v for k, v in WORLD.items() if not k.startswith(("terrain", "start_", "goal_"))}
    )
    for view in ("profile", "top", "front", "3d"):
        figure = plot_figure(flat, result([[50, 500, 32], [950, 500, 32]]), view=view)
        gids = {a.get_gid() for axes in figure.axes for a in axes.get_children()}
        assert not gids & {"ground", "clearance band", "hillshade", "ground surface", "skyline"}
    # The profile still shows the obstacles the line crosses, and the ceiling.
    figure = plot_figure(flat, result([[50, 500, 32], [950, 500, 32]]), view="profile")
    assert len(artists(figure.axes[0], "obstacle")) == 2


def test_cli_draws_the_profile(world, tmp_path):
    import yaml

    world_file = tmp_path / "ridge.yaml"
    world_file.write_text(yaml.safe_dump(WORLD))
    out = tmp_path / "profile.png"
    outcome = CliRunner().invoke(
        app, ["plot", str(world_file), "--view", "profile", "-o", str(out)]
    )
    assert outcome.exit_code == 0, outcome.output
    assert out.read_bytes().startswith(b"\x89PNG")
    bad = CliRunner().invoke(app, ["plot", str(world_file), "--view", "side", "-o", str(out)])
    assert bad.exit_code == 2 and "profile" in bad.output
    with pytest.raises(InputError, match="--view"):
        plot_result(world, None, tmp_path / "x.png", view="sideways")

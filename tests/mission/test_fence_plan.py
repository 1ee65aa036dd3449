"""`uavplan plan` carries the fence and rally points into the mission, its files and its
figure, and the fence it writes never excludes the planned waypoints or legs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from uavplan.cli import app
from uavplan.mission.fence import FENCE_TOLERANCE_M, Zone, first_breach, zone_to_geodetic
from uavplan.mission.files import read_mission
from uavplan.mission.geo import geodetic_to_enu
from uavplan.mission.items import FenceCircle, e7_to_degrees
from uavplan.plot import draw_fence

runner = CliRunner()

WORLD = """
name: pillars
bounds: {min: [0, 0, 0], max: [20, 20, 8]}
start: [0, 0, 2]
goal: [20, 20, 4]
safety_margin: 0.3
obstacles:
  - cylinder: {center: [7, 7], radius: 2.0, z_min: 0, z_max: 8}
  - cylinder: {center: [13, 12], radius: 1.5, z_min: 0, z_max: 9}
  - box: {min: [4, 12, 0], max: [7, 15, 8]}
  - sphere: {center: [15, 5, 4], radius: 2}
"""

MISSION = """
world: pillars.yaml
home: {lat: 47.397742, lon: 8.545594, alt: 488}
firmware: px4
planner: {name: baifr, seed: SEED, iterations: 400}
fence:
  margin: 4
  circles:
    - {center: [18, 2], radius: 1.0}
rally:
  - [0, 20, 6]
"""


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fenced")
    (path / "pillars.yaml").write_text(WORLD, encoding="utf-8")
    return path


def plan(folder: Path, seed: int, output: str, *extra: str):
    mission = folder / f"mission{seed}.yaml"
    mission.write_text(MISSION.replace("SEED", str(seed)), encoding="utf-8")
    return runner.invoke(
        app, ["plan", "--mission", str(mission), "-o", str(folder / output), *extra]
    )


def local_zones(fence, home) -> list[Zone]:
    """The fence read back from a file, as zones in world metres."""
    zones = []
    for p in fence.polygons:
        geodetic = np.array([[e7_to_degrees(a), e7_to_degrees(b), 0.0] for a, b in p.vertices])
        zones.append(Zone(p.inclusion, "file", vertices=geodetic_to_enu(geodetic, home)[:, :2]))
    for c in fence.circles:
        centre = geodetic_to_enu(
            np.array([e7_to_degrees(c.center[0]), e7_to_degrees(c.center[1]), 0.0]), home
        )
        # 1e-7 degree rounding moves a centre by up to ~1 cm: allow for it.
        zones.append(
            Zone(
                c.inclusion,
                "file",
                center=(centre[0], centre[1]),
                radius_m=c.radius_m - 2 * FENCE_TOLERANCE_M,
            )
        )
    return zones


@pytest.mark.parametrize("seed", range(4))
def test_the_written_fence_never_excludes_the_planned_waypoints(folder, seed):
    result = plan(folder, seed, f"p{seed}.json")
    assert result.exit_code == 0, result.output
    assert "fence    1 inclusion, 4 exclusion zones" in result.stdout
    assert "GF_MAX_VER_DIST=8" in result.stdout and "FENCE_ALT_MAX=8" in result.stdout
    data = json.loads((folder / f"p{seed}.json").read_text())
    waypoints = np.array(data["waypoints"])
    result = runner.invoke(
        app, ["export", str(folder / f"p{seed}.json"), "-o", str(folder / f"p{seed}.plan")]
    )
    assert result.exit_code == 0, result.output
    mission = read_mission(folder / f"p{seed}.plan")
    # The bounds and the box (polygons), the two floor-to-ceiling cylinders and the mission
    # file's circle; not the sphere.
    assert len(mission.fence.polygons) == 2 and len(mission.fence.circles) == 3
    assert sum(c.radius_m == 1.0 for c in mission.fence.circles) == 1
    assert len(mission.rally) == 1 and mission.rally[0].alt_m == 6.0
    for zone in local_zones(mission.fence, mission.home):
        assert first_breach(zone, waypoints) is None


def test_a_mission_file_zone_on_the_path_is_refused(folder):
    mission = folder / "bad.yaml"
    mission.write_text(
        MISSION.replace("SEED", "0").replace("[18, 2], radius: 1.0", "[0, 0], radius: 1.0")
    )
    result = runner.invoke(app, ["plan", "--mission", str(mission)])
    assert result.exit_code == 2
    assert "fence: fence.circles[0] (exclusion) excludes waypoint 0" in result.output


def test_waypoints_output_says_what_it_leaves_out(folder):
    result = plan(folder, 0, "p.waypoints")
    assert result.exit_code == 0, result.output
    assert (
        "a .waypoints file holds the mission only: the geofence (5 zones) and 1 rally "
        "point not written" in result.stderr
    )


def test_the_top_view_draws_the_fence(folder):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    result = plan(folder, 1, "drawn.json")
    assert result.exit_code == 0, result.output
    data = json.loads((folder / "drawn.json").read_text())
    axes = Figure().add_subplot()
    axes.set_xlim(0, 20)
    axes.set_ylim(0, 20)
    legend: dict = {}
    draw_fence(axes, data, legend)
    assert len(axes.patches) == 5 and set(legend) == {"fence inclusion", "fence exclusion"}
    # The view widened to show the inclusion polygon's 4 m margin.
    assert axes.get_xlim()[0] < -4 and axes.get_ylim()[1] > 24
    draw_fence(axes, {"mission": None}, legend)  # nothing to draw: nothing drawn
    assert len(axes.patches) == 5


def test_zone_to_geodetic_keeps_a_circle_radius():
    from uavplan.mission.items import DEFAULT_HOME

    shape = zone_to_geodetic(Zone(False, "c", center=(10.0, -5.0), radius_m=2.5), DEFAULT_HOME)
    assert isinstance(shape, FenceCircle) and shape.radius_m == 2.5 and not shape.inclusion

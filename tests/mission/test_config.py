"""Mission YAML files: defaults, the demo, and every rejection."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from uavplan.errors import InputError
from uavplan.mission.build import MissionSettings
from uavplan.mission.config import MissionConfig, load_mission_config
from uavplan.mission.items import DEFAULT_HOME, Home
from uavplan.settings import RunChoices

REPO = Path(__file__).resolve().parents[2]


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "mission.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_demo_mission_loads_and_names_a_bundled_world():
    config = load_mission_config(REPO / "missions" / "demo.yaml")
    assert config.world is not None and config.world.resolve() == (REPO / "envs" / "A.yaml")
    assert config.world.resolve().is_file()
    assert (config.firmware, config.finish, config.takeoff_alt_m) == ("ardupilot", "land", 2.0)
    assert config.home == DEFAULT_HOME
    assert isinstance(config.mission_settings(), MissionSettings)


def test_an_empty_file_is_all_defaults(tmp_path):
    path = write(tmp_path, "# nothing set\n")
    assert load_mission_config(path) == MissionConfig(source=path)


def test_every_key(tmp_path):
    path = write(
        tmp_path,
        """
world: worlds/city.yaml
home: {lat: 47.397742, lon: 8.545594, alt: 488}
takeoff: false
takeoff_alt: 10
cruise_speed: 8
hover_speed: 4.5
finish: rtl
firmware: px4
acceptance_radius: 0
planner: {name: rrt-star, seed: 7, iterations: 5000, time: 2.5, first_solution: true,
          params: {step: 1, p1: 0.7}}
postprocess: {prune: false, smooth: false, spacing: 2.0, max_waypoints: 50, adaptive: true,
              strict: false}
""",
    )
    config = load_mission_config(path)
    assert config.world == tmp_path / "worlds" / "city.yaml"
    assert config.home == Home.from_degrees(47.397742, 8.545594, 488.0)
    assert (config.include_takeoff, config.takeoff_alt_m) == (False, 10.0)
    assert (config.cruise_speed, config.hover_speed, config.acceptance_radius_m) == (8, 4.5, 0)
    assert (config.finish, config.firmware) == ("rtl", "px4")
    assert config.run == RunChoices(
        planner="rrt-star",
        seed=7,
        iterations=5000,
        time_s=2.5,
        first_solution=True,
        params={"step": 1.0, "p1": 0.7},
        prune=False,
        smooth=False,
        spacing=2.0,
        max_waypoints=50,
        adaptive=True,
        strict=False,
    )
    settings = config.mission_settings()
    assert (settings.include_takeoff, settings.finish, settings.acceptance_radius_m) == (
        False,
        "rtl",
        0.0,
    )


def test_fence_and_rally_sections(tmp_path):
    path = write(
        tmp_path,
        """
home: {lat: -35.363261, lon: 149.165230, alt: 584}
fence:
  margin: 5
  polygons:
    - {points: [[2, 2], [4, 2], [4, 4]]}
    - {inclusion: true, latlon: [[-35.363261, 149.165230], [-35.36, 149.165230],
                                 [-35.36, 149.17]]}
  circles:
    - {center: [5, 5], radius: 1.5}
    - {center_latlon: [-35.363261, 149.165230], radius: 2, inclusion: true}
rally:
  - [10, 0, 15]
  - {lat: -35.3632, lon: 149.1652, alt: 20}
""",
    )
    config = load_mission_config(path)
    fence = config.fence
    assert fence.enabled and fence.margin_m == 5.0
    square, geo, ring, geo_ring = fence.zones
    assert not square.inclusion and square.label == "fence.polygons[0]"
    np.testing.assert_allclose(square.vertices, [[2, 2], [4, 2], [4, 4]])
    assert geo.inclusion
    np.testing.assert_allclose(geo.vertices[0], [0, 0], atol=1e-6)  # home is the origin
    assert geo.vertices[1][1] == pytest.approx(362.1, abs=0.5)  # 0.003261 deg north
    assert ring.center == (5.0, 5.0) and ring.radius_m == 1.5 and not ring.inclusion
    assert geo_ring.center == pytest.approx((0.0, 0.0), abs=1e-6) and geo_ring.inclusion
    first, second = config.rally
    assert first.alt_m == 15.0 and first.lat_e7 == config.home.lat_e7
    assert first.lon_e7 > config.home.lon_e7  # 10 m east
    assert (second.lat_e7, second.lon_e7, second.alt_m) == (-353632000, 1491652000, 20.0)


def test_a_fence_can_be_switched_off(tmp_path):
    assert not load_mission_config(write(tmp_path, "fence: false\n")).fence.enabled
    assert not load_mission_config(write(tmp_path, "fence: {enabled: false}\n")).fence.enabled
    assert load_mission_config(write(tmp_path, "fence: {}\n")).fence.enabled


def test_null_means_the_default(tmp_path):
    config = load_mission_config(write(tmp_path, "takeoff_alt:\nplanner: {params: null}\n"))
    assert config.takeoff_alt_m is None and dict(config.run.params) == {}


def test_planner_params_cannot_be_changed_after_loading(tmp_path):
    config = load_mission_config(write(tmp_path, "planner: {params: {step: 1}}\n"))
    with pytest.raises(TypeError):
        config.run.params["step"] = 2.0  # type: ignore[index]


REJECTED = [
    ("colour: red", "colour: unknown key (allowed: world, home,"),
    ("- 1\n- 2", "must be a mapping of mission settings, got list"),
    ("world: 3", "world: must be text, got 3"),
    ("world: ''", "world: must not be empty"),
    ("home: {lat: 1, lon: 2}", "home.alt: missing"),
    ("home: {lat: 1, lon: 2, alt: 3, height: 4}", "home.height: unknown key"),
    ("home: [1, 2, 3]", "home: must be a mapping, got a list of 3"),
    ("home: {lat: 90.5, lon: 2, alt: 3}", "home.lat: latitude 90.5 is outside [-90, 90]"),
    ("home: {lat: -91, lon: 2, alt: 3}", "home.lat: latitude -91.0 is outside [-90, 90]"),
    ("home: {lat: 1, lon: 180.1, alt: 3}", "home.lon: longitude 180.1 is outside [-180, 180]"),
    ("home: {lat: 1, lon: -181, alt: 3}", "home.lon: longitude -181.0 is outside [-180, 180]"),
    ("home: {lat: .nan, lon: 2, alt: 3}", "home.lat: must be a finite number, got nan"),
    ("home: {lat: 1, lon: 2, alt: .inf}", "home.alt: must be a finite number, got inf"),
    ("home: {lat: '1', lon: 2, alt: 3}", "home.lat: must be a number, got '1' (text to YAML"),
    ("takeoff: 1", "takeoff: must be true or false, got 1"),
    ("takeoff_alt: 0", "takeoff_alt: must be positive, got 0.0"),
    ("takeoff_alt: -2", "takeoff_alt: must be positive, got -2.0"),
    ("cruise_speed: -1", "cruise_speed: must be positive, got -1.0"),
    ("cruise_speed: 1e3", "cruise_speed: must be a number, got '1e3' (text to YAML"),
    ("cruise_speed: true", "cruise_speed: must be a number, got true"),
    ("cruise_speed: .nan", "cruise_speed: must be a finite number, got nan"),
    ("hover_speed: 0", "hover_speed: must be positive, got 0.0"),
    ("hover_speed: -.inf", "hover_speed: must be a finite number, got -inf"),
    ("acceptance_radius: -0.5", "acceptance_radius: must not be negative, got -0.5"),
    ("finish: crash", "finish: 'crash' is not one of: land, rtl, none"),
    ("finish: 3", "finish: must be text, got 3"),
    ("firmware: inav", "firmware: 'inav' is not one of: ardupilot, px4"),
    ("firmware: PX4", "firmware: 'PX4' is not one of: ardupilot, px4"),
    ("planner: rrt", "planner: must be a mapping, got 'rrt'"),
    ("planner: {nmae: rrt}", "planner.nmae: unknown key (allowed: name, seed,"),
    ("planner: {name: ''}", "planner.name: must not be empty"),
    ("planner: {name: 3}", "planner.name: must be text, got 3"),
    ("planner: {seed: -1}", "planner.seed: must not be negative, got -1"),
    ("planner: {seed: 1.5}", "planner.seed: must be a whole number, got 1.5"),
    ("planner: {iterations: 0}", "planner.iterations: must be a positive whole number, got 0"),
    ("planner: {time: -3}", "planner.time: must be positive, got -3.0"),
    ("planner: {time: .nan}", "planner.time: must be a finite number, got nan"),
    ("planner: {first_solution: 'yes'}", "planner.first_solution: must be true or false"),
    ("planner: {params: [1, 2]}", "planner.params: must be a mapping, got a list of 2"),
    ("planner: {params: {step: .nan}}", "planner.params.step: must be a finite number, got nan"),
    ("planner: {params: {step: fast}}", "planner.params.step: must be a number, got 'fast'"),
    ("planner: {params: {step: true}}", "planner.params.step: must be a number, got true"),
    ("planner: {params: {1: 2.0}}", "planner.params.1: keys must be names"),
    ("postprocess: {smoothing: true}", "postprocess.smoothing: unknown key (allowed:"),
    ("postprocess: {prune: 0}", "postprocess.prune: must be true or false, got 0"),
    ("postprocess: {spacing: 0}", "postprocess.spacing: must be positive, got 0.0"),
    ("postprocess: {spacing: .inf}", "postprocess.spacing: must be a finite number, got inf"),
    ("postprocess: {max_waypoints: 2.5}", "postprocess.max_waypoints: must be a whole number"),
    ("postprocess: {max_waypoints: -4}", "postprocess.max_waypoints: must be a positive whole"),
    ("postprocess: {adaptive: null, strict: 'no'}", "postprocess.strict: must be true or false"),
    ("cruise_speed: 2\ncruise_speed: 3", "key 'cruise_speed' given twice (lines 1 and 2)"),
    ("fence: {margin: -1}", "fence.margin: must not be negative, got -1.0"),
    ("fence: {marg: 1}", "fence.marg: unknown key (allowed: enabled, margin,"),
    ("fence: 3", "fence: must be a mapping, got 3"),
    (
        "fence: {polygons: [{points: [[0, 0], [1, 1]]}]}",
        "fence.polygons[0].points: a polygon needs 3 or more vertices, got 2",
    ),
    (
        "fence: {polygons: [{inclusion: true}]}",
        "fence.polygons[0]: give one of points (world metres) or latlon (degrees)",
    ),
    (
        "fence: {polygons: [{latlon: [[91, 0], [0, 1], [1, 1]]}]}",
        "fence.polygons[0].latlon[0][0]: latitude",
    ),
    ("fence: {circles: [{center: [1, 2]}]}", "fence.circles[0].radius: missing (metres)"),
    (
        "fence: {circles: [{center: [1, 2], radius: 0}]}",
        "fence.circles[0].radius: must be positive, got 0.0",
    ),
    (
        "fence: {circles: [{center: [1, 2, 3], radius: 1}]}",
        "fence.circles[0].center: must be [x, y], got 3 values",
    ),
    ("rally: [[1, 2]]", "rally[0]: must be [x, y, z] world metres, got 2 values"),
    ("rally: [{lat: 1, lon: 2}]", "rally[0].alt: missing"),
    ("rally: [{lat: 1, lon: 200, alt: 3}]", "rally[0].lon: longitude"),
    ("rally: {lat: 1}", "rally: must be a list, got a mapping"),
    ("home: {lat: 1\n", "not valid YAML (line"),
    ("world: [unclosed", "not valid YAML (line"),
]


@pytest.mark.parametrize(("text", "expected"), REJECTED, ids=[e for _, e in REJECTED])
def test_rejections_are_one_line_naming_file_and_field(tmp_path, text, expected):
    path = write(tmp_path, text + "\n")
    with pytest.raises(InputError) as caught:
        load_mission_config(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: "), message
    assert expected in message, message
    assert "\n" not in message


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(InputError, match="nowhere.yaml: cannot read"):
        load_mission_config(tmp_path / "nowhere.yaml")
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(InputError, match="not UTF-8 text"):
        load_mission_config(binary)


def test_yaml_tags_that_build_objects_are_refused(tmp_path):
    path = write(tmp_path, "world: !!python/object/apply:os.system ['true']\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_mission_config(path)

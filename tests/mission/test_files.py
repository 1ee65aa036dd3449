"""Mission files by extension, both formats agreeing, and the JSON-safe dict."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from support import DATA, as_dict, as_waypoints_keep_it, random_mission

from uavplan.errors import InputError
from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.files import mission_format, read_mission, write_mission
from uavplan.mission.items import Command, Frame, Mission, MissionItem
from uavplan.mission.serialize import mission_from_dict, mission_to_dict

PATH = np.array([[0.0, 0.0, 2.0], [3.0, 4.0, 3.0], [10.0, 10.0, 5.0]])


@pytest.mark.parametrize("name", ["m.plan", "m.waypoints", "M.PLAN", "m.Waypoints"])
def test_format_follows_the_extension(tmp_path, name):
    mission = build_mission(PATH, MissionSettings())
    path = tmp_path / name
    write_mission(path, mission)
    text = path.read_text(encoding="utf-8")
    assert text.startswith("{" if name.lower().endswith(".plan") else "QGC WPL 110\n")
    expected = as_dict(mission) if name.lower().endswith(".plan") else as_waypoints_keep_it(mission)
    assert as_dict(read_mission(path)) == expected
    assert [p.name for p in tmp_path.iterdir()] == [name]  # no temporary file left behind


@pytest.mark.parametrize("name", ["mission.txt", "mission.yaml", "mission", "plan."])
def test_other_extensions_are_refused_by_name(tmp_path, name):
    mission = build_mission(PATH, MissionSettings())
    with pytest.raises(InputError) as caught:
        write_mission(tmp_path / name, mission, option="--output")
    message = str(caught.value)
    suffix = (tmp_path / name).suffix
    assert message.startswith(f"--output: {tmp_path / name}: unknown extension ")
    assert (repr(suffix) if suffix else "no extension") in message
    assert message.endswith("(use .plan, .waypoints, .json or .geojson)")
    with pytest.raises(InputError, match="unknown extension"):
        read_mission(tmp_path / name)
    assert not (tmp_path / name).exists()


@pytest.mark.parametrize("name", ["m.plan", "M.PLAN", "m.waypoints", "m.json", "m.JSON"])
def test_mission_format_names_the_format(name):
    assert mission_format(name).value == name.lower()[name.index(".") :]


def test_json_mission_file_round_trips_and_plan_results_are_read(tmp_path):
    rng = np.random.default_rng(15)
    mission = random_mission(rng, finish="rtl")
    write_mission(tmp_path / "m.json", mission)
    document = json.loads((tmp_path / "m.json").read_text(encoding="utf-8"))
    assert document == {"schema": 1, "mission": mission_to_dict(mission)}
    assert as_dict(read_mission(tmp_path / "m.json")) == as_dict(mission)
    # A plan result holds the mission among its other keys; it is written as given.
    result = {"schema": 1, "planner": "baifr", "mission": mission_to_dict(mission)}
    write_mission(tmp_path / "r.json", mission, document=result)
    assert json.loads((tmp_path / "r.json").read_text(encoding="utf-8")) == result
    assert as_dict(read_mission(tmp_path / "r.json")) == as_dict(mission)
    # A bare mission dict, as mission_to_dict gives it, is read too.
    (tmp_path / "bare.json").write_text(json.dumps(mission_to_dict(mission)), encoding="utf-8")
    assert as_dict(read_mission(tmp_path / "bare.json")) == as_dict(mission)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("{ not json", "bad.json: not valid JSON: Expecting property name"),
        ('{"planner": "baifr", "success": false}', "bad.json: mission: missing (was the plan"),
        ('{"mission": {"firmware": "apm"}}', "bad.json: mission: firmware: 'apm' is not one of"),
    ],
)
def test_broken_json_missions_are_one_line(tmp_path, text, expected):
    path = tmp_path / "bad.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as caught:
        read_mission(path)
    assert str(caught.value).startswith(str(tmp_path)) and expected in str(caught.value)
    assert "\n" not in str(caught.value)


def test_unwritable_and_missing_paths_are_input_errors(tmp_path):
    mission = build_mission(PATH, MissionSettings())
    with pytest.raises(InputError, match="cannot write"):
        write_mission(tmp_path / "no" / "such" / "folder.plan", mission)
    with pytest.raises(InputError, match="cannot read"):
        read_mission(tmp_path / "missing.waypoints")


def test_both_formats_hold_the_same_mission(tmp_path):
    rng = np.random.default_rng(13)
    for index in range(4):
        mission = random_mission(rng, finish=("land", "rtl")[index % 2])
        write_mission(tmp_path / "a.plan", mission)
        write_mission(tmp_path / "a.waypoints", mission)
        from_plan = read_mission(tmp_path / "a.plan")
        from_waypoints = read_mission(tmp_path / "a.waypoints")
        assert as_waypoints_keep_it(from_plan) == as_dict(from_waypoints)


def test_qgc_samples_convert_to_waypoints(tmp_path):
    mission = read_mission(DATA / "qgc_test_SITL_simple_square.plan")
    write_mission(tmp_path / "square.waypoints", mission)
    again = read_mission(tmp_path / "square.waypoints")
    assert [(i.lat_e7, i.lon_e7, i.alt_m) for i in again.items] == [
        (i.lat_e7, i.lon_e7, i.alt_m) for i in mission.items
    ]
    assert again.home == mission.home


def test_mission_modules_do_not_load_pymavlink():
    code = (
        "import sys\n"
        "import uavplan.mission.build, uavplan.mission.config, uavplan.mission.files\n"
        "import uavplan.mission.geo, uavplan.mission.serialize\n"
        "assert 'pymavlink' not in sys.modules, 'pymavlink was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# --------------------------------------------------------------------- mission_to/from_dict


def test_dict_is_strict_json_and_round_trips():
    rng = np.random.default_rng(14)
    for finish in ("land", "rtl", "none"):
        mission = random_mission(rng, finish=finish, firmware="px4")
        text = json.dumps(mission_to_dict(mission), allow_nan=False)
        assert mission_to_dict(mission_from_dict(json.loads(text))) == mission_to_dict(mission)


def test_dict_keeps_nan_as_none():
    mission = Mission(
        items=(
            MissionItem(
                Command.NAV_WAYPOINT, Frame.GLOBAL, (math.nan, 1.0, 0.0, math.nan), 1, 2, math.nan
            ),
        )
    )
    item = mission_to_dict(mission)["items"][0]
    assert item["params"] == [None, 1.0, 0.0, None] and item["alt_m"] is None
    back = mission_from_dict(mission_to_dict(mission)).items[0]
    assert math.isnan(back.params[0]) and math.isnan(back.alt_m) and back.lat_e7 == 1


def test_dict_defaults_and_errors():
    assert mission_from_dict({}) == Mission(items=())
    good = mission_to_dict(build_mission(PATH, MissionSettings()))
    cases = [
        ({**good, "extra": 1}, "result: extra: unknown key"),
        ({**good, "firmware": "apm"}, "result: firmware: 'apm' is not one of"),
        ({**good, "home": {"lat_e7": 1, "lon_e7": 2}}, "result: home.alt_amsl_m: missing"),
        (
            {**good, "home": {"lat_e7": 910_000_000, "lon_e7": 2, "alt_amsl_m": 0}},
            "result: home.lat_e7: latitude 91.0 is outside",
        ),
        ({**good, "items": [{"command": 16}]}, "result: items[0].frame: missing"),
        (
            {**good, "items": [{"command": 16, "frame": 3, "params": [0, 0]}]},
            "result: items[0].params: must have 4 values",
        ),
        (
            {**good, "items": [{"command": 16, "frame": 3, "lat_e7": 2**31}]},
            "result: items[0].lat_e7: 2147483648 does not fit in 32 bits",
        ),
        (
            {**good, "items": [{"command": 16, "frame": 3, "autocontinue": 1}]},
            "result: items[0].autocontinue: must be true or false",
        ),
        ([], "result: must be a mapping"),
    ]
    for data, expected in cases:
        with pytest.raises(InputError) as caught:
            mission_from_dict(data, "result")
        assert expected in str(caught.value)

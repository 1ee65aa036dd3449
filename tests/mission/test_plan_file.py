"""QGroundControl .plan writer and reader (user-needs 10, 11)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from support import DATA, PLAN_SAMPLES, as_dict, random_mission, strict_json

from uavplan.errors import InputError
from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.items import (
    PX4,
    Command,
    FenceCircle,
    FencePolygon,
    Frame,
    GeoFence,
    Home,
    Mission,
    MissionItem,
    RallyPoint,
    degrees_to_e7,
)
from uavplan.mission.plan_file import (
    MissionFileWarning,
    format_plan,
    mission_to_plan,
    parse_plan,
    read_plan,
    write_plan,
)

PATH = np.array([[0.0, 0.0, 2.0], [3.0, 4.0, 3.0], [10.0, 10.0, 5.0]])
SQUARE = DATA / "qgc_test_SITL_simple_square.plan"


def is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def assert_qgroundcontrol_would_load(document: dict) -> None:
    """The checks QGroundControl's loaders make (PlanMasterController::loadFromFile,
    MissionController::_loadJsonMissionFileV2, SimpleMissionItem/MissionItem::load,
    GeoFenceController/RallyPointController::load), written out as assertions."""
    assert isinstance(document["groundStation"], str)
    assert document["fileType"] == "Plan" and document["version"] == 1
    mission, fence, rally = document["mission"], document["geoFence"], document["rallyPoints"]
    assert all(isinstance(section, dict) for section in (mission, fence, rally))
    home = mission["plannedHomePosition"]
    assert len(home) == 3 and all(is_number(v) or v is None for v in home)
    assert is_number(mission["firmwareType"]) and isinstance(mission["items"], list)
    for key in ("vehicleType", "cruiseSpeed", "hoverSpeed", "globalPlanAltitudeMode"):
        assert key not in mission or is_number(mission[key])
    for item in mission["items"]:
        assert item["type"] == "SimpleItem"
        assert is_number(item["frame"]) and is_number(item["command"])
        assert isinstance(item["autoContinue"], bool)
        assert "doJumpId" not in item or is_number(item["doJumpId"])
        params = item["params"]
        assert len(params) == 7 and all(is_number(p) or p is None for p in params)
        altitude_keys = {"Altitude", "AltitudeMode", "AMSLAltAboveTerrain"} & item.keys()
        if altitude_keys:  # QGC requires all three or none
            assert len(altitude_keys) == 3
            assert is_number(item["Altitude"]) and is_number(item["AltitudeMode"])
            assert item["AMSLAltAboveTerrain"] is None or is_number(item["AMSLAltAboveTerrain"])
    assert fence["version"] == 2 and isinstance(fence["circles"], list)
    assert isinstance(fence["polygons"], list)
    assert rally["version"] == 2 and isinstance(rally["points"], list)


def test_written_plan_is_strict_json_qgroundcontrol_accepts(tmp_path):
    mission = build_mission(PATH, MissionSettings(finish="rtl"))
    path = tmp_path / "mission.plan"
    write_plan(path, mission)
    document = strict_json(path.read_text(encoding="utf-8"))
    assert_qgroundcontrol_would_load(document)
    assert document["groundStation"] == "QGroundControl"
    assert document["geoFence"] == {"circles": [], "polygons": [], "version": 2}
    assert document["rallyPoints"] == {"points": [], "version": 2}


def test_plan_fields_match_the_mission():
    home = Home.from_degrees(47.397742, 8.545594, 488.0)
    mission = build_mission(
        PATH, MissionSettings(home=home, firmware=PX4, cruise_speed=4.0, hover_speed=2.5)
    )
    plan = mission_to_plan(mission)["mission"]
    assert (plan["version"], plan["firmwareType"], plan["vehicleType"]) == (2, 12, 2)
    assert (plan["cruiseSpeed"], plan["hoverSpeed"]) == (4.0, 2.5)
    assert plan["plannedHomePosition"] == [47.397742, 8.545594, 488.0]
    assert plan["globalPlanAltitudeMode"] == 1
    assert [item["doJumpId"] for item in plan["items"]] == list(range(1, len(mission.items) + 1))
    for entry, item in zip(plan["items"], mission.items, strict=True):
        assert (entry["command"], entry["frame"], entry["autoContinue"]) == (
            item.command,
            item.frame,
            True,
        )
        params = entry["params"]
        if item.has_position:
            # Degrees in params 5/6 give back the very same integers.
            assert (degrees_to_e7(params[4]), degrees_to_e7(params[5])) == (
                item.lat_e7,
                item.lon_e7,
            )
            assert params[6] == entry["Altitude"] == item.alt_m
            assert (entry["AltitudeMode"], entry["AMSLAltAboveTerrain"]) == (1, None)
            assert params[3] is None  # NaN yaw written as null
        else:
            assert not {"Altitude", "AltitudeMode", "AMSLAltAboveTerrain"} & entry.keys()


def test_format_is_indented_and_sorted_like_qgroundcontrol():
    text = format_plan(build_mission(PATH, MissionSettings()))
    assert text.startswith('{\n    "fileType": "Plan",\n    "geoFence"')
    assert text.endswith("}\n") and "NaN" not in text


def test_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(11)
    for index, finish in enumerate(["land", "rtl", "none"] * 3):
        mission = random_mission(rng, finish=finish, firmware=("ardupilot", "px4")[index % 2])
        path = tmp_path / f"m{index}.plan"
        write_plan(path, mission)
        assert as_dict(read_plan(path)) == as_dict(mission)


def test_other_items_and_nan_survive_a_round_trip(tmp_path):
    mission = Mission(
        items=(
            MissionItem(
                Command.NAV_WAYPOINT,
                Frame.GLOBAL,
                (math.nan, 1.5, math.nan, 90.0),
                -353632610,
                1491652300,
                700.25,
            ),
            MissionItem(
                Command.NAV_WAYPOINT,
                Frame.GLOBAL_TERRAIN_ALT,
                lat_e7=1,
                lon_e7=-1,
                alt_m=math.nan,
                autocontinue=False,
            ),
            MissionItem(Command.DO_JUMP, Frame.MISSION, (1.0, 3.0, 0.0, 0.0)),
            MissionItem(205, Frame.MISSION, (0.0, 0.0, 0.0, 0.0), 7, -3, 2.0),
        ),
        home=Home.from_degrees(-35.363261, 149.16523, 584.0),
    )
    path = tmp_path / "odd.plan"
    write_plan(path, mission)
    document = strict_json(path.read_text(encoding="utf-8"))
    assert_qgroundcontrol_would_load(document)
    entries = document["mission"]["items"]
    assert entries[0]["AltitudeMode"] == 2 and entries[0]["params"][:4] == [None, 1.5, None, 90.0]
    assert "Altitude" not in entries[1]  # unknown altitude: QGC takes param7
    assert document["mission"]["globalPlanAltitudeMode"] == 0
    assert entries[3]["params"][4:6] == [7.0, -3.0]  # MISSION frame: plain integers
    with pytest.warns(MissionFileWarning, match="altitude is null"):
        again = read_plan(path)
    assert as_dict(again) == as_dict(mission)


# ------------------------------------------------------------------------- QGC's own samples


@pytest.mark.parametrize("path", PLAN_SAMPLES, ids=lambda p: p.name)
def test_every_sample_reads_and_rewrites_identically(path, tmp_path):
    messages: list[str] = []
    mission = read_plan(path, on_warning=messages.append)
    copy_path = tmp_path / "copy.plan"
    write_plan(copy_path, mission)
    assert_qgroundcontrol_would_load(strict_json(copy_path.read_text(encoding="utf-8")))
    assert as_dict(read_plan(copy_path, on_warning=messages.append)) == as_dict(mission)


def test_px4_square_sample():
    mission = read_plan(SQUARE)
    assert mission.firmware == PX4 and (mission.cruise_speed, mission.hover_speed) == (15, 5)
    assert mission.home == Home.from_degrees(47.397742, 8.545594, 488)
    assert [item.command for item in mission.items] == [22, 16, 16, 16, 16]
    takeoff = mission.items[0]
    assert (takeoff.lat_e7, takeoff.lon_e7, takeoff.alt_m) == (473977420, 85455940, 20.0)
    assert math.isnan(takeoff.params[3])


def test_ardupilot_sample_with_every_altitude_mode():
    messages: list[str] = []
    mission = read_plan(
        DATA / "qgc_test_plans_ArduPilotSITL-ArduCopter.plan", on_warning=messages.append
    )
    assert mission.firmware == "ardupilot"
    assert mission.home == Home.from_degrees(-35.363261, 149.16523, 584.0)
    assert [item.command for item in mission.items] == [
        22,
        16,
        178,
        16,
        201,
        16,
        19,
        16,
        82,
        16,
        21,
    ]
    assert [item.frame for item in mission.items] == [3, 3, 2, 0, 3, 0, 3, 10, 3, 3, 3]
    assert mission.items[2].params == (1.0, 10.0, -1.0, 0.0)
    assert mission.items[3].alt_m == 734.0
    # "Calc above terrain" with no terrain data: QGC saved the altitude as null.
    assert math.isnan(mission.items[5].alt_m)
    assert len(messages) == 1 and "mission.items[5].params[6]: altitude is null" in messages[0]


def test_legacy_coordinate_sample():
    mission = read_plan(DATA / "qgc_unittest_SectionTest_legacy_coordinate.plan")
    assert [item.command for item in mission.items] == [22, 16, 16, 205, 16]
    first = mission.items[0]
    # [47.63311996, -122.090763, 20]: eight decimals, rounded to degrees × 1e7.
    assert (first.lat_e7, first.lon_e7, first.alt_m) == (476331200, -1220907630, 20.0)
    mount = mission.items[3]
    assert (mount.frame, mount.lat_e7, mount.lon_e7, mount.alt_m) == (2, 0, 0, 2.0)


def test_the_sample_geofence_is_read():
    messages: list[str] = []
    mission = read_plan(DATA / "qgc_custom_res_geofence_polygons.plan", on_warning=messages.append)
    assert mission.items == () and mission.home.alt_amsl_m == 30
    inclusion, exclusion = mission.fence.polygons
    assert inclusion.inclusion and not exclusion.inclusion
    assert len(inclusion.vertices) == len(exclusion.vertices) == 4
    assert inclusion.vertices[0] == (387507609, -774973591)  # 38.7507608625056, -77.497359...
    assert mission.rally == () and messages == []  # its rallyPoints are empty (version 1)


def test_fence_and_rally_at_version_1_are_read_past_with_a_warning(tmp_path):
    document = json.loads((DATA / "qgc_custom_res_geofence_polygons.plan").read_text())
    document["geoFence"]["version"] = 1
    document["rallyPoints"] = {"points": [[38.75, -77.49, 20.0]], "version": 1}
    path = tmp_path / "old.plan"
    path.write_text(json.dumps(document))
    messages: list[str] = []
    mission = read_plan(path, on_warning=messages.append)
    assert mission.fence.empty and mission.rally == ()
    assert messages == [
        f"{path}: geoFence: version 1 not read (QGroundControl reads version 2 only)",
        f"{path}: rallyPoints: version 1 not read (QGroundControl reads version 2 only)",
    ]
    with pytest.warns(MissionFileWarning) as record:  # warnings.warn by default
        read_plan(path)
    assert [str(w.message) for w in record] == messages


def test_a_fence_and_rally_points_round_trip_through_a_plan(tmp_path):
    fence = GeoFence(
        polygons=(
            FencePolygon(
                ((-353632610, 1491652300), (-353632000, 1491653000), (-353631000, 1491652000)),
                inclusion=True,
            ),
            FencePolygon(
                (
                    (-353632400, 1491652400),
                    (-353632300, 1491652500),
                    (-353632200, 1491652400),
                    (-353632300, 1491652300),
                ),
                inclusion=False,
            ),
        ),
        circles=(FenceCircle((-353632500, 1491652600), 2.5, inclusion=False),),
    )
    rally = (RallyPoint(-353632000, 1491652100, 15.0),)
    mission = replace(random_mission(np.random.default_rng(3)), fence=fence, rally=rally)
    path = tmp_path / "fenced.plan"
    write_plan(path, mission)
    document = strict_json(path.read_text(encoding="utf-8"))
    assert_qgroundcontrol_would_load(document)
    assert_qgroundcontrol_would_load_fence_and_rally(document)
    again = read_plan(path)
    assert again.fence == fence and again.rally == rally
    assert as_dict(again) == {
        **as_dict(mission),
        "fence": {**as_dict(mission)["fence"], "ceiling_m": None},
    }


def assert_qgroundcontrol_would_load_fence_and_rally(document: dict) -> None:
    """GeoFenceController::load (version 2) with QGCFencePolygon/QGCFenceCircle::loadFromJson
    and RallyPointController::load, written out as assertions."""
    fence, rally = document["geoFence"], document["rallyPoints"]
    for polygon in fence["polygons"]:
        assert polygon["version"] == 1 and isinstance(polygon["inclusion"], bool)
        assert len(polygon["polygon"]) >= 3
        assert all(len(v) == 2 and all(is_number(c) for c in v) for v in polygon["polygon"])
    for circle in fence["circles"]:
        assert circle["version"] == 1 and isinstance(circle["inclusion"], bool)
        assert len(circle["circle"]["center"]) == 2 and is_number(circle["circle"]["radius"])
    for point in rally["points"]:
        assert len(point) == 3 and all(is_number(c) for c in point)


# ----------------------------------------------------------------------------- ComplexItem

SURVEY = {
    "TransectStyleComplexItem": {"CameraCalc": {}, "Items": [], "version": 1},
    "angle": 0,
    "complexItemType": "survey",
    "entryLocation": 0,
    "flyAlternateTransects": False,
    "polygon": [[47.3985, 8.5450], [47.3985, 8.5460], [47.3975, 8.5460], [47.3975, 8.5450]],
    "splitConcavePolygons": False,
    "type": "ComplexItem",
    "version": 5,
}


def plan_with_survey(tmp_path: Path) -> Path:
    document = json.loads(SQUARE.read_text(encoding="utf-8"))
    document["mission"]["items"].insert(2, SURVEY)
    path = tmp_path / "survey.plan"
    path.write_text(json.dumps(document), encoding="utf-8")
    return path


def test_complex_item_is_refused_by_default(tmp_path):
    path = plan_with_survey(tmp_path)
    with pytest.raises(InputError) as caught:
        read_plan(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: mission.items[2]: ComplexItem 'survey' is not supported")
    assert "\n" not in message


def test_complex_item_can_be_skipped_with_a_warning(tmp_path):
    messages: list[str] = []
    mission = read_plan(
        plan_with_survey(tmp_path), skip_complex_items=True, on_warning=messages.append
    )
    assert len(mission.items) == 5
    assert messages == [
        f"{tmp_path / 'survey.plan'}: mission.items[2]: skipped ComplexItem 'survey'"
    ]


def test_do_jump_targets_become_item_numbers():
    document = json.loads(SQUARE.read_text(encoding="utf-8"))
    items = document["mission"]["items"]
    for item, jump_id in zip(items, (10, 20, 30, 40, 50), strict=True):
        item["doJumpId"] = jump_id
    items.append(
        {
            "autoContinue": True,
            "command": 177,
            "doJumpId": 60,
            "frame": 2,
            "params": [20, 3, 0, 0, 0, 0, 0],
            "type": "SimpleItem",
        }
    )
    mission = parse_plan(json.dumps(document), "jumps.plan")
    assert mission.items[-1].params[:2] == (2.0, 3.0)  # doJumpId 20 is the second item
    again = parse_plan(format_plan(mission), "again.plan")
    assert as_dict(again) == as_dict(mission)
    items[-1]["params"][0] = 99
    with pytest.raises(InputError, match=r"mission\.items\[5\]\.params\[0\]: DO_JUMP target"):
        parse_plan(json.dumps(document), "jumps.plan")


# ---------------------------------------------------------------------------- broken files


def mutate(change):
    document = json.loads(SQUARE.read_text(encoding="utf-8"))
    change(document)
    return json.dumps(document)


def set_item(index, key, value):
    return lambda d: d["mission"]["items"][index].__setitem__(key, value)


def set_param(index, param, value):
    return lambda d: d["mission"]["items"][index]["params"].__setitem__(param, value)


BROKEN = [
    ("{ not json", "not valid JSON: Expecting property name"),
    (SQUARE.read_text(encoding="utf-8").replace("null", "NaN", 1), "NaN is not JSON"),
    ("[1, 2]", "must be a mapping, got a list of 2"),
    (mutate(lambda d: d.__setitem__("fileType", "Mission")), "fileType: 'Mission' is not 'Plan'"),
    (mutate(lambda d: d.pop("fileType")), "fileType: missing"),
    (mutate(lambda d: d.__setitem__("version", 2)), "version: plan file version 2"),
    (mutate(lambda d: d.pop("mission")), "mission: missing"),
    (
        mutate(lambda d: d["mission"].__setitem__("version", 1)),
        "mission.version: mission version 1",
    ),
    (
        mutate(lambda d: d["mission"].__setitem__("firmwareType", 0)),
        "mission.firmwareType: 0 is neither ArduPilot (3) nor PX4 (12)",
    ),
    (
        mutate(lambda d: d["mission"].__setitem__("firmwareType", "px4")),
        "mission.firmwareType: must be a number, got 'px4'",
    ),
    (
        mutate(lambda d: d["mission"].pop("plannedHomePosition")),
        "mission.plannedHomePosition: missing",
    ),
    (
        mutate(lambda d: d["mission"].__setitem__("plannedHomePosition", [1, 2])),
        "mission.plannedHomePosition: must be [latitude, longitude, altitude AMSL]",
    ),
    (
        mutate(lambda d: d["mission"]["plannedHomePosition"].__setitem__(0, 95)),
        "mission.plannedHomePosition[0]: latitude 95.0 is outside [-90, 90]",
    ),
    (
        mutate(lambda d: d["mission"].__setitem__("items", {})),
        "mission.items: must be a list, got a mapping",
    ),
    (
        mutate(lambda d: d["mission"]["items"].__setitem__(0, 3)),
        "mission.items[0]: must be a mapping, got 3",
    ),
    (
        mutate(lambda d: d["mission"]["items"][1].pop("command")),
        "mission.items[1].command: missing",
    ),
    (mutate(lambda d: d["mission"]["items"][1].pop("type")), "mission.items[1].type: missing"),
    (mutate(set_item(1, "type", "Weird")), "mission.items[1].type: unknown item type 'Weird'"),
    (
        mutate(set_item(1, "params", [0, 0, 0, 0, 47, 8])),
        "mission.items[1].params: must have 7 values, got 6",
    ),
    (mutate(set_param(1, 4, 91)), "mission.items[1].params[4]: latitude 91.0 is outside"),
    (mutate(set_param(1, 5, -181)), "mission.items[1].params[5]: longitude -181.0 is outside"),
    (mutate(set_param(1, 5, "8.5")), "mission.items[1].params[5]: must be a number or null"),
    (mutate(set_param(1, 4, None)), "mission.items[1].params: latitude and longitude"),
    (mutate(set_item(1, "frame", 1)), "mission.items[1].frame: MAV_FRAME 1 is not supported"),
    (mutate(set_item(1, "command", 70000)), "mission.items[1].command: 70000 is not a MAV_CMD"),
    (mutate(set_item(1, "command", 16.5)), "mission.items[1].command: must be a whole number"),
    (mutate(set_item(1, "autoContinue", "yes")), "mission.items[1].autoContinue: must be true"),
    (
        mutate(lambda d: d["mission"].__setitem__("cruiseSpeed", -1)),
        "mission.cruiseSpeed: speed -1.0 is negative",
    ),
]


@pytest.mark.parametrize(("text", "expected"), BROKEN, ids=[e for _, e in BROKEN])
def test_broken_plan_gives_one_line_naming_file_and_field(tmp_path, text, expected):
    path = tmp_path / "broken.plan"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as caught:
        read_plan(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: ")
    assert expected in message
    assert "\n" not in message


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        read_plan(tmp_path / "nowhere.plan")

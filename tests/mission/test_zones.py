"""One reader of geofence zones for both formats: .plan (degrees) and uavplan's JSON (e7)."""

from __future__ import annotations

import json

import pytest

from uavplan.errors import InputError
from uavplan.mission.items import FenceCircle, FencePolygon, GeoFence, Mission
from uavplan.mission.plan_file import format_plan, parse_plan
from uavplan.mission.serialize import mission_from_dict, mission_to_dict

SQUARE = (
    (-353600000, 1491600000),
    (-353600000, 1491610000),
    (-353610000, 1491610000),
    (-353610000, 1491600000),
)
FENCE = GeoFence(
    polygons=(FencePolygon(SQUARE, True), FencePolygon(SQUARE[:3], False)),
    circles=(FenceCircle((-353605000, 1491605000), 25.5, False),),
)


def both_formats(fence: GeoFence) -> tuple[dict, dict]:
    mission = Mission(items=(), fence=fence)
    return json.loads(format_plan(mission)), mission_to_dict(mission)


def read_both(plan: dict, data: dict) -> tuple[GeoFence, GeoFence]:
    return parse_plan(json.dumps(plan), "m.plan").fence, mission_from_dict(data, "m.json").fence


def test_the_same_zones_come_back_from_both_formats():
    from_plan, from_json = read_both(*both_formats(FENCE))
    assert from_plan == from_json == FENCE


def test_the_same_problems_are_the_same_line_in_both_formats():
    plan, data = both_formats(FENCE)
    plan["geoFence"]["polygons"][1]["polygon"].pop()
    data["fence"]["polygons"][1]["vertices"].pop()
    plan["geoFence"]["circles"][0]["circle"]["radius"] = -1
    data["fence"]["circles"][0]["radius_m"] = -1
    with pytest.raises(InputError) as from_plan:
        parse_plan(json.dumps(plan), "m.plan")
    with pytest.raises(InputError) as from_json:
        mission_from_dict(data, "m.json")
    assert str(from_plan.value) == (
        "m.plan: geoFence.polygons[1].polygon: a polygon needs 3 or more vertices, got 2"
    )
    assert str(from_json.value) == (
        "m.json: fence.polygons[1].vertices: a polygon needs 3 or more vertices, got 2"
    )
    plan["geoFence"]["polygons"].pop()
    data["fence"]["polygons"].pop()
    with pytest.raises(InputError, match=r"circles\[0\]\.circle\.radius: must be positive"):
        read_both(plan, {})
    with pytest.raises(InputError, match=r"circles\[0\]\.radius_m: must be positive"):
        mission_from_dict(data, "m.json")


def test_only_uavplans_json_refuses_unknown_zone_keys():
    plan, data = both_formats(FENCE)
    plan["geoFence"]["circles"][0]["note"] = "QGC may add keys"
    data["fence"]["circles"][0]["note"] = "uavplan never does"
    assert parse_plan(json.dumps(plan), "m.plan").fence == FENCE
    with pytest.raises(InputError, match=r"m.json: fence.circles\[0\].note: unknown key"):
        mission_from_dict(data, "m.json")

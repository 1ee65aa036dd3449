"""QGC WPL 110 (.waypoints) writer and reader (user-needs 4, 10)."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from support import WAYPOINTS_SAMPLE, as_dict, as_waypoints_keep_it, random_mission

from uavplan.errors import InputError
from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.items import Command, Frame, Home, Mission, MissionItem, degrees_to_e7
from uavplan.mission.waypoints_file import (
    format_waypoints,
    parse_waypoints,
    read_waypoints,
    write_waypoints,
)

PATH = np.array([[0.0, 0.0, 2.0], [3.0, 4.0, 3.0], [10.0, 10.0, 5.0]])


def test_layout_header_home_line_then_items():
    mission = build_mission(PATH, MissionSettings(finish="rtl"))
    lines = format_waypoints(mission).split("\n")
    assert lines[0] == "QGC WPL 110"
    assert lines[-1] == ""  # one newline at the end, no blank line (QGC reads one as an item)
    rows = [line.split("\t") for line in lines[1:-1]]
    assert all(len(row) == 12 for row in rows)
    assert len(rows) == len(mission.items) + 1
    assert rows[0] == [
        "0",
        "1",
        "0",
        "16",
        "0.000000",
        "0.000000",
        "0.000000",
        "0.000000",
        "-35.3632610",
        "149.1652300",
        "584.000000",
        "1",
    ]
    assert [row[0] for row in rows] == [str(seq) for seq in range(len(rows))]
    assert all(row[1] == "0" for row in rows[1:])
    takeoff = rows[1]
    assert takeoff[2:4] == ["3", "22"] and takeoff[7] == "0.000000"  # NaN yaw written as 0
    assert rows[-1][2:4] == ["2", "20"]  # RTL, MAV_FRAME_MISSION


def test_round_trip_keeps_positions_exactly_and_the_rest_to_6_decimals(tmp_path):
    rng = np.random.default_rng(12)
    for index in range(6):
        mission = random_mission(rng, finish=("land", "rtl", "none")[index % 3])
        path = tmp_path / f"m{index}.waypoints"
        write_waypoints(path, mission)
        assert as_dict(read_waypoints(path)) == as_waypoints_keep_it(mission)


@pytest.mark.parametrize(
    "value_e7",
    [
        0,
        1,
        -1,
        9,
        -9,
        10_000_000,
        -10_000_000,
        899_999_999,
        -900_000_000,
        1_800_000_000,
        -1_799_999_999,
        123_456_789,
    ],
)
def test_degrees_e7_are_written_exactly(value_e7):
    lat_e7 = max(-900_000_000, min(900_000_000, value_e7))
    mission = Mission(
        items=(
            MissionItem(
                Command.NAV_WAYPOINT,
                Frame.GLOBAL_RELATIVE_ALT,
                lat_e7=lat_e7,
                lon_e7=value_e7,
                alt_m=12.34,
            ),
        )
    )
    item = parse_waypoints(format_waypoints(mission)).items[0]
    assert (item.lat_e7, item.lon_e7) == (lat_e7, value_e7)
    assert item.alt_m == pytest.approx(12.34, abs=0.01)


def test_pymavlink_loads_the_same_items(tmp_path):
    os.environ["MAVLINK20"] = "1"  # before pymavlink is imported (design.md)
    mavwp = pytest.importorskip("pymavlink.mavwp")
    home = Home.from_degrees(47.397742, 8.545594, 488.0)
    mission = build_mission(
        np.random.default_rng(3).uniform(-500, 500, (12, 3)) + [0, 0, 600],
        MissionSettings(home=home, finish="rtl", acceptance_radius_m=1.25),
    )
    path = tmp_path / "mission.waypoints"
    write_waypoints(path, mission)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(mission.items) + 1
    home_wp = loader.wp(0)
    assert (home_wp.seq, home_wp.current, home_wp.frame, home_wp.command) == (0, 1, 0, 16)
    assert (degrees_to_e7(home_wp.x), degrees_to_e7(home_wp.y)) == (home.lat_e7, home.lon_e7)
    assert home_wp.z == pytest.approx(488.0)
    expected = as_waypoints_keep_it(mission)["items"]
    for seq, item in enumerate(expected, start=1):
        wp = loader.wp(seq)
        assert (wp.seq, wp.current, wp.frame, wp.command, wp.autocontinue) == (
            seq,
            0,
            item["frame"],
            item["command"],
            1,
        )
        assert [wp.param1, wp.param2, wp.param3, wp.param4] == pytest.approx(item["params"])
        if item["frame"] == Frame.MISSION:
            assert (wp.x, wp.y) == (0, 0)
        else:
            assert (degrees_to_e7(wp.x), degrees_to_e7(wp.y)) == (item["lat_e7"], item["lon_e7"])
        assert wp.z == pytest.approx(item["alt_m"], abs=0.01)


def test_a_file_pymavlink_saved_reads_back(tmp_path):
    os.environ["MAVLINK20"] = "1"
    mavwp = pytest.importorskip("pymavlink.mavwp")
    mission = build_mission(PATH, MissionSettings())
    ours, theirs = tmp_path / "ours.waypoints", tmp_path / "theirs.waypoints"
    write_waypoints(ours, mission)
    loader = mavwp.MAVWPLoader()
    loader.load(str(ours))
    loader.save(str(theirs))  # "%f": six decimals, so positions come back to about 0.1 m
    again = read_waypoints(theirs)
    assert [item.command for item in again.items] == [item.command for item in mission.items]
    for a, b in zip(again.items, mission.items, strict=True):
        assert abs(a.lat_e7 - b.lat_e7) <= 5 and abs(a.lon_e7 - b.lon_e7) <= 5
        assert a.alt_m == pytest.approx(b.alt_m, abs=0.01)


def test_mission_planner_sample():
    mission = read_waypoints(WAYPOINTS_SAMPLE)
    assert mission.home == Home.from_degrees(47.660459, -122.103167, 5.21)
    assert mission.firmware == "ardupilot"
    assert len(mission.items) == 5
    assert all((item.command, item.frame, item.alt_m) == (16, 3, 100.0) for item in mission.items)
    assert (mission.items[0].lat_e7, mission.items[0].lon_e7) == (476612980, -1221032740)
    assert mission.items[0].params == (0.0, 0.0, 0.0, 0.0)


def test_comments_blank_lines_spaces_and_nan_are_read():
    text = (
        "QGC WPL 110\r\n# written by hand\r\n0 1 0 16 0 0 0 0 1.5 2.5 10 1\r\n\r\n"
        "1\t0\t3\t16\t0\t2\t0\tnan\t1.5\t2.5\t20\t0\r\n"
    )
    mission = parse_waypoints(text, firmware="px4")
    item = mission.items[0]
    assert mission.firmware == "px4" and math.isnan(item.params[3]) and not item.autocontinue


def line(*fields: object) -> str:
    return "\t".join(str(f) for f in fields)


HOME_LINE = line(0, 1, 0, 16, 0, 0, 0, 0, 47.5, 8.5, 400, 1)
GOOD = line(1, 0, 3, 16, 0, 0, 0, 0, 47.5, 8.5, 20, 1)
BROKEN = [
    ("", "line 1: must be the header 'QGC WPL 110', got nothing"),
    ("QGC WPL 120\n" + HOME_LINE, "line 1: must be the header 'QGC WPL 110', got 'QGC WPL 120'"),
    ("QGC WPL 110\n", "no home line (seq 0)"),
    ("QGC WPL 110\n" + HOME_LINE + "\n" + GOOD[:-2], "line 3: must have 12 TAB-separated fields"),
    (
        "QGC WPL 110\n" + HOME_LINE + "\n" + GOOD.replace("\t3\t", "\tx\t", 1),
        "line 3: frame: must be a whole number, got 'x'",
    ),
    (
        "QGC WPL 110\n" + HOME_LINE + "\n" + GOOD.replace("\t20\t", "\tinf\t"),
        "line 3: altitude: must be a finite number, got 'inf'",
    ),
    (
        "QGC WPL 110\n" + HOME_LINE + "\n" + GOOD.replace("1\t", "2\t", 1),
        "line 3: seq: must be 1, got 2",
    ),
    (
        "QGC WPL 110\n" + HOME_LINE + "\n" + GOOD.replace("47.5", "91.0"),
        "line 3: latitude: 91.0 is outside [-90, 90]",
    ),
    (
        "QGC WPL 110\n" + HOME_LINE + "\n" + GOOD.replace("8.5", "-180.5"),
        "line 3: longitude: -180.5 is outside [-180, 180]",
    ),
    (
        "QGC WPL 110\n" + HOME_LINE + "\n" + GOOD.replace("\t3\t", "\t1\t", 1),
        "line 3: frame: MAV_FRAME 1 is not supported",
    ),
    (
        "QGC WPL 110\n" + HOME_LINE + "\n" + line(1, 0, 2, 178, 1, 5, -1, 0, 0.5, 0, 0, 1),
        "line 3: param5/param6 of a MAV_FRAME_MISSION item must be whole numbers",
    ),
    ("QGC WPL 110\n" + HOME_LINE.replace("400", "nan"), "line 2: altitude: home's altitude"),
]


@pytest.mark.parametrize(("text", "expected"), BROKEN, ids=[e for _, e in BROKEN])
def test_broken_waypoints_give_one_line_naming_file_line_and_field(tmp_path, text, expected):
    path = tmp_path / "broken.waypoints"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as caught:
        read_waypoints(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: ") and expected in message and "\n" not in message

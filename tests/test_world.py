"""The world loader: every rejection is one line naming the file and the field."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from support import BUNDLED_WORLDS, PAPER_LIKE_WORLDS

from uavplan.errors import InputError
from uavplan.geometry import points_free, segment_free
from uavplan.world import load_world

GOOD = {
    "name": "t",
    "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
    "start": [0, 0, 2],
    "goal": [10, 10, 5],
    "safety_margin": 0.1,
    "obstacles": [
        {"sphere": {"center": [3, 3, 3], "radius": 1.0}},
        {"cylinder": {"center": [5, 5], "radius": 0.8, "z_min": 0, "z_max": 8}},
        {"box": {"min": [6, 1, 0], "max": [7, 3, 6]}},
    ],
}


def write(tmp_path, text):
    path = tmp_path / "world.yaml"
    path.write_text(text)
    return path


def dump(tmp_path, data):
    import yaml

    return write(tmp_path, yaml.safe_dump(data))


def changed(edit):
    data = copy.deepcopy(GOOD)
    edit(data)
    return data


def test_good_world_loads(tmp_path):
    world = load_world(dump(tmp_path, GOOD))
    assert world.name == "t" and world.margin == 0.1 and world.obstacle_count == 3
    assert world.cylinders.centers.shape == (1, 2)
    assert np.array_equal(world.start, [0, 0, 2])


@pytest.mark.parametrize("path", BUNDLED_WORLDS, ids=lambda p: p.name)
def test_bundled_worlds_load(path):
    world = load_world(path)
    assert world.obstacle_count > 0


@pytest.mark.parametrize("path", PAPER_LIKE_WORLDS, ids=lambda p: p.name)
def test_paper_like_worlds_are_what_they_say(path):
    # Seven spheres and two cylinders in the paper's cube, start and goal free, line blocked.
    world = load_world(path)
    assert len(world.spheres.radii) == 7 and len(world.cylinders.radii) == 2
    assert np.array_equal(world.start, [0, 0, 2]) and np.array_equal(world.goal, [10, 10, 5])
    assert points_free(world, np.vstack([world.start, world.goal])).all()
    assert not segment_free(world, world.start, world.goal)


def _set(path, value):
    def edit(data):
        target = data
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return edit


def _delete(path):
    def edit(data):
        target = data
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]

    return edit


REJECTIONS = [
    ("missing key", _delete(["goal"]), "goal: missing"),
    ("unknown key", _set(["colour"], "red"), "colour: unknown key"),
    (
        "unknown field",
        _set(["obstacles", 0, "sphere", "colour"], 1),
        "obstacles[0].sphere.colour: unknown key",
    ),
    ("unknown shape", _set(["obstacles", 0], {"cone": {}}), "obstacles[0].cone: unknown shape"),
    (
        "two shapes",
        _set(["obstacles", 0], {"sphere": {}, "box": {}}),
        "obstacles[0]: must be a mapping with exactly one shape",
    ),
    ("wrong type", _set(["start"], "origin"), "start: must be a list of 3 numbers"),
    ("wrong length", _set(["start"], [0, 0]), "start: must have 3 numbers, got 2"),
    ("bool", _set(["safety_margin"], True), "safety_margin: must be a number"),
    ("nan", _set(["goal"], [10, float("nan"), 5]), "goal[1]: must be a finite number, got nan"),
    (
        "inf",
        _set(["obstacles", 0, "sphere", "radius"], float("inf")),
        "obstacles[0].sphere.radius: must be a finite number, got inf",
    ),
    (
        "radius zero",
        _set(["obstacles", 0, "sphere", "radius"], 0),
        "obstacles[0].sphere.radius: must be > 0",
    ),
    (
        "radius negative",
        _set(["obstacles", 1, "cylinder", "radius"], -1),
        "obstacles[1].cylinder.radius: must be > 0",
    ),
    (
        "z order",
        _set(["obstacles", 1, "cylinder", "z_min"], 8),
        "obstacles[1].cylinder.z_max: must exceed z_min",
    ),
    (
        "box order",
        _set(["obstacles", 2, "box", "max"], [7, 1, 6]),
        "obstacles[2].box.max[1]: must exceed min[1]",
    ),
    (
        "empty bounds",
        _set(["bounds", "max"], [10, 0, 10]),
        "bounds.max[1]: must exceed bounds.min[1]",
    ),
    ("negative margin", _set(["safety_margin"], -0.5), "safety_margin: must be >= 0"),
    ("start outside", _set(["start"], [0, 0, -1]), "start: (0, 0, -1) lies outside the bounds"),
    ("goal outside", _set(["goal"], [11, 10, 5]), "goal: (11, 10, 5) lies outside the bounds"),
    ("start inside", _set(["start"], [3, 3, 3]), "start: (3, 3, 3) lies inside an obstacle"),
    (
        "goal in margin",
        _set(["goal"], [3, 3, 4.05]),
        "goal: (3, 3, 4.05) lies within the safety margin",
    ),
    ("obstacles not a list", _set(["obstacles"], {"sphere": {}}), "obstacles: must be a list"),
    ("bounds not mapping", _set(["bounds"], [0, 10]), "bounds: must be a mapping"),
    ("start equals goal", _set(["goal"], [0, 0, 2]), "goal: equals start"),
    # The wording of fields.py, as in mission and parameter files.
    ("name not text", _set(["name"], True), "name: must be text, got true"),
    ("text number", _set(["safety_margin"], "0.5"), "must be a number, got '0.5' (a number written"),
]


@pytest.mark.parametrize("name, edit, message", REJECTIONS, ids=[r[0] for r in REJECTIONS])
def test_rejections(tmp_path, name, edit, message):
    path = dump(tmp_path, changed(edit))
    with pytest.raises(InputError) as caught:
        load_world(path)
    text = str(caught.value)
    assert text.startswith(f"{path}: ")
    assert message in text
    assert "\n" not in text


@pytest.mark.parametrize(
    "text, message",
    [
        ("bounds: [unclosed", "not valid YAML (line"),
        ("", "must be a mapping of world fields, got null"),
        ("- 1\n- 2\n", "must be a mapping of world fields, got a list"),
        ("!!python/object/apply:os.system ['echo hi']\n", "not valid YAML"),
        ("start: !!python/tuple [0, 0, 2]\n", "not valid YAML"),
        ("start: [0, 0, 2]\nstart: [0, 0, 3]\n", "key 'start' given twice (lines 1 and 2)"),
    ],
)
def test_broken_files(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as caught:
        load_world(path)
    assert message in str(caught.value) and str(path) in str(caught.value)
    assert "\n" not in str(caught.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_world(tmp_path / "nope.yaml")


def test_scale_follows_the_world(tmp_path):
    big = changed(_set(["bounds", "max"], [500, 500, 500]))
    assert load_world(dump(tmp_path, GOOD)).scale == pytest.approx(10.0)
    assert load_world(dump(tmp_path, big)).scale == pytest.approx(500.0)

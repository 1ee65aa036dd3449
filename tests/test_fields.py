"""The one YAML loader: safe, a key given twice refused, every failure one line naming the file."""

from __future__ import annotations

import pytest

from uavplan.errors import InputError
from uavplan.fields import (
    Where,
    expect_non_negative,
    expect_positive,
    expect_vector,
    load_yaml_file,
    require_keys,
)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a: 1\nb:\n  c: 2\n  c: 3\n", "(line 4, column 3): key 'c' given twice (lines 3 and 4)"),
        ("a: [1, 2\n", "not valid YAML (line"),
        ("a: !!python/object/apply:os.system ['true']\n", "not valid YAML"),
    ],
)
def test_bad_yaml_is_one_line_naming_the_file(tmp_path, text, expected):
    path = tmp_path / "f.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as caught:
        load_yaml_file(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: not valid YAML"), message
    assert expected in message and "\n" not in message


def test_good_yaml_loads_plain_values(tmp_path):
    path = tmp_path / "f.yaml"
    path.write_text("a: [1, 2.5]\nb: {c: text}\n", encoding="utf-8")
    assert load_yaml_file(path) == {"a": [1, 2.5], "b": {"c": "text"}}


def test_where_names_file_and_field_path():
    where = Where("m.yaml") / "fence" / "circles" / 0 / "radius"
    assert (
        str(where.error("must be positive")) == "m.yaml: fence.circles[0].radius: must be positive"
    )
    with pytest.raises(InputError, match=r"^m.yaml: bad$"):
        Where("m.yaml").fail("bad")


@pytest.mark.parametrize(
    ("check", "message"),
    [
        (lambda w: expect_vector("up", w, 3), "f.yaml: a.b: must be a list of 3 numbers, got 'up'"),
        (lambda w: expect_vector([1, 2], w, 3), "f.yaml: a.b: must have 3 numbers, got 2"),
        (lambda w: expect_vector([1, True, 3], w, 3), "f.yaml: a.b[1]: must be a number, got true"),
        (lambda w: expect_positive(0, w), "f.yaml: a.b: must be positive, got 0.0"),
        (lambda w: expect_non_negative(-2, w), "f.yaml: a.b: must not be negative, got -2.0"),
        (lambda w: require_keys({"x": 1}, ("x", "y"), (), w), "f.yaml: a.b.y: missing"),
        (
            lambda w: require_keys({"x": 1, "z": 2}, ("x",), ("y",), w),
            "f.yaml: a.b.z: unknown key (allowed: x, y)",
        ),
    ],
)
def test_the_shared_checks_word_each_mistake_once(check, message):
    # World, mission and parameter files all read through these: one wording per mistake.
    with pytest.raises(InputError) as caught:
        check(Where("f.yaml") / "a" / "b")
    assert str(caught.value) == message


def test_the_shared_checks_return_the_values():
    where = Where("f.yaml")
    assert expect_vector([1, 2.5], where, 2).tolist() == [1.0, 2.5]
    assert expect_positive(3, where) == 3.0 and expect_non_negative(0, where) == 0.0
    assert require_keys({"x": 1}, ("x",), ("y",), where) == {"x": 1}

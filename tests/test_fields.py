"""The one YAML loader: safe, a key given twice refused, every failure one line naming the file."""

from __future__ import annotations

import pytest

from uavplan.errors import InputError
from uavplan.fields import Where, load_yaml_file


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

"""The configuration vocabulary: one YAML loader (safe, duplicate keys refused) and the checks
of parsed YAML/JSON values, which fail with one line: "SOURCE: field.path: problem".

World files, mission files and planner parameter files are all read with ``load_yaml_file``;
``Where`` names the place of a value (the file and the field path) in every error.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import yaml

from uavplan.errors import InputError
from uavplan.fileio import read_text_file


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice (PyYAML would keep the last silently)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            line = key_node.start_mark.line + 1
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"key {key!r} given twice (lines {seen[key]} and {line})",
                    key_node.start_mark,
                )
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


def load_yaml_file(path: str | os.PathLike[str]) -> Any:
    """Read and parse a YAML file safely (no arbitrary objects; a key given twice refused); any
    failure is one InputError line: "FILE: not valid YAML (line L, column C): problem"."""
    path = Path(path)
    text = read_text_file(path)
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise InputError(f"{path}: not valid YAML{where}: {problem}") from None


@dataclass(frozen=True)
class Where:
    """A place in a document: the file (or other source) and the field path inside it."""

    source: str
    path: str = ""

    def __truediv__(self, key: str | int) -> Where:
        if isinstance(key, int):
            return Where(self.source, f"{self.path}[{key}]")
        return Where(self.source, f"{self.path}.{key}" if self.path else key)

    def error(self, problem: str) -> InputError:
        """The one-line error "SOURCE: field.path: problem" (to raise)."""
        place = f"{self.source}: {self.path}" if self.path else self.source
        return InputError(f"{place}: {problem}")

    def fail(self, problem: str) -> NoReturn:
        raise self.error(problem)


def describe(value: Any) -> str:
    """A short description of a value for an error message."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return f"a list of {len(value)}"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def expect_mapping(value: Any, where: Where) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        where.fail(f"must be a mapping, got {describe(value)}")
    for key in value:
        if not isinstance(key, str):
            (where / str(key)).fail("keys must be names (text)")
    return value


def expect_list(value: Any, where: Where) -> list[Any]:
    if not isinstance(value, list):
        where.fail(f"must be a list, got {describe(value)}")
    return value


def check_keys(mapping: Mapping[str, Any], allowed: Iterable[str], where: Where) -> None:
    """Unknown keys are errors, never silently ignored."""
    known = tuple(allowed)
    for key in mapping:
        if key not in known:
            (where / key).fail(f"unknown key (allowed: {', '.join(known)})")


TEXT_NUMBER_HINT = " (a number written as text)"


def expect_number(
    value: Any, where: Where, *, null_is_nan: bool = False, text_hint: str = TEXT_NUMBER_HINT
) -> float:
    """A finite number (int or float, never bool); null becomes NaN only where allowed.

    ``text_hint`` is added to the message when the value is text that reads as a number.
    """
    if value is None and null_is_nan:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, int | float):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
                hint = text_hint
            except ValueError:
                pass
        kind = "a number or null" if null_is_nan else "a number"
        where.fail(f"must be {kind}, got {describe(value)}{hint}")
    number = float(value)
    if not math.isfinite(number):
        where.fail(f"must be a finite number, got {describe(value)}")
    return number


def expect_integer(value: Any, where: Where, *, text_hint: str = TEXT_NUMBER_HINT) -> int:
    """A whole number; 3.0 is accepted (JSON writers may emit it), 3.5 is not."""
    number = expect_number(value, where, text_hint=text_hint)
    if not number.is_integer():
        where.fail(f"must be a whole number, got {describe(value)}")
    return int(number)


def expect_bool(value: Any, where: Where) -> bool:
    if not isinstance(value, bool):
        where.fail(f"must be true or false, got {describe(value)}")
    return value


def expect_string(value: Any, where: Where) -> str:
    if not isinstance(value, str):
        where.fail(f"must be text, got {describe(value)}")
    return value


def expect_choice(value: Any, choices: Iterable[str], where: Where) -> str:
    options = tuple(choices)
    text = expect_string(value, where)
    if text not in options:
        where.fail(f"{text!r} is not one of: {', '.join(options)}")
    return text


def check_latitude(value: float, where: Where) -> float:
    if not -90.0 <= value <= 90.0:
        where.fail(f"latitude {value!r} is outside [-90, 90]")
    return value


def check_longitude(value: float, where: Where) -> float:
    if not -180.0 <= value <= 180.0:
        where.fail(f"longitude {value!r} is outside [-180, 180]")
    return value


def require_keys(
    mapping: Mapping[str, Any], required: Iterable[str], optional: Iterable[str], where: Where
) -> Mapping[str, Any]:
    """``mapping`` with only the ``required`` and ``optional`` keys, every required one given."""
    required = tuple(required)
    check_keys(mapping, sorted((*required, *optional)), where)
    for key in required:
        if key not in mapping:
            (where / key).fail("missing")
    return mapping


def expect_vector(value: Any, where: Where, length: int) -> np.ndarray:
    """(length,) finite numbers from a list of exactly ``length`` of them."""
    if not isinstance(value, list | tuple):
        where.fail(f"must be a list of {length} numbers, got {describe(value)}")
    if len(value) != length:
        where.fail(f"must have {length} numbers, got {len(value)}")
    return np.array([expect_number(v, where / i) for i, v in enumerate(value)])


def expect_positive(value: Any, where: Where) -> float:
    number = expect_number(value, where)
    if number <= 0:
        where.fail(f"must be > 0, got {describe(value)}")
    return number


def expect_non_negative(value: Any, where: Where) -> float:
    number = expect_number(value, where)
    if number < 0:
        where.fail(f"must be >= 0, got {describe(value)}")
    return number

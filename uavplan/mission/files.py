"""Mission files by extension: ``.plan`` (QGroundControl) and ``.waypoints`` (QGC WPL 110)."""

from __future__ import annotations

import os
from pathlib import Path

from uavplan.errors import InputError
from uavplan.fileio import atomic_write_text
from uavplan.mission.items import Mission
from uavplan.mission.plan_file import WarningSink, format_plan, read_plan
from uavplan.mission.waypoints_file import format_waypoints, read_waypoints

PLAN_EXTENSION = ".plan"
WAYPOINTS_EXTENSION = ".waypoints"
MISSION_EXTENSIONS = (PLAN_EXTENSION, WAYPOINTS_EXTENSION)


def _extension(path: str | os.PathLike[str]) -> str:
    extension = Path(path).suffix.lower()
    if extension not in MISSION_EXTENSIONS:
        shown = repr(extension) if extension else "no extension"
        raise InputError(
            f"{os.fspath(path)}: {shown} is not a mission file type "
            f"(use {' or '.join(MISSION_EXTENSIONS)})"
        )
    return extension


def write_mission(path: str | os.PathLike[str], mission: Mission) -> None:
    """Write ``mission`` in the format the extension names, atomically."""
    text = format_plan(mission) if _extension(path) == PLAN_EXTENSION else format_waypoints(mission)
    try:
        atomic_write_text(path, text)
    except OSError as error:
        raise InputError(f"{os.fspath(path)}: cannot write: {error.strerror or error}") from None


def read_mission(
    path: str | os.PathLike[str],
    *,
    skip_complex_items: bool = False,
    on_warning: WarningSink | None = None,
) -> Mission:
    """Read a mission file by its extension; InputError (one line) on anything wrong.

    ``skip_complex_items`` and ``on_warning`` apply to .plan files (see plan_file).
    """
    if _extension(path) == PLAN_EXTENSION:
        return read_plan(path, skip_complex_items=skip_complex_items, on_warning=on_warning)
    return read_waypoints(path)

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


def dropped_by_waypoints(mission: Mission) -> str | None:
    """What a .waypoints file of ``mission`` leaves out (it holds the mission only), or None."""
    parts = []
    zones = len(mission.fence.polygons) + len(mission.fence.circles)
    if zones:
        parts.append(f"the geofence ({zones} zone{'s' if zones != 1 else ''})")
    if mission.rally:
        parts.append(f"{len(mission.rally)} rally point{'s' if len(mission.rally) != 1 else ''}")
    return " and ".join(parts) or None


def write_mission(
    path: str | os.PathLike[str],
    mission: Mission,
    *,
    on_warning: WarningSink | None = None,
) -> None:
    """Write ``mission`` in the format the extension names, atomically. A .waypoints file
    holds the mission only: ``on_warning`` hears what it leaves out."""
    plan = _extension(path) == PLAN_EXTENSION
    if not plan and on_warning is not None:
        dropped = dropped_by_waypoints(mission)
        if dropped is not None:
            on_warning(f"{os.fspath(path)}: a .waypoints file holds the mission only: "
                       f"{dropped} not written (a .plan keeps them)")
    text = format_plan(mission) if plan else format_waypoints(mission)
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

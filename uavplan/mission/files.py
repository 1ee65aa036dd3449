"""Mission files by extension: the one reader and the one writer every command uses.

``.plan`` (QGroundControl), ``.waypoints`` (QGC WPL 110), ``.json`` (uavplan's own: a plan
result, which holds the mission under ``"mission"``, or a mission file
``{"schema": 1, "mission": {...}}``; see :mod:`.serialize`) and ``.geojson`` (written only,
from a plan result and its world: see :mod:`.geojson`). :func:`mission_format` picks the
format from the extension, and refuses any other with one line.
"""

from __future__ import annotations

import json
import os
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uavplan.errors import InputError
from uavplan.fields import Where
from uavplan.fileio import atomic_write_text, read_text_file

if TYPE_CHECKING:
    from uavplan.mission.items import Mission
    from uavplan.mission.plan_file import WarningSink
    from uavplan.world import World

# The formats' modules are imported by the functions that read or write them: `uavplan plan`
# names MissionFormat before it plans, and should not pay for three file formats to do so.

# Version of uavplan's own mission file (.json written by `download --output`), a key of it.
MISSION_FILE_SCHEMA = 1


class MissionFormat(str, Enum):
    """A mission file's format, named by its extension."""

    PLAN = ".plan"
    WAYPOINTS = ".waypoints"
    JSON = ".json"
    GEOJSON = ".geojson"


MISSION_EXTENSIONS = tuple(kind.value for kind in MissionFormat)
# The formats a mission can be read from (a .geojson is a map: written, never read).
READABLE_FORMATS = (MissionFormat.PLAN, MissionFormat.WAYPOINTS, MissionFormat.JSON)


def mission_format(
    path: str | os.PathLike[str],
    option: str | None = None,
    formats: tuple[MissionFormat, ...] = tuple(MissionFormat),
) -> MissionFormat:
    """The format ``path``'s extension names, one of ``formats``; InputError (one line, naming
    ``option`` when the path came from one) for any other extension."""
    extension = Path(path).suffix.lower()
    for kind in formats:
        if kind.value == extension:
            return kind
    shown = repr(extension) if extension else "no extension"
    prefix = f"{option}: " if option else ""
    names = [kind.value for kind in formats]
    raise InputError(
        f"{prefix}{os.fspath(path)}: unknown extension {shown} "
        f"(use {', '.join(names[:-1])} or {names[-1]})"
    )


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
    mission: Mission | None,
    *,
    document: dict[str, Any] | None = None,
    option: str | None = None,
    on_warning: WarningSink | None = None,
    world: World | None = None,
) -> None:
    """Write ``mission`` in the format the extension names, atomically.

    A .geojson file needs the plan result ``document`` and its ``world`` too.

    A .json file is ``document`` when given (a plan result, which holds the mission itself, or
    not when the plan was not solved), else uavplan's mission file. ``mission`` may be None
    only then. A .waypoints file holds the mission only: ``on_warning`` hears what it leaves
    out. ``option`` names the command-line option the path came from, in errors.
    """
    kind = mission_format(path, option)
    if kind is MissionFormat.JSON:
        from uavplan.mission.serialize import mission_to_dict

        if document is None:
            if mission is None:
                raise ValueError("write_mission: a .json file needs a mission or a document")
            mission_file = {"schema": MISSION_FILE_SCHEMA, "mission": mission_to_dict(mission)}
            text = json.dumps(mission_file, indent=2, allow_nan=False) + "\n"
        else:
            text = json.dumps(document, allow_nan=False) + "\n"
    elif mission is None:
        raise ValueError(f"write_mission: a {kind.value} file needs a mission")
    elif kind is MissionFormat.GEOJSON:
        if document is None or world is None:
            prefix = f"{option}: " if option else ""
            raise InputError(
                f"{prefix}{os.fspath(path)}: a .geojson file is written from a plan result "
                "(uavplan plan or uavplan export), not from a mission alone"
            )
        from uavplan.mission.geojson import format_geojson

        text = format_geojson(document, mission, world)
    elif kind is MissionFormat.PLAN:
        from uavplan.mission.plan_file import format_plan

        text = format_plan(mission)
    else:
        from uavplan.mission.waypoints_file import format_waypoints

        dropped = dropped_by_waypoints(mission)
        if dropped is not None and on_warning is not None:
            on_warning(
                f"{os.fspath(path)}: a .waypoints file holds the mission only: "
                f"{dropped} not written (a .plan keeps them)"
            )
        text = format_waypoints(mission)
    try:
        atomic_write_text(path, text)
    except OSError as error:
        prefix = f"{option}: " if option else ""
        raise InputError(
            f"{prefix}{os.fspath(path)}: cannot write: {error.strerror or error}"
        ) from None


def mission_from_document(data: Any, source: str) -> Mission:
    """The mission of a uavplan JSON document: a plan result or a mission file (the mission
    under ``"mission"``), or a bare mission dict; ``source`` names the document in errors."""
    from uavplan.mission.serialize import mission_from_dict

    if isinstance(data, dict) and "mission" in data:
        mission = mission_from_dict(data["mission"], f"{source}: mission")
        return _with_refusals(mission, data.get("refusals", []), source)
    if isinstance(data, dict) and "planner" in data:  # a plan result without a mission
        (Where(source) / "mission").fail("missing (was the plan solved?)")
    return mission_from_dict(data, source)


def _with_refusals(mission: Mission, refusals: Any, source: str) -> Mission:
    """A plan result's mission keeps the run's verdict (its ``refusals``): a result the run
    refused is refused again when uploaded or exported from the file."""
    from dataclasses import replace

    from uavplan.mission.items import Safety

    if not isinstance(refusals, list) or not all(isinstance(r, str) for r in refusals):
        (Where(source) / "refusals").fail("must be a list of strings")
    return replace(mission, safety=Safety(reasons=tuple(refusals))) if refusals else mission


def read_json_document(path: str | os.PathLike[str]) -> Any:
    """A uavplan JSON file's content; InputError (one line) when it is not JSON."""
    try:
        return json.loads(read_text_file(path))
    except json.JSONDecodeError as error:
        Where(os.fspath(path)).fail(
            f"not valid JSON: {error.msg} at line {error.lineno} column {error.colno}"
        )


def read_mission(
    path: str | os.PathLike[str],
    *,
    option: str | None = None,
    skip_complex_items: bool = False,
    on_warning: WarningSink | None = None,
) -> Mission:
    """Read a mission file by its extension; InputError (one line) on anything wrong.

    ``skip_complex_items`` and ``on_warning`` apply to .plan files (see plan_file).
    """
    if Path(path).suffix.lower() == MissionFormat.GEOJSON.value:
        prefix = f"{option}: " if option else ""
        raise InputError(
            f"{prefix}{os.fspath(path)}: a .geojson file is a map, not a mission to read"
        )
    kind = mission_format(path, option, READABLE_FORMATS)
    if kind is MissionFormat.JSON:
        return mission_from_document(read_json_document(path), os.fspath(path))
    if kind is MissionFormat.PLAN:
        from uavplan.mission.plan_file import read_plan

        return read_plan(path, skip_complex_items=skip_complex_items, on_warning=on_warning)
    from uavplan.mission.waypoints_file import read_waypoints

    return read_waypoints(path)

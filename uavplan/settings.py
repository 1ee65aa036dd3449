"""Run choices: one layer of what to plan and how (planner, budget, post-processing), and the
one place every default is defined.

A run is set by layers, later ones winning field by field: ``DEFAULTS`` < ``MISSION_FILE``
(only when a mission file is given) < the mission file's own ``planner:``/``postprocess:``
sections < the command line (or a script's overrides). A field left ``None`` in a layer is
"not chosen here". ``uavplan.run.RunSettings.resolve`` merges the layers, once.

This module knows nothing of planners or missions (it is imported by the mission-file reader
and by the run API alike).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType


@dataclass(frozen=True)
class RunChoices:
    """One layer of run choices; ``None``: not chosen in this layer.

    ``iterations``/``time_s`` are the sample and time budget (both unset: search's default
    budget); ``params`` maps planner parameter names to numbers and is merged name by name
    (a later layer adds to or replaces an earlier one's names). ``spacing`` (metres) and
    ``max_waypoints`` unset in every layer: automatic.
    """

    planner: str | None = None
    seed: int | None = None
    iterations: int | None = None
    time_s: float | None = None
    first_solution: bool | None = None
    params: Mapping[str, float] | None = None
    prune: bool | None = None
    smooth: bool | None = None
    spacing: float | None = None
    max_waypoints: int | None = None
    adaptive: bool | None = None
    strict: bool | None = None
    altitude_frame: str | None = None  # relative | amsl | terrain (uavplan.mission.altitude)
    engine: str | None = None  # auto | numpy | compiled (uavplan.engines)


# Every default of a run, defined here only.
DEFAULTS = RunChoices(
    planner="baifr",
    seed=0,  # fixed by default: the same input gives the same path
    first_solution=False,
    params=MappingProxyType({}),
    prune=True,
    smooth=True,
    adaptive=False,
    strict=False,
    altitude_frame="relative",
    engine="auto",
)

# A mission file describes a mission to be flown: its yaw/pitch limits are enforced (--strict)
# unless the file says `postprocess: {strict: false}` or the command line --no-strict.
MISSION_FILE = RunChoices(strict=True)


def merge(*layers: RunChoices) -> RunChoices:
    """The layers merged, later ones winning field by field (``params`` name by name)."""
    merged: dict[str, object] = {}
    params: dict[str, float] = {}
    for layer in layers:
        for item in dataclasses.fields(layer):
            value = getattr(layer, item.name)
            if value is None:
                continue
            if item.name == "params":
                params.update(value)
            else:
                merged[item.name] = value
    return RunChoices(**merged, params=MappingProxyType(params))

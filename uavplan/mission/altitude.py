"""Altitude frames: the frame a mission's positioned items carry their altitude in.

- ``relative``: MAV_FRAME_GLOBAL_RELATIVE_ALT (3), metres above home (what build_mission
  writes: the world's z, about home).
- ``amsl``: MAV_FRAME_GLOBAL (0), metres above mean sea level: home's AMSL altitude plus the
  relative one (with a geo-referenced world, z = 0 is the origin's ``alt_amsl``), as
  QGroundControl's "calculated above terrain" mode sends it.
- ``terrain``: MAV_FRAME_GLOBAL_TERRAIN_ALT (10), metres above the DEM under each item;
  ArduPilot only (PX4 flies no terrain frame in missions).

An item's altitude goes through AMSL: AMSL = alt + home's AMSL (relative), alt (amsl), or
alt + the ground's AMSL under the item (terrain). A landing touches down where it is: its
altitude is 0 in the relative and terrain frames and home's AMSL in amsl (as a relative 0
reads; ArduPilot and PX4 land where they are and do not use it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from uavplan.errors import InputError
from uavplan.mission.items import PX4, Command, Frame, Mission, e7_to_degrees

if TYPE_CHECKING:
    from uavplan.world import World

ALTITUDE_FRAMES = {
    "relative": int(Frame.GLOBAL_RELATIVE_ALT),
    "amsl": int(Frame.GLOBAL),
    "terrain": int(Frame.GLOBAL_TERRAIN_ALT),
}
# The _INT twins (5, 6, 11) read from files or the wire are the same frames.
_PLAIN = {5: 0, 6: 3, 11: 10}

# (N,) latitudes, (N,) longitudes in degrees -> (N,) the ground's AMSL altitude in metres.
GroundAmsl = Callable[[np.ndarray, np.ndarray], np.ndarray]


def check_altitude_frame(name: str, firmware: str, where: str) -> None:
    """One InputError line naming ``where`` when ``name`` is no altitude frame, or one that
    ``firmware`` cannot fly."""
    if name not in ALTITUDE_FRAMES:
        raise InputError(f"{where}: must be one of {', '.join(ALTITUDE_FRAMES)}, got {name!r}")
    if name == "terrain" and firmware == PX4:
        raise InputError(
            f"{where}: terrain (MAV_FRAME_GLOBAL_TERRAIN_ALT, 10) is ArduPilot only: PX4 flies "
            "no terrain frame in missions; use amsl or relative"
        )


def in_altitude_frame(
    mission: Mission, name: str, ground: GroundAmsl | None, where: str
) -> Mission:
    """``mission`` with every positioned item's altitude in the frame ``name`` (a key of
    ALTITUDE_FRAMES). ``ground`` gives the ground's AMSL altitude under items; it is needed
    for the terrain frame and for items read in it (InputError naming ``where`` if missing)."""
    check_altitude_frame(name, mission.firmware, where)
    target = ALTITUDE_FRAMES[name]
    positioned = [k for k, item in enumerate(mission.items) if item.has_position]
    if not positioned:
        return mission
    items = [mission.items[k] for k in positioned]
    frames = np.array([_PLAIN.get(int(i.frame), int(i.frame)) for i in items])
    if target == Frame.GLOBAL_TERRAIN_ALT or (frames == Frame.GLOBAL_TERRAIN_ALT).any():
        if ground is None:
            raise InputError(
                f"{where}: the terrain altitude frame needs the ground's height: plan on a "
                "world with terrain (terrain: {file: DEM})"
            )
        lat = np.array([e7_to_degrees(i.lat_e7) for i in items])
        lon = np.array([e7_to_degrees(i.lon_e7) for i in items])
        under = np.asarray(ground(lat, lon), dtype=float)
    else:
        under = np.full(len(items), np.nan)
    home = float(mission.home.alt_amsl_m)
    alt = np.array([i.alt_m for i in items], dtype=float)
    amsl = np.select(
        [frames == Frame.GLOBAL_RELATIVE_ALT, frames == Frame.GLOBAL_TERRAIN_ALT],
        [alt + home, alt + under],
        alt,
    )
    new = np.select(
        [target == Frame.GLOBAL_RELATIVE_ALT, target == Frame.GLOBAL_TERRAIN_ALT],
        [amsl - home, amsl - under],
        amsl,
    )
    result = list(mission.items)
    for k, item, value in zip(positioned, items, new):
        if item.command == Command.NAV_LAND:
            value = home if target == Frame.GLOBAL else 0.0
        result[k] = replace(item, frame=target, alt_m=float(value))
    return replace(mission, items=tuple(result))


def world_ground(world: World) -> GroundAmsl | None:
    """The ground's AMSL altitude under latitudes and longitudes, from a world's terrain
    (None without terrain): the DEM as the world models it, plus the origin's ``alt_amsl``."""
    terrain, origin = world.terrain, world.origin
    if terrain is None or origin is None:
        return None
    from uavplan.mission.geo import geodetic_to_enu
    from uavplan.mission.items import Home

    anchor = Home.from_degrees(origin.lat, origin.lon, origin.alt_amsl)

    def ground(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
        points = np.column_stack([lat, lon, np.zeros(len(lat))])
        local = geodetic_to_enu(points, anchor)
        return terrain.ground(local[:, :2]) + origin.alt_amsl

    return ground

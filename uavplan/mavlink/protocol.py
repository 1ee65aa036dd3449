"""The mission protocol's vocabulary: result codes, mission types, frames, messages, ids.

Both sides use it: the ground station's machines (:mod:`.machines`) and the emulated vehicle
(:mod:`.vehicle`). MISSION_ITEM_INT carries the plain global frames (0, 3, 10); reading
accepts the superseded _INT twins (5, 6, 11) too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from uavplan.errors import InputError
from uavplan.mavlink.link import Session, mavlink_dialect
from uavplan.mission.items import Frame, MissionItem

# MAV_MISSION_RESULT values (common.xml).
MAV_MISSION_ACCEPTED = 0
MAV_MISSION_ERROR = 1
MAV_MISSION_UNSUPPORTED_FRAME = 2
MAV_MISSION_NO_SPACE = 4
MAV_MISSION_INVALID_PARAM1 = 6
MAV_MISSION_INVALID_SEQUENCE = 13
MAV_MISSION_DENIED = 14
MAV_MISSION_OPERATION_CANCELLED = 15
MAV_MISSION_TYPE_MISSION = 0
MAV_MISSION_TYPE_FENCE = 1
MAV_MISSION_TYPE_RALLY = 2
MISSION_TYPES = {
    "mission": MAV_MISSION_TYPE_MISSION,
    "fence": MAV_MISSION_TYPE_FENCE,
    "rally": MAV_MISSION_TYPE_RALLY,
}
MISSION_TYPE_NAMES = {number: name for name, number in MISSION_TYPES.items()}
MAV_CMD_REQUEST_MESSAGE = 512
MAVLINK_MSG_ID_HOME_POSITION = 242

# Global frames and their _INT twins. common.xml marks the _INT ones (5, 6, 11) superseded
# since 2024-03 ("use MAV_FRAME_GLOBAL_RELATIVE_ALT in COMMAND_INT (and elsewhere) as a
# synonymous replacement"), and QGroundControl sends the plain ones: so does uavplan.
# Readers accept both: PX4 still reports the _INT twins.
MAV_FRAME_GLOBAL_INT = 5
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10
MAV_FRAME_GLOBAL_TERRAIN_ALT_INT = 11
_TO_INT_FRAME = {
    Frame.GLOBAL: MAV_FRAME_GLOBAL_INT,
    Frame.GLOBAL_RELATIVE_ALT: MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT: MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}
_FROM_INT_FRAME = {wire: int(plain) for plain, wire in _TO_INT_FRAME.items()}
GLOBAL_FRAMES = frozenset(_TO_INT_FRAME) | frozenset(_FROM_INT_FRAME)


def mission_result_name(code: int) -> str:
    """``MAV_MISSION_NO_SPACE`` for 4, and so on (from pymavlink's copy of common.xml)."""
    entry = mavlink_dialect().enums["MAV_MISSION_RESULT"].get(code)
    if entry is None or entry.name.endswith("ENUM_END"):
        return f"MAV_MISSION_RESULT {code}"
    return str(entry.name)


def mission_result_text(code: int) -> str:
    """The name and the spec's one-line description: 'MAV_MISSION_DENIED (Not accepting ...)'."""
    entry = mavlink_dialect().enums["MAV_MISSION_RESULT"].get(code)
    name = mission_result_name(code)
    description = (entry.description or "").strip().rstrip(".") if entry is not None else ""
    return f"{name} ({description})" if description else name


def normalise_frame(frame: int) -> int:
    """MAV_FRAME_GLOBAL_RELATIVE_ALT_INT -> MAV_FRAME_GLOBAL_RELATIVE_ALT, and so on."""
    return _FROM_INT_FRAME.get(int(frame), int(frame))


def wire_frame(frame: int) -> int:
    """The frame uavplan's MISSION_ITEM_INT carries: the plain global frame (0, 3, 10)."""
    return normalise_frame(frame)


def int_frame(frame: int) -> int:
    """The superseded _INT twin of a global frame (what PX4 reports; the emulator copies it)."""
    return _TO_INT_FRAME.get(normalise_frame(frame), int(frame))


@dataclass(frozen=True)
class Peer:
    """Our ids and the vehicle's, for addressing and for filtering what we hear."""

    system: int
    component: int
    target_system: int
    target_component: int

    @classmethod
    def of(cls, session: Session) -> Peer:
        link, vehicle = session.link, session.vehicle
        return cls(link.source_system, link.source_component, vehicle.system, vehicle.component)

    def accepts(self, msg: Any) -> bool:
        """From our vehicle and addressed to us (or to all); the mission type is the machine's."""
        if msg.get_srcSystem() != self.target_system:
            return False
        if msg.get_srcComponent() != self.target_component:
            return False
        if getattr(msg, "target_system", 0) not in (0, self.system):
            return False
        return getattr(msg, "target_component", 0) in (0, self.component)


def item_message(
    dialect: Any,
    peer: Peer,
    seq: int,
    item: MissionItem,
    mission_type: int = MAV_MISSION_TYPE_MISSION,
) -> Any:
    return dialect.MAVLink_mission_item_int_message(
        peer.target_system,
        peer.target_component,
        seq,
        wire_frame(item.frame),
        int(item.command),
        1 if seq == 0 else 0,
        1 if item.autocontinue else 0,
        *(float(p) for p in item.params),
        int(item.lat_e7),
        int(item.lon_e7),
        float(item.alt_m),
        mission_type,
    )


def item_from_message(msg: Any) -> MissionItem:
    """A MissionItem from MISSION_ITEM_INT (or the legacy float MISSION_ITEM)."""
    frame = int(msg.frame)
    if msg.get_type() == "MISSION_ITEM":
        if frame in GLOBAL_FRAMES:
            x, y = int(round(msg.x * 1e7)), int(round(msg.y * 1e7))
        else:
            x, y = int(msg.x), int(msg.y)
    else:
        x, y = int(msg.x), int(msg.y)
    return MissionItem(
        command=int(msg.command),
        frame=normalise_frame(frame),
        params=(float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4)),
        lat_e7=x,
        lon_e7=y,
        alt_m=float(msg.z),
        autocontinue=bool(msg.autocontinue),
    )


def check_items(items: Sequence[MissionItem], what: str = "mission") -> None:
    """Refuse locally what MISSION_ITEM_INT cannot carry, before anything is sent."""
    if len(items) > 0xFFFF:
        raise InputError(f"a {what} holds at most 65535 items, this one {len(items)}")
    for seq, item in enumerate(items):
        where = f"{what} item {seq}"
        if not 0 <= int(item.command) <= 0xFFFF:
            raise InputError(f"{where}: command {item.command} is not a MAV_CMD (0..65535)")
        if not 0 <= int(item.frame) <= 0xFF:
            raise InputError(f"{where}: frame {item.frame} is not a MAV_FRAME (0..255)")
        for name in ("lat_e7", "lon_e7"):
            if not -(2**31) <= int(getattr(item, name)) < 2**31:
                raise InputError(f"{where}: {name} does not fit in int32")
        if item.has_position and int(item.frame) in GLOBAL_FRAMES:
            if not -900_000_000 <= item.lat_e7 <= 900_000_000:
                raise InputError(f"{where}: latitude {item.lat_e7 / 1e7} is outside -90..90")
            if not -1_800_000_000 <= item.lon_e7 <= 1_800_000_000:
                raise InputError(f"{where}: longitude {item.lon_e7 / 1e7} is outside -180..180")
        if not math.isfinite(item.alt_m):
            raise InputError(f"{where}: altitude: must be a finite number, got {item.alt_m}")

"""Firmware policy: what one autopilot does differently from the plain spec.

ArduPilot keeps the home position at seq 0 of the mission type (not of the fence or rally
types), so the uploader writes a home item there and the verify step does not compare it
(the vehicle keeps its own home). PX4, and any autopilot that is neither, gets the plain spec.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from uavplan.errors import InputError
from uavplan.mavlink.protocol import (
    MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION,
    MAV_MISSION_TYPE_RALLY,
    normalise_frame,
)
from uavplan.mission.fence import fence_items, rally_items
from uavplan.mission.items import (
    ARDUPILOT,
    PX4,
    Command,
    Frame,
    Home,
    Mission,
    MissionItem,
)


def home_item(home: Home) -> MissionItem:
    """The item ArduPilot keeps at seq 0: a waypoint at home, altitude AMSL."""
    return MissionItem(
        command=Command.NAV_WAYPOINT,
        frame=Frame.GLOBAL,
        params=(0.0, 0.0, 0.0, 0.0),
        lat_e7=home.lat_e7,
        lon_e7=home.lon_e7,
        alt_m=float(home.alt_amsl_m),
        autocontinue=True,
    )


@dataclass(frozen=True)
class FirmwarePolicy:
    """What one autopilot does differently from the plain spec.

    ``rerequest_s`` and ``give_up_s``: how often the vehicle re-requests an item it is
    waiting for and how long it waits before it abandons an upload (ArduPilot 1 s and 8 s,
    PX4 0.25 s and 5 s; the source lines are in :mod:`uavplan.emulator.behaviour`). MAVSDK's
    server, which reports no autopilot and so gets the PX4 policy, re-requests every 0.5 s and
    gives up after 2.5 s.
    """

    name: str
    home_at_seq0: bool
    rerequest_s: float
    give_up_s: float

    @property
    def silence_s(self) -> float:
        """How long an upload waits for the vehicle's next request before it restarts: four
        of its re-request intervals, and never longer than the vehicle itself waits. A restart
        while the vehicle is still there costs little: PX4 and MAVSDK answer the new
        MISSION_COUNT with an error or not at all and go on requesting, which is served."""
        return min(self.give_up_s, 4.0 * self.rerequest_s)

    def has_home(self, mission_type: int) -> bool:
        """Whether seq 0 of ``mission_type`` is the vehicle's home (ArduPilot's mission only)."""
        return self.home_at_seq0 and mission_type == MAV_MISSION_TYPE_MISSION

    def wire_items(
        self, mission: Mission, mission_type: int = MAV_MISSION_TYPE_MISSION
    ) -> tuple[MissionItem, ...]:
        """The items of ``mission_type`` as uploaded: ArduPilot gets the mission's home at
        seq 0 of the mission type, PX4 does not; fence and rally never do."""
        if mission_type == MAV_MISSION_TYPE_FENCE:
            return fence_items(mission.fence)
        if mission_type == MAV_MISSION_TYPE_RALLY:
            return rally_items(mission.rally)
        if self.name == PX4 and any(
            normalise_frame(item.frame) == Frame.GLOBAL_TERRAIN_ALT for item in mission.items
        ):
            # Before anything is sent: PX4 has no terrain frame in missions.
            raise InputError(
                f"mission: items in MAV_FRAME_GLOBAL_TERRAIN_ALT (10) cannot be flown by "
                f"{self.name}, which has no terrain frame in missions; export the mission "
                "with --altitude-frame amsl or relative"
            )
        if self.home_at_seq0:
            return (home_item(mission.home), *mission.items)
        return tuple(mission.items)

    def split_home(
        self, wire: Sequence[MissionItem]
    ) -> tuple[tuple[MissionItem, ...], Home | None]:
        """The mission items and, for ArduPilot, the home the vehicle holds at seq 0."""
        if not self.home_at_seq0 or not wire:
            return tuple(wire), None
        first = wire[0]
        home = None
        if (first.lat_e7, first.lon_e7) != (0, 0) and normalise_frame(first.frame) == Frame.GLOBAL:
            home = Home(first.lat_e7, first.lon_e7, float(first.alt_m))
        return tuple(wire[1:]), home


ARDUPILOT_POLICY = FirmwarePolicy(ARDUPILOT, home_at_seq0=True, rerequest_s=1.0, give_up_s=8.0)
PX4_POLICY = FirmwarePolicy(PX4, home_at_seq0=False, rerequest_s=0.25, give_up_s=5.0)


def policy_for(firmware: str) -> FirmwarePolicy:
    if firmware == ARDUPILOT:
        return ARDUPILOT_POLICY
    if firmware == PX4:
        return PX4_POLICY
    raise InputError(f"unknown firmware {firmware!r}; use ardupilot or px4")

"""Helpers for the MAVLink tests: missions, fast options, emulated vehicles on free ports.

Every vehicle binds ``udpin:127.0.0.1:0`` (the kernel picks a free port), so tests can run
side by side. Timeouts are short (loopback answers in well under a millisecond) and set
explicitly, so every bound a test checks is the one it configured.
"""

from __future__ import annotations

import math

from uavplan.mavlink.link import ConnectOptions
from uavplan.mavlink.transfer import TransferOptions
from uavplan.mavlink.vehicle import EmulatedVehicle, Faults, VehicleOptions
from uavplan.mission.items import PX4, Command, Frame, Home, Mission, MissionItem

MISSION_HOME = Home.from_degrees(-35.3600000, 149.1600000, 600.0)
VEHICLE_HOME = Home.from_degrees(-35.3632610, 149.1652300, 584.0)  # differs on purpose

FAST = TransferOptions(timeout=0.1, item_timeout=0.01, retries=5)
PATIENT = TransferOptions(timeout=0.1, item_timeout=0.01, retries=25)  # for lossy links
CONNECT = ConnectOptions(heartbeat_timeout=3.0)


def make_mission(count: int, firmware: str = PX4) -> Mission:
    """Takeoff, waypoints (a speed change among them), land: ``count`` items in all.

    Coordinates step by odd amounts of 1e-7 degree and altitudes by odd centimetres, so an
    item out of place or rounded shows; one param is NaN (yaw unset), as in QGC plans.
    """
    assert count >= 3
    items = [
        MissionItem(
            Command.NAV_TAKEOFF,
            Frame.GLOBAL_RELATIVE_ALT,
            (0.0, 0.0, 0.0, math.nan),
            MISSION_HOME.lat_e7,
            MISSION_HOME.lon_e7,
            10.0,
        )
    ]
    for index in range(count - 2):
        if index % 25 == 7:
            items.append(MissionItem(Command.DO_CHANGE_SPEED, Frame.MISSION, (1.0, 4.5, -1.0, 0.0)))
            continue
        items.append(
            MissionItem(
                Command.NAV_WAYPOINT,
                Frame.GLOBAL_RELATIVE_ALT,
                (0.0, 0.5 + index % 3, 0.0, math.nan),
                MISSION_HOME.lat_e7 + 137 * index + 1,
                MISSION_HOME.lon_e7 - 211 * index - 3,
                12.0 + 0.07 * index,
            )
        )
    items.append(
        MissionItem(
            Command.NAV_LAND,
            Frame.GLOBAL_RELATIVE_ALT,
            (0.0, 0.0, 0.0, math.nan),
            MISSION_HOME.lat_e7,
            MISSION_HOME.lon_e7,
            0.0,
        )
    )
    return Mission(items=tuple(items), home=MISSION_HOME, firmware=firmware)


def vehicle_options(
    firmware: str, faults: Faults | None = None, **changes: object
) -> VehicleOptions:
    settings: dict[str, object] = {
        "firmware": firmware,
        "home": VEHICLE_HOME,
        "heartbeat_interval": 0.02,
        "item_timeout": 0.01,
        "transfer_timeout": 2.0,
        "faults": faults or Faults(),
    }
    settings.update(changes)
    return VehicleOptions(**settings)  # type: ignore[arg-type]


def address(vehicle: EmulatedVehicle) -> str:
    return f"udpout:127.0.0.1:{vehicle.port}"

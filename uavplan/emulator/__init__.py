"""The emulated vehicle: the vehicle side of the MAVLink mission protocol, as ArduPilot or
PX4 answer it (each difference a field of a :class:`VehicleBehaviour`, from their source),
with faults, on an injected clock. The ground side is :mod:`uavplan.mavlink`.

Nothing here is imported by the planner or by ``uavplan --help``.
"""

from uavplan.emulator.behaviour import (
    ARDUPILOT_BEHAVIOUR,
    BEHAVIOURS,
    PX4_BEHAVIOUR,
    VehicleBehaviour,
)
from uavplan.emulator.faults import REJECT_POINTS, Faults, Rejection
from uavplan.emulator.vehicle import EmulatedVehicle, VehicleEvent, VehicleOptions

__all__ = [
    "ARDUPILOT_BEHAVIOUR",
    "BEHAVIOURS",
    "PX4_BEHAVIOUR",
    "REJECT_POINTS",
    "EmulatedVehicle",
    "Faults",
    "Rejection",
    "VehicleBehaviour",
    "VehicleEvent",
    "VehicleOptions",
]

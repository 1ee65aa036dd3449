"""Fixtures shared by every test folder: a seeded generator; started emulated vehicles and
connected MAVLink sessions."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pytest
from support import address, vehicle_options

from uavplan.emulator import EmulatedVehicle, Faults
from uavplan.mavlink.link import ConnectOptions, Session, connect


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


VehicleFactory = Callable[..., EmulatedVehicle]


@pytest.fixture
def make_vehicle() -> Iterator[VehicleFactory]:
    """``make_vehicle(firmware, faults=None, **options)``: a started vehicle on a free port."""
    started: list[EmulatedVehicle] = []

    def factory(firmware: str, faults: Faults | None = None, **changes: object) -> EmulatedVehicle:
        vehicle = EmulatedVehicle("udpin:127.0.0.1:0", vehicle_options(firmware, faults, **changes))
        started.append(vehicle.start())
        return vehicle

    yield factory
    for vehicle in started:
        vehicle.stop()


@pytest.fixture
def open_session() -> Iterator[Callable[..., Session]]:
    """``open_session(vehicle, **connect_options)``: a connected session, closed afterwards."""
    sessions: list[Session] = []

    def factory(vehicle: EmulatedVehicle, **changes: object) -> Session:
        options = ConnectOptions(**{"heartbeat_timeout": 3.0, **changes})  # type: ignore[arg-type]
        session = connect(address(vehicle), options)
        sessions.append(session)
        return session

    yield factory
    for session in sessions:
        session.close()

"""The link: MAVLink 2 forced, our heartbeat from the start, finding and naming the vehicle."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uavplan.errors import LinkError
from uavplan.mavlink.link import (
    MAV_AUTOPILOT_INVALID,
    MAV_TYPE_GCS,
    ConnectOptions,
    Link,
    firmware_of_autopilot,
)
from uavplan.mission.items import ARDUPILOT, PX4

ROOT = Path(__file__).resolve().parents[2]


def run_fresh(script: str) -> str:
    """Run ``script`` in a new interpreter without MAVLINK20 set; return its stdout."""
    environment = {key: value for key, value in os.environ.items() if key != "MAVLINK20"}
    environment["PYTHONPATH"] = str(ROOT)
    done = subprocess.run(
        [sys.executable, "-c", script], env=environment, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_the_package_makes_pymavlink_speak_mavlink2():
    out = run_fresh(
        "import uavplan.mavlink.link as link\n"
        "from pymavlink import mavutil\n"
        "msg = mavutil.mavlink.MAVLink_mission_count_message(1, 1, 3, 0)\n"
        "print(mavutil.mavlink.WIRE_PROTOCOL_VERSION, msg.pack(mavutil.mavlink.MAVLink(None))[0])\n"
    )
    assert out == "2.0 253"  # 0xFD: a MAVLink 2 frame


def test_a_mavlink1_pymavlink_imported_earlier_is_switched_to_mavlink2():
    out = run_fresh(
        "from pymavlink import mavutil\n"
        "before = mavutil.mavlink.WIRE_PROTOCOL_VERSION\n"
        "from uavplan.mavlink.link import Link\n"
        "link = Link('udpout:127.0.0.1:9', heartbeat_interval=None)\n"
        "msg = link.dialect.MAVLink_mission_count_message(1, 1, 3, 0)\n"
        "print(before, msg.pack(link._conn.mav)[0])\n"
        "link.close()\n"
    )
    assert out == "1.0 253"


def test_our_heartbeat_goes_out_from_the_start_before_we_hear_anything():
    with Link("udpin:127.0.0.1:0", heartbeat_interval=None) as listener:  # a "vehicle"
        with Link(f"udpout:127.0.0.1:{listener.port}", heartbeat_interval=0.1):
            beats = []
            deadline = time.monotonic() + 0.45
            while time.monotonic() < deadline:
                msg = listener.recv(deadline - time.monotonic())
                if msg is not None and msg.get_type() == "HEARTBEAT":
                    beats.append(msg)
    assert 3 <= len(beats) <= 6
    assert all((b.type, b.autopilot) == (MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID) for b in beats)
    assert (beats[0].get_srcSystem(), beats[0].get_srcComponent()) == (255, 190)
    assert ConnectOptions().heartbeat_interval == 1.0  # once a second by default


def test_wait_vehicle_passes_over_ground_stations_and_other_components():
    with Link("udpin:127.0.0.1:0", heartbeat_interval=None) as gcs:
        others = [
            Link(
                f"udpout:127.0.0.1:{gcs.port}",
                source_system=254,
                source_component=190,
                heartbeat_interval=0.05,
            ),  # another ground station
            Link(
                f"udpout:127.0.0.1:{gcs.port}",
                source_system=1,
                source_component=100,
                heartbeat_interval=0.05,
                heartbeat=(30, MAV_AUTOPILOT_INVALID),
            ),  # a camera
        ]
        try:
            with pytest.raises(LinkError, match="no vehicle heartbeat"):
                gcs.wait_vehicle(ConnectOptions(heartbeat_timeout=0.3))
            with Link(
                f"udpout:127.0.0.1:{gcs.port}",
                source_system=1,
                source_component=1,
                heartbeat_interval=0.05,
                heartbeat=(2, 3),
            ):  # ArduPilot quadrotor
                vehicle = gcs.wait_vehicle(ConnectOptions(heartbeat_timeout=2.0))
        finally:
            for link in others:
                link.close()
    assert (vehicle.system, vehicle.component, vehicle.firmware) == (1, 1, ARDUPILOT)
    assert vehicle.autopilot_name == "MAV_AUTOPILOT_ARDUPILOTMEGA"


def test_firmware_from_the_heartbeat():
    assert firmware_of_autopilot(3) == ARDUPILOT
    assert firmware_of_autopilot(12) == PX4
    assert firmware_of_autopilot(0) is None  # generic: the plain-spec (PX4) policy applies


def test_a_serial_device_without_pyserial_is_a_clear_link_error():
    try:
        import serial  # noqa: F401
    except ImportError:
        with pytest.raises(LinkError, match="pyserial"):
            Link("/dev/ttyUSB-none", heartbeat_interval=None)
    else:
        with pytest.raises(LinkError, match="cannot open"):
            Link("/dev/ttyUSB-none", heartbeat_interval=None)


@pytest.mark.parametrize(
    "changes", [{"target_system": 0}, {"heartbeat_timeout": 0}, {"firmware": "inav"}]
)
def test_connect_options_are_checked(changes):
    from uavplan.errors import InputError

    with pytest.raises(InputError):
        ConnectOptions(**changes)

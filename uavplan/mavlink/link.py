"""The MAVLink link: a pymavlink connection, our ground-station heartbeat, and finding a vehicle.

A :class:`Link` owns one pymavlink connection. From the moment it opens it sends a
ground-station HEARTBEAT once a second from a background thread, because a vehicle that
listens (``udpin:`` on its side, when we use ``udpout:``) cannot answer before it has heard
us. :meth:`Link.wait_vehicle` waits, always with a deadline, for the heartbeat of an autopilot
and tells ArduPilot from PX4 by its ``autopilot`` field.

Every message in and out can be traced (``trace`` callback), which the CLI's ``--log`` uses.
Sends are serialised with a lock (the heartbeat thread sends too); receiving happens only in
the thread that drives a transfer.
"""

from __future__ import annotations

import os
import stat
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType, TracebackType
from typing import Any

import uavplan.mavlink  # noqa: F401  (sets MAVLINK20 before pymavlink is imported)
from uavplan.errors import InputError, LinkError
from uavplan.mavlink.options import MAV_COMP_ID_MISSIONPLANNER, ConnectOptions
from uavplan.mission.items import (
    ARDUPILOT,
    MAV_AUTOPILOT_ARDUPILOTMEGA,
    MAV_AUTOPILOT_PX4,
    PX4,
)

# MAVLink numbers used here (common.xml), named once.
MAV_TYPE_GCS = 6
MAV_AUTOPILOT_GENERIC = 0
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4
MAV_COMP_ID_AUTOPILOT1 = 1

Trace = Callable[[str], None]


def mavlink_dialect() -> ModuleType:
    """pymavlink's dialect module, made sure to speak MAVLink 2.

    If pymavlink was imported before ``MAVLINK20`` was set (by code outside uavplan), its
    dialect is MAVLink 1; reload it as MAVLink 2 rather than silently dropping
    ``mission_type``.
    """
    from pymavlink import mavutil

    if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":
        os.environ["MAVLINK20"] = "1"
        mavutil.set_dialect(mavutil.current_dialect)
    return mavutil.mavlink


def firmware_of_autopilot(autopilot: int) -> str | None:
    """'ardupilot' or 'px4' for a HEARTBEAT's ``autopilot`` field; None for any other."""
    if autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
        return ARDUPILOT
    if autopilot == MAV_AUTOPILOT_PX4:
        return PX4
    return None


def autopilot_name(autopilot: int) -> str:
    enum = mavlink_dialect().enums.get("MAV_AUTOPILOT", {})
    entry = enum.get(autopilot)
    return entry.name if entry is not None else f"MAV_AUTOPILOT {autopilot}"


@dataclass(frozen=True)
class VehicleInfo:
    """The vehicle found by its heartbeat, and the firmware policy chosen for it."""

    system: int
    component: int
    autopilot: int
    vehicle_type: int
    firmware: str
    firmware_overridden: bool

    @property
    def autopilot_name(self) -> str:
        return autopilot_name(self.autopilot)

    @property
    def detected_firmware(self) -> str | None:
        return firmware_of_autopilot(self.autopilot)


def check_connection_string(connection: str) -> None:
    """Reject what pymavlink would open as something other than a link (a log file)."""
    if not connection or connection != connection.strip():
        raise InputError(f"connection string {connection!r} is empty or has spaces around it")
    try:
        mode = os.stat(connection).st_mode
    except (OSError, ValueError):
        return
    if stat.S_ISREG(mode):
        raise InputError(
            f"connection {connection!r} is a regular file; give a link such as "
            "udpin:0.0.0.0:14550, udpout:127.0.0.1:14550, tcp:127.0.0.1:5760 or a serial device"
        )


def _is_serial(connection: str) -> bool:
    prefixes = ("tcp:", "tcpin:", "udp:", "udpin:", "udpout:", "udpbcast:", "mcast:", "ws")
    return not connection.startswith(prefixes) and ":" not in connection


class Link:
    """One pymavlink connection with a ground-station heartbeat and an optional trace.

    Use as a context manager, or call :meth:`close`. ``port`` is the local port of a UDP or
    TCP socket (useful when binding port 0).
    """

    def __init__(
        self,
        connection: str,
        *,
        baud: int = 57600,
        source_system: int = 255,
        source_component: int = MAV_COMP_ID_MISSIONPLANNER,
        heartbeat_interval: float | None = 1.0,
        heartbeat: tuple[int, int] = (MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID),
        trace: Trace | None = None,
    ) -> None:
        check_connection_string(connection)
        self.connection = connection
        self.dialect = mavlink_dialect()
        self._trace = trace
        self._t0 = time.monotonic()
        self._send_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.source_system = source_system
        self.source_component = source_component
        self._heartbeat_fields = heartbeat
        self.home_position: Any = None  # the last HOME_POSITION heard, if any
        self._conn = self._open(connection, baud, source_system, source_component)
        if heartbeat_interval is not None:
            self._thread = threading.Thread(
                target=self._heartbeat_loop,
                args=(heartbeat_interval,),
                name=f"uavplan-heartbeat-{connection}",
                daemon=True,
            )
            self._thread.start()

    @staticmethod
    def _open(connection: str, baud: int, source_system: int, source_component: int) -> Any:
        from pymavlink import mavutil

        if _is_serial(connection):
            try:
                import serial  # noqa: F401
            except ImportError as exc:
                raise LinkError(
                    f"cannot open serial device {connection}: pyserial is not installed "
                    "(pip install pyserial)"
                ) from exc
        try:
            return mavutil.mavlink_connection(
                connection,
                baud=baud,
                source_system=source_system,
                source_component=source_component,
                retries=0,
                autoreconnect=False,
            )
        except Exception as exc:  # pymavlink raises OSError, ValueError, SerialException...
            raise LinkError(f"cannot open {connection}: {exc}") from exc

    # -- plumbing -------------------------------------------------------------------------

    @property
    def port(self) -> int | None:
        for name in ("port", "listen"):
            sock = getattr(self._conn, name, None)
            if sock is not None and hasattr(sock, "getsockname"):
                try:
                    return int(sock.getsockname()[1])
                except OSError:
                    return None
        return None

    def elapsed(self) -> float:
        return time.monotonic() - self._t0

    def _log(self, direction: str, msg: Any) -> None:
        if self._trace is not None:
            self._trace(f"{self.elapsed():10.4f} {direction} {msg}")

    def send(self, msg: Any) -> None:
        """Send one pymavlink message object (thread-safe)."""
        with self._send_lock:
            try:
                self._conn.mav.send(msg)
            except OSError as exc:
                raise LinkError(f"cannot send on {self.connection}: {exc}") from exc
        self._log("TX", msg)

    def recv(self, timeout: float) -> Any | None:
        """The next well-formed message, or None once ``timeout`` seconds pass."""
        deadline = time.monotonic() + max(0.0, timeout)
        while True:
            try:
                msg = self._conn.recv_msg()
            except OSError as exc:
                raise LinkError(f"cannot read from {self.connection}: {exc}") from exc
            if msg is not None:
                if msg.get_type() == "BAD_DATA":
                    continue
                if msg.get_type() == "HOME_POSITION":
                    self.home_position = msg
                self._log("RX", msg)
                return msg
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            self._conn.select(min(remaining, 0.1))

    def _heartbeat_loop(self, interval: float) -> None:
        kind, autopilot = self._heartbeat_fields
        while not self._stop.is_set():
            msg = self.dialect.MAVLink_heartbeat_message(kind, autopilot, 0, 0, MAV_STATE_ACTIVE, 3)
            try:
                self.send(msg)
            except LinkError:
                pass  # the transfer's own send reports a dead link
            self._stop.wait(interval)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        with self._send_lock:
            try:
                self._conn.close()
            except Exception:
                pass

    def __enter__(self) -> Link:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- finding the vehicle ----------------------------------------------------------------

    def wait_vehicle(self, options: ConnectOptions) -> VehicleInfo:
        """Wait up to ``options.heartbeat_timeout`` for an autopilot's HEARTBEAT.

        Ground stations and components that are no autopilot (MAV_AUTOPILOT_INVALID) are
        passed over; ``target_system``/``target_component`` pick one vehicle among several.
        """
        deadline = time.monotonic() + options.heartbeat_timeout
        heard: set[tuple[int, int]] = set()
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                break
            msg = self.recv(remaining)
            if msg is None or msg.get_type() != "HEARTBEAT":
                continue
            system, component = msg.get_srcSystem(), msg.get_srcComponent()
            if msg.autopilot == MAV_AUTOPILOT_INVALID or msg.type == MAV_TYPE_GCS:
                continue
            if (system, component) == (self.source_system, self.source_component):
                continue  # our own heartbeat, echoed by a broadcast link
            heard.add((system, component))
            if options.target_system is not None and system != options.target_system:
                continue
            if options.target_component is not None and component != options.target_component:
                continue
            detected = firmware_of_autopilot(msg.autopilot)
            firmware = options.firmware or detected or PX4
            return VehicleInfo(
                system=system,
                component=component,
                autopilot=int(msg.autopilot),
                vehicle_type=int(msg.type),
                firmware=firmware,
                firmware_overridden=options.firmware is not None,
            )
        wanted = ""
        if options.target_system is not None or options.target_component is not None:
            wanted = (
                f" from system {options.target_system or 'any'}"
                f" component {options.target_component or 'any'}"
            )
        others = ""
        if heard:
            listed = ", ".join(f"{s}/{c}" for s, c in sorted(heard))
            others = f" (heard other autopilots, system/component: {listed})"
        raise LinkError(
            f"no vehicle heartbeat{wanted} on {self.connection} within "
            f"{options.heartbeat_timeout:g} s{others}"
        )


@dataclass
class Session:
    """An open link and the vehicle found on it. Close it (or use ``with``) when done."""

    link: Link
    vehicle: VehicleInfo

    def close(self) -> None:
        self.link.close()

    def __enter__(self) -> Session:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def connect(
    connection: str, options: ConnectOptions | None = None, *, trace: Trace | None = None
) -> Session:
    """Open ``connection``, start our heartbeat and wait for a vehicle (with a deadline)."""
    options = options or ConnectOptions()
    link = Link(
        connection,
        baud=options.baud,
        source_system=options.source_system,
        source_component=options.source_component,
        heartbeat_interval=options.heartbeat_interval,
        trace=trace,
    )
    try:
        vehicle = link.wait_vehicle(options)
    except BaseException:
        link.close()
        raise
    return Session(link, vehicle)

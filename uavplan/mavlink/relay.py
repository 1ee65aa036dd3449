"""A lossy UDP relay between a ground station and a vehicle, for the benchmark.

It knows nothing of MAVLink or of uavplan's client: every datagram is lost, duplicated or
delayed (which reorders) with the given probabilities, each way alike, from one
``random.Random(seed)``. The ground station sends to :attr:`LossyRelay.port`; the relay
forwards to the vehicle's UDP port from a socket of its own and sends the vehicle's answers
back to wherever the ground station last sent from. So a vehicle that uavplan did not write
(MAVSDK's MissionRawServer) meets the same faults as uavplan's emulator.

    with LossyRelay(vehicle_port, RelayFaults(loss=0.2, duplicate=0.05, delay=0.1)) as relay:
        connect(f"udpout:127.0.0.1:{relay.port}")
"""

from __future__ import annotations

import heapq
import itertools
import random
import select
import socket
import threading
import time
from dataclasses import dataclass
from types import TracebackType

from uavplan.errors import InputError


@dataclass(frozen=True)
class RelayFaults:
    """Per datagram, each way: ``loss``, ``duplicate`` and ``delay`` probabilities; a delayed
    datagram waits uniformly up to ``max_delay_s``."""

    loss: float = 0.0
    duplicate: float = 0.0
    delay: float = 0.0
    max_delay_s: float = 0.1

    def __post_init__(self) -> None:
        for name in ("loss", "duplicate", "delay"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise InputError(f"relay {name} must be a probability in [0, 1), not {value!r}")
        if self.max_delay_s < 0:
            raise InputError(f"relay max_delay_s must be >= 0, not {self.max_delay_s!r}")


class LossyRelay:
    """Relay datagrams between the ground station and ``127.0.0.1:vehicle_port``; ``faults``
    may be replaced while it runs (a clean upload, then a lossy download)."""

    def __init__(
        self, vehicle_port: int, faults: RelayFaults | None = None, *, seed: int = 0
    ) -> None:
        self.faults = faults or RelayFaults()
        self._rng = random.Random(seed)
        self._vehicle = ("127.0.0.1", vehicle_port)
        self._front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._front.bind(("127.0.0.1", 0))
        self._back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._back.bind(("127.0.0.1", 0))
        self._gcs: tuple[str, int] | None = None
        self._delayed: list[tuple[float, int, socket.socket, tuple[str, int], bytes]] = []
        self._order = itertools.count()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.counts = {"passed": 0, "lost": 0, "duplicated": 0, "delayed": 0}

    @property
    def port(self) -> int:
        """Where the ground station sends."""
        return int(self._front.getsockname()[1])

    def start(self) -> LossyRelay:
        if self._thread is None:
            self._thread = threading.Thread(target=self._loop, name="uavplan-relay", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self._front.close()
        self._back.close()

    def __enter__(self) -> LossyRelay:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    def _loop(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            while self._delayed and self._delayed[0][0] <= now:
                _, _, out, to, data = heapq.heappop(self._delayed)
                self._send(out, to, data)
            wait = 0.05 if not self._delayed else max(0.0, self._delayed[0][0] - now)
            ready, _, _ = select.select([self._front, self._back], [], [], min(wait, 0.05))
            for sock in ready:
                try:
                    data, sender = sock.recvfrom(65535)
                except OSError:
                    continue
                if sock is self._front:
                    self._gcs = sender
                    self._pass(data, self._back, self._vehicle)
                elif self._gcs is not None:
                    self._pass(data, self._front, self._gcs)

    def _pass(self, data: bytes, out: socket.socket, to: tuple[str, int]) -> None:
        faults, rng = self.faults, self._rng
        if rng.random() < faults.loss:
            self.counts["lost"] += 1
            return
        copies = 1
        if rng.random() < faults.duplicate:
            copies = 2
            self.counts["duplicated"] += 1
        for _ in range(copies):
            if rng.random() < faults.delay:
                self.counts["delayed"] += 1
                due = time.monotonic() + rng.uniform(0.0, faults.max_delay_s)
                heapq.heappush(self._delayed, (due, next(self._order), out, to, data))
            else:
                self._send(out, to, data)

    def _send(self, out: socket.socket, to: tuple[str, int], data: bytes) -> None:
        try:
            out.sendto(data, to)
            self.counts["passed"] += 1
        except OSError:
            pass  # the other side is gone: the benchmark is ending

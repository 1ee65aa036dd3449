"""The options of a link and of a transfer, with their defaults (defined here once).

Light on purpose: the CLI declares its connection options from these defaults, and
``uavplan --help`` must not pay for the link, the state machines or pymavlink.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uavplan.errors import InputError

MAV_COMP_ID_MISSIONPLANNER = 190  # common.xml: our component id as a ground station


@dataclass(frozen=True)
class ConnectOptions:
    """How to open the link and which vehicle to talk to.

    ``firmware`` overrides what the heartbeat says ('ardupilot' or 'px4'); ``None`` detects
    it. A vehicle whose heartbeat names neither (MAVSDK, a companion stack...) gets the
    standard, PX4-like policy: no home item at seq 0.
    """

    baud: int = 57600
    heartbeat_timeout: float = 5.0
    target_system: int | None = None
    target_component: int | None = None
    firmware: str | None = None
    source_system: int = 255
    source_component: int = MAV_COMP_ID_MISSIONPLANNER
    heartbeat_interval: float = 1.0

    def __post_init__(self) -> None:
        if self.baud <= 0:
            raise InputError(f"--baud: must be positive, got {self.baud}")
        if not self.heartbeat_timeout > 0:
            raise InputError(f"--heartbeat-timeout: must be positive, got {self.heartbeat_timeout}")
        if not self.heartbeat_interval > 0:
            raise InputError(f"heartbeat_interval: must be positive, got {self.heartbeat_interval}")
        for name in ("target_system", "target_component"):
            value = getattr(self, name)
            if value is not None and not 1 <= value <= 255:
                raise InputError(f"--{name.replace('_', '-')}: must be 1..255, got {value}")
        for name in ("source_system", "source_component"):
            value = getattr(self, name)
            if not 1 <= value <= 255:
                raise InputError(f"--{name.replace('_', '-')}: must be 1..255, got {value}")
        from uavplan.mission.items import FIRMWARES  # here: `uavplan --help` needs no items

        if self.firmware is not None and self.firmware not in FIRMWARES:
            raise InputError(
                f"--firmware: must be one of {', '.join(FIRMWARES)} (or auto), got {self.firmware!r}"
            )


@dataclass(frozen=True)
class TransferOptions:
    """Timeouts (seconds) and retries; the defaults are the mission protocol spec's."""

    timeout: float = 1.5
    item_timeout: float = 0.25
    retries: int = 5

    def __post_init__(self) -> None:
        for name in ("timeout", "item_timeout"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(
                    f"--{name.replace('_', '-')}: must be a positive number of seconds, got {value!r}"
                )
        if not isinstance(self.retries, int) or self.retries < 0:
            raise InputError(f"--retries: must be a whole number >= 0, got {self.retries!r}")

    @property
    def attempts(self) -> int:
        """How often one message is sent at most: the first time plus the retries."""
        return self.retries + 1

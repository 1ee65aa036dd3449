"""What goes wrong in the emulated vehicle: a refusal to give (:class:`Rejection`) and the
faults of its link and of the vehicle itself (:class:`Faults`)."""

from __future__ import annotations

from dataclasses import dataclass

from uavplan.errors import InputError
from uavplan.mavlink.protocol import MISSION_TYPES

REJECT_POINTS = ("count", "item", "download", "clear")


@dataclass(frozen=True)
class Rejection:
    """Answer MAV_MISSION_RESULT ``result`` at ``on``: the MISSION_COUNT of an upload, item
    ``seq`` of an upload, a download's MISSION_REQUEST_LIST, or a MISSION_CLEAR_ALL; of the
    mission type named ``mission_type`` ("mission", "fence", "rally"), or of any when None
    (a vehicle that refuses a fence: ``Rejection(MAV_MISSION_DENIED, mission_type="fence")``)."""

    result: int
    on: str = "count"
    seq: int = 0
    mission_type: str | None = None

    def applies(self, on: str, mission_type: int, seq: int = 0) -> bool:
        if self.on != on or (on == "item" and self.seq != seq):
            return False
        return self.mission_type is None or MISSION_TYPES[self.mission_type] == mission_type

    def __post_init__(self) -> None:
        if self.on not in REJECT_POINTS:
            raise InputError(
                f"a rejection applies to one of {', '.join(REJECT_POINTS)}, not {self.on!r}"
            )
        if not 1 <= self.result <= 255:
            raise InputError(
                f"a rejection needs a MAV_MISSION_RESULT other than accepted, not {self.result}"
            )
        if self.seq < 0:
            raise InputError(f"rejection seq must be >= 0, not {self.seq}")
        if self.mission_type is not None and self.mission_type not in MISSION_TYPES:
            raise InputError(
                f"a rejection's mission type is one of {', '.join(MISSION_TYPES)}, "
                f"not {self.mission_type!r}"
            )


@dataclass(frozen=True)
class Faults:
    """What goes wrong. Probabilities apply to each mission-protocol message."""

    loss_to_vehicle: float = 0.0
    loss_to_gcs: float = 0.0
    duplicate: float = 0.0
    delay: float = 0.0
    delay_s: tuple[float, float] = (0.002, 0.03)
    reject: Rejection | None = None
    silent: bool = False
    no_heartbeat: bool = False
    restart_after_items: int | None = None
    restart_downtime_s: float = 0.2
    corrupt_seq: int | None = None
    drop_final_acks: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("loss_to_vehicle", "loss_to_gcs", "duplicate", "delay"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and 0.0 <= value < 1.0):
                raise InputError(f"fault {name} must be a probability in [0, 1), not {value!r}")
        low, high = self.delay_s
        if not 0.0 <= low <= high:
            raise InputError(f"fault delay range must be 0 <= low <= high, not {self.delay_s}")
        if self.restart_after_items is not None and self.restart_after_items < 1:
            raise InputError("restart_after_items must be at least 1")
        if self.restart_downtime_s < 0:
            raise InputError("restart_downtime_s must be >= 0")
        if self.drop_final_acks < 0:
            raise InputError("drop_final_acks must be >= 0")

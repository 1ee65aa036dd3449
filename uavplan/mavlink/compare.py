"""Comparing what was sent with what the vehicle holds, item by item."""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from uavplan.errors import VehicleRefusedError
from uavplan.mavlink.protocol import normalise_frame
from uavplan.mission.items import MissionItem


@dataclass(frozen=True)
class ItemDifference:
    """One field where the vehicle holds something other than what was sent."""

    seq: int
    field: str
    sent: Any
    held: Any

    def __str__(self) -> str:
        return f"seq {self.seq} {self.field}: sent {self.sent!r}, vehicle holds {self.held!r}"


class VerifyError(VehicleRefusedError):
    """The read-back differs from what was sent (exit 1, like a refusal)."""

    def __init__(self, message: str, differences: tuple[ItemDifference, ...]) -> None:
        super().__init__(message)
        self.differences = differences


def _float32(value: float) -> float:
    try:
        return float(struct.unpack("<f", struct.pack("<f", value))[0])
    except OverflowError:
        return math.copysign(math.inf, value)


def _same_float32(sent: float, held: float) -> bool:
    a, b = _float32(sent), _float32(held)
    return (math.isnan(a) and math.isnan(b)) or a == b


ALTITUDE_TOLERANCE_M = 0.01


def compare_items(
    sent: Sequence[MissionItem], held: Sequence[MissionItem], *, skip_seq0: bool = False
) -> tuple[ItemDifference, ...]:
    """Every difference between what was sent and what the vehicle holds.

    command, autocontinue and x/y (1e-7 degree) must be equal; the frame equal up to the
    _INT twin; param1..4 equal as float32 (the wire's precision; NaN equals NaN); the
    altitude within 1 cm. With ``skip_seq0`` (ArduPilot) seq 0, the vehicle's own home, is
    not compared.
    """
    differences: list[ItemDifference] = []
    if len(sent) != len(held):
        differences.append(ItemDifference(-1, "count", len(sent), len(held)))
    for seq, (a, b) in enumerate(zip(sent, held, strict=False)):
        if skip_seq0 and seq == 0:
            continue
        if int(a.command) != int(b.command):
            differences.append(ItemDifference(seq, "command", int(a.command), int(b.command)))
        if normalise_frame(a.frame) != normalise_frame(b.frame):
            differences.append(ItemDifference(seq, "frame", int(a.frame), int(b.frame)))
        for index, (pa, pb) in enumerate(zip(a.params, b.params, strict=True), start=1):
            if not _same_float32(pa, pb):
                differences.append(ItemDifference(seq, f"param{index}", pa, pb))
        if int(a.lat_e7) != int(b.lat_e7):
            differences.append(ItemDifference(seq, "lat_e7 (x)", int(a.lat_e7), int(b.lat_e7)))
        if int(a.lon_e7) != int(b.lon_e7):
            differences.append(ItemDifference(seq, "lon_e7 (y)", int(a.lon_e7), int(b.lon_e7)))
        if not abs(float(a.alt_m) - float(b.alt_m)) <= ALTITUDE_TOLERANCE_M:
            differences.append(ItemDifference(seq, "alt_m (z)", a.alt_m, b.alt_m))
        if bool(a.autocontinue) != bool(b.autocontinue):
            differences.append(ItemDifference(seq, "autocontinue", a.autocontinue, b.autocontinue))
    return tuple(differences)

"""What an upload, a download or a clear did: one part per mission type (mission, fence,
rally), and the whole."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from uavplan.mavlink.link import VehicleInfo
from uavplan.mavlink.machines import TransferStats
from uavplan.mission.items import Mission, MissionItem

# How an upload's final MISSION_ACK went.
FINAL_ACK_RECEIVED = "received"
FINAL_ACK_LOST = "lost"  # and the read-back showed the vehicle holds exactly what was sent
FINAL_ACK_NONE = "not uploaded"  # the vehicle held the items already (read back equal)

# What the vehicle holds of one mission type once an upload ended (:class:`Holding`).
HOLDS_NEW = "new"  # exactly the items of this upload, read back
HOLDS_OTHER = "other"  # something else (its earlier items, or a part of a transfer)
HOLDS_UNKNOWN = "unknown"  # the read-back failed too


def vehicle_to_dict(vehicle: VehicleInfo) -> dict[str, Any]:
    """The vehicle as the commands' ``--json`` reports it."""
    return {
        "system": vehicle.system,
        "component": vehicle.component,
        "autopilot": vehicle.autopilot_name,
        "firmware": vehicle.firmware,
        "firmware_overridden": vehicle.firmware_overridden,
    }


def stats_to_dict(stats: TransferStats) -> dict[str, Any]:
    """A transfer's costs, seconds rounded to the microsecond."""
    return {
        key: (round(value, 6) if isinstance(value, float) else value)
        for key, value in asdict(stats).items()
    }


@dataclass(frozen=True)
class VerifyReport:
    compared: int
    skipped_seq0: bool
    stats: TransferStats


@dataclass(frozen=True)
class PartUpload:
    """The upload of one mission type."""

    mission_type: str  # "mission", "fence" or "rally"
    wire_items: int
    home_at_seq0: bool
    stats: TransferStats
    verify: VerifyReport | None
    final_ack: str = FINAL_ACK_RECEIVED
    restarts: int = 0  # uploads begun again, a read-back that differed after a lost ACK too

    @property
    def ack_lost(self) -> bool:
        return self.final_ack == FINAL_ACK_LOST

    @property
    def already_held(self) -> bool:
        """The vehicle held these items already (read back equal): nothing was uploaded."""
        return self.final_ack == FINAL_ACK_NONE


@dataclass(frozen=True)
class Holding:
    """What the vehicle holds of one mission type after an upload: ``state`` is one of
    HOLDS_NEW, HOLDS_OTHER, HOLDS_UNKNOWN; ``items`` how many it holds (None if unknown);
    ``detail`` why, for HOLDS_UNKNOWN."""

    mission_type: str
    state: str
    items: int | None
    detail: str = ""

    def __str__(self) -> str:
        if self.state == HOLDS_NEW:
            return f"{self.mission_type} the new one ({self.items} items)"
        if self.state == HOLDS_OTHER:
            return f"{self.mission_type} not the new one ({self.items} other items)"
        return f"{self.mission_type} unknown (read-back failed: {self.detail})"

    def to_dict(self) -> dict[str, Any]:
        return {"state": self.state, "items": self.items, "detail": self.detail or None}


@dataclass(frozen=True)
class UploadReport:
    vehicle: VehicleInfo
    firmware: str
    mission_items: int
    parts: tuple[PartUpload, ...]
    # Every type asked for, in order, with what the vehicle holds of it now; on success each
    # holds the new items.
    holdings: tuple[Holding, ...] = ()

    @property
    def complete(self) -> bool:
        return all(holding.state == HOLDS_NEW for holding in self.holdings)

    @property
    def main(self) -> PartUpload:
        """The mission type's part, or the first one when the mission was not uploaded."""
        for part in self.parts:
            if part.mission_type == "mission":
                return part
        return self.parts[0]

    @property
    def wire_items(self) -> int:
        return self.main.wire_items

    @property
    def home_at_seq0(self) -> bool:
        return self.main.home_at_seq0

    @property
    def stats(self) -> TransferStats:
        return self.main.stats

    @property
    def verify(self) -> VerifyReport | None:
        return self.main.verify

    def part(self, mission_type: str) -> PartUpload | None:
        return next((p for p in self.parts if p.mission_type == mission_type), None)

    def to_dict(self) -> dict[str, Any]:
        """The report as ``upload --json`` prints it (after its command and file keys)."""
        parts = {
            part.mission_type: {
                "wire_items": part.wire_items,
                "home_at_seq0": part.home_at_seq0,
                "final_ack": part.final_ack,
                "restarts": part.restarts
                + (part.verify.stats.restarts if part.verify is not None else 0),
                "upload": stats_to_dict(part.stats),
                "verify": None
                if part.verify is None
                else {
                    "compared": part.verify.compared,
                    "skipped_seq0": part.verify.skipped_seq0,
                    **stats_to_dict(part.verify.stats),
                },
            }
            for part in self.parts
        }
        main = self.main if self.parts else None
        return {
            "vehicle": vehicle_to_dict(self.vehicle),
            "firmware": self.firmware,
            "types": [holding.mission_type for holding in self.holdings]
            or [part.mission_type for part in self.parts],
            "mission_items": self.mission_items,
            "wire_items": None if main is None else main.wire_items,
            "home_at_seq0": None if main is None else main.home_at_seq0,
            "final_ack": None if main is None else main.final_ack,
            "upload": None if main is None else stats_to_dict(main.stats),
            "verify": None if main is None else parts[main.mission_type]["verify"],
            "restarts": {name: part["restarts"] for name, part in parts.items()},
            "holds": {holding.mission_type: holding.to_dict() for holding in self.holdings},
            "parts": parts,
        }


@dataclass(frozen=True)
class PartTransfer:
    """The download or clear of one mission type."""

    mission_type: str
    wire_items: tuple[MissionItem, ...]
    stats: TransferStats


@dataclass(frozen=True)
class DownloadReport:
    vehicle: VehicleInfo
    firmware: str
    mission: Mission
    home_source: str  # 'seq0', 'HOME_POSITION' or 'default'
    parts: tuple[PartTransfer, ...]

    def part(self, mission_type: str) -> PartTransfer | None:
        return next((p for p in self.parts if p.mission_type == mission_type), None)

    @property
    def wire_items(self) -> tuple[MissionItem, ...]:
        """The mission type's items as the vehicle sent them (seq 0 first)."""
        part = self.part("mission")
        return () if part is None else part.wire_items

    @property
    def stats(self) -> TransferStats:
        return (self.part("mission") or self.parts[0]).stats

    def to_dict(self) -> dict[str, Any]:
        """The report as ``download --json`` prints it (after its command and file keys)."""
        mission = self.mission
        return {
            "vehicle": vehicle_to_dict(self.vehicle),
            "firmware": self.firmware,
            "types": [part.mission_type for part in self.parts],
            "wire_items": len(self.wire_items),
            "mission_items": len(mission.items),
            "fence_zones": len(mission.fence.polygons) + len(mission.fence.circles),
            "rally_points": len(mission.rally),
            "home_source": self.home_source,
            "download": stats_to_dict(self.stats),
            "parts": {
                part.mission_type: {"wire_items": len(part.wire_items), **stats_to_dict(part.stats)}
                for part in self.parts
            },
        }


@dataclass(frozen=True)
class ClearReport:
    vehicle: VehicleInfo
    parts: tuple[PartTransfer, ...]

    @property
    def stats(self) -> TransferStats:
        return self.parts[0].stats

    def to_dict(self) -> dict[str, Any]:
        """The report as ``clear --json`` prints it (after its command key)."""
        return {
            "vehicle": vehicle_to_dict(self.vehicle),
            "types": [part.mission_type for part in self.parts],
            "clear": stats_to_dict(self.stats),
        }

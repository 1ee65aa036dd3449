"""Benchmark: upload and verify a mission over UDP loopback against the emulated vehicle.

    python -m uavplan.mavlink.bench                       # 500 items, clean and 20 % loss
    python -m uavplan.mavlink.bench --items 300 --loss 0.1 --json

Each case starts an emulated vehicle on ``udpin:127.0.0.1:0`` (in a thread of this process,
so both sides share one interpreter: a conservative figure), connects to it with
``udpout:``, uploads a mission of ``items`` waypoints and downloads it back to compare.
``upload_s + verify_s`` is the transfer time; ``connect_s`` (waiting for the vehicle's 1 Hz
heartbeat) is reported apart.

A clean link uses the spec's timeouts (nothing times out, so they cost nothing). A lossy
link recovers only through timeouts, so there the timeouts are loopback-sized (see
:data:`LOSSY_TRANSFER`): with the spec's 0.25 s per item and 5 retries a 500-item upload and
read-back at 20 % loss each way would spend about 2 x 500 x 0.56 x 0.25 s = 140 s waiting,
and would give up on some item with high probability (0.36 ** 6 per exchange).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

from uavplan.errors import UavplanError
from uavplan.mavlink.link import ConnectOptions, connect
from uavplan.mavlink.transfer import TransferOptions, policy_for, upload_items, verify_items
from uavplan.mavlink.vehicle import EmulatedVehicle, Faults, VehicleOptions
from uavplan.mission.items import DEFAULT_HOME, FIRMWARES, PX4, Command, Frame, Mission, MissionItem

CLEAN_TRANSFER = TransferOptions()  # the spec's 1.5 s / 0.25 s / 5 retries
LOSSY_TRANSFER = TransferOptions(timeout=0.1, item_timeout=0.01, retries=25)
LOSSY_VEHICLE_ITEM_TIMEOUT = 0.01


@dataclass(frozen=True)
class BenchResult:
    """One benchmark case: times in seconds, counts of what the link did."""

    items: int
    loss: float
    firmware: str
    seed: int
    ok: bool
    error: str
    connect_s: float
    upload_s: float
    verify_s: float
    upload_resends: int
    repeated_requests: int
    verify_resends: int
    dropped_to_vehicle: int
    dropped_to_gcs: int
    timeout_s: float
    item_timeout_s: float
    retries: int

    @property
    def transfer_s(self) -> float:
        return self.upload_s + self.verify_s


def bench_mission(items: int) -> Mission:
    """``items`` waypoints on a 1e-6 degree zigzag at varying altitude."""
    base = DEFAULT_HOME
    waypoints = tuple(
        MissionItem(
            Command.NAV_WAYPOINT,
            Frame.GLOBAL_RELATIVE_ALT,
            (0.0, 0.5, 0.0, math.nan),
            base.lat_e7 + 10 * index,
            base.lon_e7 + (10 if index % 2 else -10) * index,
            10.0 + 0.01 * (index % 500),
        )
        for index in range(items)
    )
    return Mission(items=waypoints, home=base, firmware=PX4)


def run_case(
    items: int = 500,
    loss: float = 0.0,
    *,
    firmware: str = PX4,
    seed: int = 0,
    transfer: TransferOptions | None = None,
    vehicle_heartbeat_s: float = 1.0,
) -> BenchResult:
    """Upload ``items`` waypoints and read them back, with ``loss`` each way."""
    if transfer is None:
        transfer = LOSSY_TRANSFER if loss > 0 else CLEAN_TRANSFER
    vehicle_options = VehicleOptions(
        firmware=firmware,
        max_items=max(1000, items + 1),
        item_timeout=LOSSY_VEHICLE_ITEM_TIMEOUT if loss > 0 else None,
        transfer_timeout=max(5.0, transfer.attempts * transfer.timeout),
        heartbeat_interval=vehicle_heartbeat_s,
        faults=Faults(loss_to_vehicle=loss, loss_to_gcs=loss, seed=seed),
    )
    mission = bench_mission(items)
    connect_s = upload_s = verify_s = 0.0
    upload_resends = repeated = verify_resends = 0
    error = ""
    with EmulatedVehicle("udpin:127.0.0.1:0", vehicle_options) as vehicle:
        started = time.perf_counter()
        try:
            with connect(
                f"udpout:127.0.0.1:{vehicle.port}", ConnectOptions(heartbeat_timeout=5.0)
            ) as session:
                connect_s = time.perf_counter() - started
                wire = policy_for(session.vehicle.firmware).wire_items(mission)
                upload = upload_items(session, wire, transfer)
                upload_s = upload.elapsed_s
                upload_resends, repeated = upload.resends, upload.repeated_requests
                verify = verify_items(session, wire, transfer)
                verify_s = verify.stats.elapsed_s
                verify_resends = verify.stats.resends
        except UavplanError as failure:
            error = str(failure)
        counts = dict(vehicle.counts)
    return BenchResult(
        items=items,
        loss=loss,
        firmware=firmware,
        seed=seed,
        ok=not error,
        error=error,
        connect_s=connect_s,
        upload_s=upload_s,
        verify_s=verify_s,
        upload_resends=upload_resends,
        repeated_requests=repeated,
        verify_resends=verify_resends,
        dropped_to_vehicle=counts["dropped_in"],
        dropped_to_gcs=counts["dropped_out"],
        timeout_s=transfer.timeout,
        item_timeout_s=transfer.item_timeout,
        retries=transfer.retries,
    )


def run_transfer_bench(
    items: int = 500,
    losses: Sequence[float] = (0.0, 0.2),
    *,
    firmware: str = PX4,
    seed: int = 0,
    repeats: int = 1,
    vehicle_heartbeat_s: float = 1.0,
) -> tuple[BenchResult, ...]:
    """The benchmark ``uavplan bench`` can call: one case per loss rate (and repeat)."""
    return tuple(
        run_case(
            items,
            loss,
            firmware=firmware,
            seed=seed + repeat,
            vehicle_heartbeat_s=vehicle_heartbeat_s,
        )
        for loss in losses
        for repeat in range(repeats)
    )


def format_results(results: Sequence[BenchResult]) -> str:
    header = (
        f"{'items':>5} {'loss':>5} {'firmware':>9} {'upload s':>9} {'verify s':>9} "
        f"{'total s':>8} {'connect s':>9} {'resends':>8} {'dropped':>8}  timeouts"
    )
    lines = [header]
    for r in results:
        outcome = "" if r.ok else f"  FAILED: {r.error}"
        lines.append(
            f"{r.items:>5} {r.loss:>5.2f} {r.firmware:>9} {r.upload_s:>9.3f} {r.verify_s:>9.3f} "
            f"{r.transfer_s:>8.3f} {r.connect_s:>9.3f} "
            f"{r.upload_resends + r.repeated_requests + r.verify_resends:>8} "
            f"{r.dropped_to_vehicle + r.dropped_to_gcs:>8}  "
            f"{r.timeout_s:g}/{r.item_timeout_s:g} s x{r.retries}{outcome}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m uavplan.mavlink.bench",
        description="Upload + verify a mission over UDP loopback against the emulated vehicle.",
    )
    parser.add_argument("--items", type=int, default=500)
    parser.add_argument("--loss", type=float, action="append", help="loss each way (repeatable)")
    parser.add_argument("--firmware", choices=FIRMWARES, default=PX4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--json", action="store_true", help="one JSON object per case")
    args = parser.parse_args(argv)
    results = run_transfer_bench(
        args.items,
        tuple(args.loss) if args.loss else (0.0, 0.2),
        firmware=args.firmware,
        seed=args.seed,
        repeats=args.repeats,
    )
    if args.json:
        for result in results:
            print(json.dumps({**asdict(result), "transfer_s": result.transfer_s}))
    else:
        print(format_results(results))
    return 0 if all(result.ok for result in results) else 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

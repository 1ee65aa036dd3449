"""Benchmark: upload and verify a mission over UDP loopback against the emulated vehicle.

    python -m uavplan.mavlink.bench                       # 500 items, clean and 20 % loss
    python -m uavplan.mavlink.bench --items 300 --loss 0.1 --json
    python -m uavplan.mavlink.bench --runs 100 --items 20 --loss 0.2          # reliability
    python -m uavplan.mavlink.bench --runs 100 --items 20 --loss 0.3 --retries 10

Reliability (``--runs N``): N uploads, each to a fresh emulated vehicle with its own fault
seed, through loss each way, duplicates and delays (which reorder), with uavplan's default
options (the spec's timeouts, ``--retries``) and the vehicle's own timings, exactly as
``uavplan upload`` runs them (verify on). It counts the uploads that ended verified (exit 0),
the failures by exit code, the lost final ACKs resolved by read-back, and the uploads reported
verified while the vehicle did *not* hold the mission ("wrong": must be 0).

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
import statistics
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

from uavplan.errors import UavplanError
from uavplan.mavlink.compare import compare_items
from uavplan.mavlink.link import ConnectOptions, connect
from uavplan.mavlink.transfer import (
    TransferOptions,
    policy_for,
    upload_items,
    upload_mission,
    verify_items,
)
from uavplan.mavlink.vehicle import EmulatedVehicle, Faults, VehicleOptions
from uavplan.mission.items import DEFAULT_HOME, FIRMWARES, PX4, Command, Frame, Mission, MissionItem

CLEAN_TRANSFER = TransferOptions()  # the spec's 1.5 s / 0.25 s / 5 retries
LOSSY_TRANSFER = TransferOptions(timeout=0.1, item_timeout=0.01, retries=25)
LOSSY_VEHICLE_ITEM_TIMEOUT = 0.01
BENCH_JSON_SCHEMA = 1  # version of the objects --json prints, one a line (a key of each)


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


@dataclass(frozen=True)
class ReliabilityResult:
    """``runs`` uploads through one fault setting: how they ended, and how long they took."""

    runs: int
    items: int
    loss: float
    duplicate: float
    delay: float
    firmware: str
    retries: int
    verified: int
    wrong: int  # reported verified, but the vehicle held something else
    failed_by_exit: dict[str, int]
    lost_acks_resolved: int
    median_s: float
    max_s: float
    errors: tuple[str, ...]


def run_reliability(
    runs: int = 100,
    items: int = 20,
    loss: float = 0.2,
    *,
    duplicate: float = 0.05,
    delay: float = 0.1,
    firmware: str = PX4,
    retries: int = 5,
    seed: int = 0,
    vehicle_heartbeat_s: float = 0.05,
    transfer: TransferOptions | None = None,
    vehicle_item_timeout: float | None = None,
) -> ReliabilityResult:
    """``runs`` uploads of an ``items`` mission, each to a fresh vehicle (fault seed
    ``seed + run``), with the default transfer options but ``retries`` (``transfer`` and
    ``vehicle_item_timeout`` shorten the timeouts for tests; the benchmark uses neither)."""
    transfer = transfer or TransferOptions(retries=retries)
    mission = bench_mission(items)
    verified = wrong = lost = 0
    failed: dict[str, int] = {}
    times: list[float] = []
    errors: list[str] = []
    for run in range(runs):
        faults = Faults(
            loss_to_vehicle=loss,
            loss_to_gcs=loss,
            duplicate=duplicate,
            delay=delay,
            seed=seed + run,
        )
        options = VehicleOptions(
            firmware=firmware,
            heartbeat_interval=vehicle_heartbeat_s,
            item_timeout=vehicle_item_timeout,
            faults=faults,
        )
        with EmulatedVehicle("udpin:127.0.0.1:0", options) as vehicle:
            try:
                with connect(
                    f"udpout:127.0.0.1:{vehicle.port}", ConnectOptions(heartbeat_timeout=10.0)
                ) as session:
                    started = time.perf_counter()
                    try:
                        report = upload_mission(mission, session, transfer=transfer)
                    finally:
                        times.append(time.perf_counter() - started)
            except UavplanError as failure:
                code = str(failure.exit_code)
                failed[code] = failed.get(code, 0) + 1
                errors.append(str(failure))
                continue
            held = vehicle.mission[1:] if policy_for(firmware).home_at_seq0 else vehicle.mission
        if compare_items(mission.items, held):
            wrong += 1
        else:
            verified += 1
        lost += report.main.ack_lost
    return ReliabilityResult(
        runs=runs,
        items=items,
        loss=loss,
        duplicate=duplicate,
        delay=delay,
        firmware=firmware,
        retries=transfer.retries,
        verified=verified,
        wrong=wrong,
        failed_by_exit=failed,
        lost_acks_resolved=lost,
        median_s=statistics.median(times) if times else math.nan,
        max_s=max(times) if times else math.nan,
        errors=tuple(errors),
    )


def format_reliability(result: ReliabilityResult) -> str:
    r = result
    failed = ", ".join(f"exit {code}: {n}" for code, n in sorted(r.failed_by_exit.items()))
    lines = [
        f"{r.runs} uploads of {r.items} items to an emulated {r.firmware} vehicle, "
        f"{r.loss:.0%} loss each way, {r.duplicate:.0%} duplicates, {r.delay:.0%} delayed, "
        f"--retries {r.retries}",
        f"verified {r.verified}/{r.runs}; wrong {r.wrong}; failed {failed or 'none'}; "
        f"lost final ACKs resolved by read-back {r.lost_acks_resolved}",
        f"upload + verify: median {r.median_s:.2f} s, max {r.max_s:.2f} s",
    ]
    lines += [f"  FAILED: {error}" for error in r.errors]
    return "\n".join(lines)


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
    parser.add_argument("--runs", type=int, help="reliability: this many uploads (see above)")
    parser.add_argument("--retries", type=int, default=5, help="with --runs")
    parser.add_argument("--duplicate", type=float, default=0.05, help="with --runs")
    parser.add_argument("--delay", type=float, default=0.1, help="with --runs")
    parser.add_argument("--json", action="store_true", help="one JSON object per case")
    args = parser.parse_args(argv)
    if args.runs is not None:
        outcome = run_reliability(
            args.runs,
            args.items if args.items != 500 else 20,
            args.loss[0] if args.loss else 0.2,
            duplicate=args.duplicate,
            delay=args.delay,
            firmware=args.firmware,
            retries=args.retries,
            seed=args.seed,
        )
        line = json.dumps({"schema": BENCH_JSON_SCHEMA, **asdict(outcome)})
        print(line if args.json else format_reliability(outcome))
        return 0 if outcome.wrong == 0 and outcome.verified == outcome.runs else 1
    results = run_transfer_bench(
        args.items,
        tuple(args.loss) if args.loss else (0.0, 0.2),
        firmware=args.firmware,
        seed=args.seed,
        repeats=args.repeats,
    )
    if args.json:
        for result in results:
            record = {
                "schema": BENCH_JSON_SCHEMA,
                **asdict(result),
                "transfer_s": result.transfer_s,
            }
            print(json.dumps(record))
    else:
        print(format_results(results))
    return 0 if all(result.ok for result in results) else 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

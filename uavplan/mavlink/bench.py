"""Benchmark: upload and verify a mission over UDP loopback against the emulated vehicle.

    python -m uavplan.mavlink.bench                       # 500 items, clean and 20 % loss
    python -m uavplan.mavlink.bench --items 300 --loss 0.1 --json
    python -m uavplan.mavlink.bench --runs 100 --items 20 --loss 0.2          # reliability
    python -m uavplan.mavlink.bench --runs 100 --items 20 --loss 0.3 --retries 10
    python -m uavplan.mavlink.bench --vehicle mavsdk --mission-file demo.plan --runs 100
    python -m uavplan.mavlink.bench --vehicle emulator --firmware ardupilot --runs 50 --loss 0.3
    python -m uavplan.mavlink.bench --vehicle mavsdk --download --loss 0.3 --runs 100

Through the relay (``--vehicle``): each run gets a fresh vehicle, MAVSDK's MissionRawServer or
the emulator (no faults of its own, the firmware's own timings), behind
:class:`~uavplan.mavlink.relay.LossyRelay` (loss each way, ``--duplicate``, ``--delay`` up to
``--max-delay``, relay seed ``seed + run``); uavplan uploads the mission file's types (or
``--types``) with its default options but ``--retries``, reading each back, or with
``--download`` reads them back after a clean upload. See :func:`run_relayed`.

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
import socket
import statistics
import threading
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from uavplan.emulator import EmulatedVehicle, Faults, VehicleOptions
from uavplan.errors import InputError, LinkError, UavplanError
from uavplan.mavlink.compare import compare_items
from uavplan.mavlink.link import ConnectOptions, connect
from uavplan.mavlink.protocol import MISSION_TYPE_NAMES, MISSION_TYPES
from uavplan.mavlink.relay import LossyRelay, RelayFaults
from uavplan.mavlink.transfer import (
    TransferOptions,
    download_mission,
    parse_types,
    policy_for,
    types_held,
    upload_items,
    upload_mission,
    verify_items,
)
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


class MavsdkVehicle:
    """MAVSDK's MissionRawServer (the ``mavsdk`` package, of the test extra) as an autopilot
    on a free UDP port of 127.0.0.1: a vehicle side uavplan did not write. ``held(type)`` is
    what its application was last handed of a mission type, as (command, x, y) per item."""

    def __init__(self) -> None:
        self._instance: Any = None
        self._mavsdk: Any = None
        self.port = 0
        self._incoming: dict[int, list[tuple[int, int, int]]] = {}
        self._lock = threading.Lock()

    def __enter__(self) -> MavsdkVehicle:
        try:
            import mavsdk
            from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk
            from mavsdk.plugins.mission_raw_server import MissionRawServer
        except ImportError:
            raise InputError(
                "--vehicle mavsdk needs the mavsdk package: pip install mavsdk"
            ) from None
        self._mavsdk = mavsdk
        mavsdk.log_subscribe(lambda *_: True)  # keep MAVSDK's console output out of the figures
        for _ in range(5):  # the port is free when probed; retry in the rare race
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
                probe.bind(("127.0.0.1", 0))
                self.port = int(probe.getsockname()[1])
            instance = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
            if instance.add_any_connection(f"udpin://127.0.0.1:{self.port}") == (
                ConnectionResult.SUCCESS
            ):
                self._instance = instance
                break
            instance.destroy()
        if self._instance is None:
            raise LinkError("MAVSDK could not bind a UDP port")
        self._server = MissionRawServer(self._instance.server_component())
        self._server.subscribe_incoming_mission(self._on_incoming)
        return self

    def _on_incoming(self, result: Any, plan: Any, *_: Any) -> None:
        items = list(plan.mission_items)
        if items:
            with self._lock:
                self._incoming[int(items[0].mission_type)] = [
                    (int(i.command), int(i.x), int(i.y)) for i in items
                ]

    def held(self, mission_type: int) -> list[tuple[int, int, int]]:
        with self._lock:
            return list(self._incoming.get(mission_type, []))

    def __exit__(self, *exc: object) -> None:
        if self._instance is not None:
            self._instance.destroy()
        if self._mavsdk is not None:
            self._mavsdk.log_unsubscribe()


@dataclass(frozen=True)
class RelayedResult:
    """``runs`` uploads (or downloads) through the lossy relay to a fresh vehicle each."""

    vehicle: str  # "mavsdk" or "emulator"
    firmware: str  # the client's policy (and the emulator's behaviour)
    operation: str  # "upload" (each type, read back) or "download"
    types: tuple[str, ...]
    runs: int
    loss: float
    duplicate: float
    delay: float
    max_delay_s: float
    retries: int
    ok: int  # verified uploads, or downloads complete and equal
    wrong: int  # reported ok, but the vehicle held (or sent) something else
    failed_by_exit: dict[str, int]
    restarts: dict[str, int]  # runs that needed that many restarts in all
    median_s: float
    max_s: float
    errors: tuple[str, ...]


def _as_held(items: Sequence[MissionItem]) -> list[tuple[int, int, int]]:
    return [(int(i.command), int(i.lat_e7), int(i.lon_e7)) for i in items]


def run_relayed(
    runs: int,
    mission: Mission,
    *,
    vehicle: str = "mavsdk",
    firmware: str = PX4,
    types: Sequence[str] | None = None,
    operation: str = "upload",
    loss: float = 0.2,
    duplicate: float = 0.05,
    delay: float = 0.1,
    max_delay_s: float = 0.1,
    retries: int = 5,
    seed: int = 0,
) -> RelayedResult:
    """``runs`` transfers of ``mission``'s ``types`` through :class:`LossyRelay` (relay seed
    ``seed + run``) with uavplan's default options but ``retries``, exactly as ``uavplan
    upload`` (or ``download``) runs them, each to a fresh vehicle: MAVSDK's MissionRawServer
    (told apart from PX4 by nothing: ``firmware`` is the policy uavplan uses for it) or the
    emulator behaving as ``firmware`` with the firmware's own timings. A download first puts
    the mission on the vehicle through a clean relay; only the download is timed."""
    names = parse_types(types) if types is not None else types_held(mission)
    transfer = TransferOptions(retries=retries)
    lossy = RelayFaults(loss=loss, duplicate=duplicate, delay=delay, max_delay_s=max_delay_s)
    policy = policy_for(firmware)
    wires = {name: policy.wire_items(mission, MISSION_TYPES[name]) for name in names}
    ok = wrong = 0
    failed: dict[str, int] = {}
    restarts: dict[str, int] = {}
    times: list[float] = []
    errors: list[str] = []
    for run in range(runs):
        with (
            _relayed_vehicle(vehicle, firmware) as peer,
            LossyRelay(peer.port, RelayFaults(), seed=seed + run) as relay,
        ):
            try:
                options = ConnectOptions(heartbeat_timeout=10.0, firmware=firmware)
                with connect(f"udpout:127.0.0.1:{relay.port}", options) as session:
                    if operation == "download":
                        upload_mission(mission, session, types=names, transfer=transfer)
                    relay.faults = lossy
                    started = time.perf_counter()
                    try:
                        if operation == "download":
                            got = download_mission(session, types=names, transfer=transfer)
                            parts = {p.mission_type: p for p in got.parts}
                            needed = sum(p.stats.restarts for p in got.parts)
                        else:
                            report = upload_mission(
                                mission, session, types=names, transfer=transfer
                            )
                            needed = sum(
                                p.restarts + (p.verify.stats.restarts if p.verify else 0)
                                for p in report.parts
                            )
                    finally:
                        times.append(time.perf_counter() - started)
            except UavplanError as failure:
                code = str(failure.exit_code)
                failed[code] = failed.get(code, 0) + 1
                errors.append(str(failure))
                continue
            if operation == "download":
                same = all(
                    not compare_items(
                        wires[name],
                        parts[name].wire_items,
                        skip_seq0=policy.has_home(MISSION_TYPES[name]),
                    )
                    for name in names
                )
            else:
                same = all(
                    _as_held(_without_home(policy, name, wires[name]))
                    == _without_home_held(policy, name, peer.held(MISSION_TYPES[name]))
                    for name in names
                )
        key = str(needed)
        restarts[key] = restarts.get(key, 0) + 1
        if same:
            ok += 1
        else:
            wrong += 1
    return RelayedResult(
        vehicle=vehicle,
        firmware=firmware,
        operation=operation,
        types=tuple(names),
        runs=runs,
        loss=loss,
        duplicate=duplicate,
        delay=delay,
        max_delay_s=max_delay_s,
        retries=retries,
        ok=ok,
        wrong=wrong,
        failed_by_exit=failed,
        restarts=dict(sorted(restarts.items(), key=lambda kv: int(kv[0]))),
        median_s=statistics.median(times) if times else math.nan,
        max_s=max(times) if times else math.nan,
        errors=tuple(errors),
    )


def _without_home(policy: Any, name: str, items: Sequence[MissionItem]) -> Sequence[MissionItem]:
    """ArduPilot's seq 0 is the vehicle's own home: not compared."""
    return items[1:] if policy.has_home(MISSION_TYPES[name]) else items


def _without_home_held(policy: Any, name: str, held: list[tuple[int, int, int]]) -> list:
    return held[1:] if policy.has_home(MISSION_TYPES[name]) else held


class _EmulatorPeer:
    """The emulator as :func:`run_relayed` sees a vehicle: a port and what it holds."""

    def __init__(self, firmware: str) -> None:
        self._vehicle = EmulatedVehicle(
            "udpin:127.0.0.1:0", VehicleOptions(firmware=firmware, heartbeat_interval=0.05)
        )

    def __enter__(self) -> _EmulatorPeer:
        self._vehicle.start()
        assert self._vehicle.port is not None
        self.port = self._vehicle.port
        return self

    def held(self, mission_type: int) -> list[tuple[int, int, int]]:
        return _as_held(self._vehicle.held(MISSION_TYPE_NAMES[mission_type]))

    def __exit__(self, *exc: object) -> None:
        self._vehicle.stop()


def _relayed_vehicle(kind: str, firmware: str) -> Any:
    if kind == "mavsdk":
        return MavsdkVehicle()
    if kind == "emulator":
        return _EmulatorPeer(firmware)
    raise InputError(f"--vehicle must be emulator or mavsdk, not {kind!r}")


def format_relayed(result: RelayedResult) -> str:
    r = result
    failed = ", ".join(f"exit {code}: {n}" for code, n in sorted(r.failed_by_exit.items()))
    what = "uploads (read back)" if r.operation == "upload" else "downloads"
    peer = "MAVSDK MissionRawServer" if r.vehicle == "mavsdk" else f"the emulated {r.firmware}"
    restarts = ", ".join(f"{n} runs x {k}" for k, n in r.restarts.items())
    lines = [
        f"{r.runs} {what} of {'+'.join(r.types)} to {peer} ({r.firmware} policy) through the "
        f"relay: {r.loss:.0%} loss each way, {r.duplicate:.0%} duplicates, {r.delay:.0%} "
        f"delayed up to {r.max_delay_s * 1000:g} ms, --retries {r.retries}",
        f"ok {r.ok}/{r.runs}; wrong {r.wrong}; failed {failed or 'none'}; restarts: {restarts}",
        f"time: median {r.median_s:.2f} s, max {r.max_s:.2f} s",
    ]
    lines += [f"  FAILED: {error}" for error in r.errors]
    return "\n".join(lines)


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
    parser.add_argument(
        "--vehicle",
        choices=("emulator", "mavsdk"),
        help="with --runs: through the lossy relay to this vehicle (mavsdk: MissionRawServer)",
    )
    parser.add_argument("--mission-file", help="with --vehicle: upload this mission file")
    parser.add_argument("--types", help="with --vehicle: mission,fence,rally (default: held)")
    parser.add_argument("--download", action="store_true", help="with --vehicle: time downloads")
    parser.add_argument("--max-delay", type=float, default=0.1, help="with --vehicle, seconds")
    args = parser.parse_args(argv)
    if args.vehicle is not None:
        mission = bench_mission(args.items if args.items != 500 else 20)
        if args.mission_file:
            from uavplan.mission.files import read_mission

            mission = read_mission(args.mission_file)
        relayed = run_relayed(
            args.runs or 100,
            mission,
            vehicle=args.vehicle,
            firmware=args.firmware,
            types=None if args.types is None else parse_types(args.types),
            operation="download" if args.download else "upload",
            loss=args.loss[0] if args.loss else 0.2,
            duplicate=args.duplicate,
            delay=args.delay,
            max_delay_s=args.max_delay,
            retries=args.retries,
            seed=args.seed,
        )
        line = json.dumps({"schema": BENCH_JSON_SCHEMA, **asdict(relayed)})
        print(line if args.json else format_relayed(relayed))
        return 0 if relayed.wrong == 0 and relayed.ok == relayed.runs else 1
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

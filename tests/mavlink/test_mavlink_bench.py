"""The transfer benchmark runs and reports (figures are measured by hand, not asserted)."""

from __future__ import annotations

import json

from uavplan.mavlink import bench
from uavplan.mavlink.transfer import TransferOptions


def test_bench_cases_run_clean_and_lossy():
    clean, lossy = bench.run_transfer_bench(
        items=30, losses=(0.0, 0.2), seed=4, vehicle_heartbeat_s=0.05
    )
    assert clean.ok and lossy.ok, (clean.error, lossy.error)
    assert clean.upload_resends == clean.verify_resends == clean.dropped_to_gcs == 0
    assert lossy.dropped_to_vehicle + lossy.dropped_to_gcs > 0
    assert (clean.timeout_s, clean.retries) == (1.5, 5)  # the spec's, on a clean link
    table = bench.format_results([clean, lossy])
    assert len(table.splitlines()) == 3 and "FAILED" not in table


def test_bench_main_prints_json(capsys):
    assert bench.main(["--items", "10", "--loss", "0", "--json"]) == 0
    (line,) = capsys.readouterr().out.splitlines()
    result = json.loads(line)
    assert result["ok"] and result["items"] == 10 and result["transfer_s"] > 0
    assert result["schema"] == 1


def test_reliability_counts_verified_uploads_through_loss():
    result = bench.run_reliability(
        runs=3,
        items=12,
        loss=0.2,
        firmware="ardupilot",
        transfer=TransferOptions(timeout=0.1, item_timeout=0.01, retries=10),
        vehicle_item_timeout=0.01,
        seed=2,
    )
    assert (result.runs, result.verified, result.wrong, result.failed_by_exit) == (3, 3, 0, {})
    assert result.median_s > 0 and result.retries == 10
    text = bench.format_reliability(result)
    assert "verified 3/3; wrong 0; failed none" in text


def test_the_relay_loses_duplicates_and_delays_as_told():
    """Datagrams both ways through LossyRelay, to a plain UDP echo."""
    import socket

    from uavplan.mavlink.relay import LossyRelay, RelayFaults

    def drain(sock: socket.socket, echo_back: bool) -> int:
        got = 0
        try:
            while True:
                data, sender = sock.recvfrom(100)
                got += 1
                if echo_back:
                    sock.sendto(data, sender)
        except OSError:
            return got

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as echo:
        echo.bind(("127.0.0.1", 0))
        echo.settimeout(0.2)
        faults = RelayFaults(loss=0.3, duplicate=0.2, delay=0.2, max_delay_s=0.01)
        with (
            LossyRelay(echo.getsockname()[1], faults, seed=3) as relay,
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs,
        ):
            gcs.settimeout(0.2)
            for n in range(200):
                gcs.sendto(b"%d" % n, ("127.0.0.1", relay.port))
            reached = drain(echo, echo_back=True)
            back = drain(gcs, echo_back=False)
            counts = dict(relay.counts)
    assert counts["lost"] > 40 and counts["duplicated"] > 20 and counts["delayed"] > 20
    assert 100 < reached < 200 and 50 < back < reached


def test_relayed_uploads_to_the_emulator_count_verified_runs():
    result = bench.run_relayed(
        2,
        bench.bench_mission(5),
        vehicle="emulator",
        firmware="px4",
        loss=0.0,
        delay=0.0,
        duplicate=0.0,
    )
    assert (result.ok, result.wrong, result.failed_by_exit) == (2, 0, {})
    assert result.types == ("mission",) and result.restarts == {"0": 2}
    assert "ok 2/2" in bench.format_relayed(result)

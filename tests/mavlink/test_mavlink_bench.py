"""The transfer benchmark runs and reports (figures are measured by hand, not asserted)."""

from __future__ import annotations

import json

from uavplan.mavlink import bench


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

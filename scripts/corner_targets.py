"""Issue 25's corridor targets: on generated city and passage worlds, with the firmware
defaults, how many missions' swept corridors break the margin before the repairs, how many
are written (or would be) with a broken corridor after them, how many are refused; the flight
model's track points outside the corridor; the corridor's cost beside post-processing.

    python scripts/corner_targets.py [--worlds 300] [--first-seed 250000] [--json OUT.json]

World i is ``passage`` for even i and ``city`` for odd i, seed first_seed + i, planned with
`plan`'s defaults (baifr, seed 0, the default budget, prune, smooth). Each solved plan is
judged for five autopilots: ArduPilot copter (WPNAV_* defaults, and again with
WPNAV_RADIUS 0.5 m and WPNAV_ACCEL_C 1 m/s², which only changes the flight), PX4 copter with the
mission's default param2 (0.5 m), PX4 copter with param2 0 (NAV_ACC_RAD 10 m), PX4 plane
(FW_R_LIM 50°), all at the mission's default 5 m/s. "Breached": a point of a corner region
found inside the margin; "broken": a corner not certified (breached, unproved or not
modelled). After the repairs every region of a written mission is checked again by a dense
grid of points, and every repair must be named by a line. Each mission written is flown by
the flight model (emulator/flight.py) and its track checked against the corridor.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from corridor_support import (  # noqa: E402 - the tests' independent checks
    dense_triangle_points,
    point_segment_distance,
    point_triangle_distance,
)

from uavplan.emulator.flight import fly  # noqa: E402
from uavplan.geometry import clearance  # noqa: E402
from uavplan.mission.build import MissionSettings  # noqa: E402
from uavplan.mission.cornering import PLANE, AutopilotSettings  # noqa: E402
from uavplan.mission.corridor import TANGENCY_PER_SCALE, certify_corridor  # noqa: E402
from uavplan.planning.planner import plan  # noqa: E402
from uavplan.planning.presets import get_preset  # noqa: E402
from uavplan.postprocess import postprocess  # noqa: E402
from uavplan.run import RunSettings  # noqa: E402
from uavplan.worldgen import generate_world  # noqa: E402

MISSION = MissionSettings()
VARIANTS = {
    "ardupilot": ("ardupilot", AutopilotSettings(), MISSION.acceptance_radius_m),
    "ardupilot-tight": (
        "ardupilot",
        AutopilotSettings(WPNAV_RADIUS=0.5, WPNAV_ACCEL_C=1.0),
        MISSION.acceptance_radius_m,
    ),
    "px4": ("px4", AutopilotSettings(), MISSION.acceptance_radius_m),
    "px4-nav-acc-rad": ("px4", AutopilotSettings(), 0.0),
    "px4-plane": ("px4", AutopilotSettings(vehicle=PLANE), MISSION.acceptance_radius_m),
}
DENSE_STEPS = 24


def judge(world, waypoints, firmware, autopilot, param2) -> dict:
    """One mission's corridor for one autopilot: counts, checks and timing."""
    start = time.perf_counter()
    corridor = certify_corridor(world, waypoints, firmware, autopilot, param2, MISSION.cruise_speed)
    elapsed = time.perf_counter() - start
    tangency = TANGENCY_PER_SCALE * world.scale
    changed = int(((corridor.hold_s > 0) | (corridor.acceptance_m != param2)).sum())
    out = {
        "time_s": elapsed,
        "breached": corridor.breached > 0,
        "broken": corridor.broken > 0,
        "refused": not corridor.safe,
        "repaired_corners": changed,
        # Every corner changed by a repair is named (a refused mission is not written).
        "repairs_named": not corridor.safe or len(corridor.repairs) == changed,
        "written_broken": False,
        "flown": False,
        "points": 0,
        "points_outside": 0,
        "points_in_margin": 0,
    }
    if not corridor.safe:
        return out
    regions = corridor.regions
    for triangle in regions.triangles:
        if clearance(world, dense_triangle_points(triangle, DENSE_STEPS)).min() < -tangency:
            out["written_broken"] = True
    track = fly(
        waypoints, firmware, autopilot, corridor.hold_s, corridor.acceptance_m, MISSION.cruise_speed
    ).positions
    distance = point_segment_distance(track, waypoints[:-1], waypoints[1:]).min(axis=1)
    if len(regions.index):
        inside = point_triangle_distance(track, regions.triangles).min(axis=1)
        distance = np.minimum(distance, inside)
    out.update(
        flown=True,
        points=len(track),
        points_outside=int((distance > tangency).sum()),
        points_in_margin=int((clearance(world, track) < -tangency).sum()),
    )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=300)
    parser.add_argument("--first-seed", type=int, default=250_000)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    settings = RunSettings.resolve()
    preset = get_preset(settings.planner)
    records = []
    for i in range(args.worlds):
        kind = "passage" if i % 2 == 0 else "city"
        seed = args.first_seed + i
        world = generate_world(kind, seed).world
        result, _ = plan(world, preset, settings.parameters, settings.budget, settings.seed)
        record = {"kind": kind, "seed": seed, "solved": result.solved}
        if result.solved:
            start = time.perf_counter()
            stages = postprocess(world, result.path, settings.postprocess)
            record["postprocess_s"] = time.perf_counter() - start
            record["waypoints"] = len(stages.waypoints)
            record["variants"] = {
                name: judge(world, stages.waypoints, *variant) for name, variant in VARIANTS.items()
            }
        records.append(record)
        print(f"{i + 1}/{args.worlds} {kind}-{seed}", file=sys.stderr, flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps(records, indent=1), encoding="utf-8")
    report(records)


def report(records: list[dict]) -> None:
    solved = [r for r in records if r["solved"]]
    print(f"worlds {len(records)}, solved {len(solved)}")
    header = "autopilot        breached  broken  refused  written-broken  unnamed  flown  points  outside  in-margin"
    print(header)
    for name in VARIANTS:
        rows = [r["variants"][name] for r in solved]

        def count(key: str, rows: list[dict] = rows) -> int:
            return sum(bool(row[key]) for row in rows)

        print(
            f"{name:16} {count('breached'):8} {count('broken'):7} {count('refused'):8} "
            f"{count('written_broken'):15} {len(rows) - count('repairs_named'):8} "
            f"{count('flown'):6} {sum(r['points'] for r in rows):7} "
            f"{sum(r['points_outside'] for r in rows):8} {sum(r['points_in_margin'] for r in rows):10}"
        )
    flown = sum(row["flown"] for r in solved for row in r["variants"].values())
    outside = sum(row["points_outside"] for r in solved for row in r["variants"].values())
    print(f"flown missions {flown}, track points outside the corridor {outside}")
    post = [r["postprocess_s"] for r in solved]
    for name in VARIANTS:
        cost = [r["variants"][name]["time_s"] for r in solved]
        ratios = [c / p for c, p in zip(cost, post, strict=True)]
        print(
            f"cost {name:16} total {sum(cost):.3f} s / post-processing {sum(post):.3f} s = "
            f"{sum(cost) / sum(post):.1%}; median per plan {statistics.median(ratios):.1%}"
        )


if __name__ == "__main__":
    main()

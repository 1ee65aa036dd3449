"""Helpers for the mission-layer tests: the sample files and NaN-safe mission comparison."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.items import Home, Mission
from uavplan.mission.serialize import mission_to_dict

# Copies of QGroundControl's own test data (and one Mission Planner file), kept in the repo.
DATA = Path(__file__).resolve().parent / "data"
PLAN_SAMPLES = sorted(DATA.glob("qgc_*.plan"))
WAYPOINTS_SAMPLE = DATA / "qgc_test_MissionPlanner.waypoints"


def as_dict(mission: Mission) -> dict:
    """A mission as plain data: NaN becomes None, so == compares missions NaN-safely."""
    return mission_to_dict(mission)


def strict_json(text: str) -> object:
    """Parse JSON as a strict parser would: NaN/Infinity literals are errors."""

    def reject(name: str) -> None:
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=reject)


def as_waypoints_keep_it(mission: Mission) -> dict:
    """The mission as a .waypoints file keeps it: params and altitudes to 6 decimals, NaN as 0."""

    def kept(value: float | None) -> float:
        return 0.0 if value is None else float(f"{value:.6f}")

    data = as_dict(mission)
    data["home"]["alt_amsl_m"] = kept(data["home"]["alt_amsl_m"])
    for item in data["items"]:
        item["params"] = [kept(p) for p in item["params"]]
        item["alt_m"] = kept(item["alt_m"])
    return data


def random_mission(rng: np.random.Generator, **settings: object) -> Mission:
    """A built mission over random waypoints about a random home."""
    home = Home.from_degrees(
        float(rng.uniform(-80, 80)), float(rng.uniform(-179, 179)), float(rng.uniform(-50, 3000))
    )
    count = int(rng.integers(2, 30))
    waypoints = rng.uniform([-2000, -2000, 1], [2000, 2000, 300], size=(count, 3))
    return build_mission(waypoints, MissionSettings(home=home, **settings))


def is_nan(value: object) -> bool:
    return isinstance(value, float) and math.isnan(value)

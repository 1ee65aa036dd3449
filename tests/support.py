"""Shared test helpers: random worlds, an independent dense collision check, missions, and
the MAVLink tests' fast options and emulated vehicles on free ports.

Imported as ``from support import ...`` (not from conftest: each test folder may have its own).
"""

from __future__ import annotations

import json
import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import typer
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from uavplan.emulator import EmulatedVehicle, Faults, VehicleOptions
from uavplan.geometry import path_free, points_free, segments_free
from uavplan.mavlink.link import ConnectOptions
from uavplan.mavlink.transfer import TransferOptions
from uavplan.mission.build import MissionSettings, build_mission
from uavplan.mission.items import PX4, Command, Frame, Home, Mission, MissionItem
from uavplan.mission.serialize import mission_to_dict
from uavplan.world import World, load_world, world_from_data

ROOT = Path(__file__).resolve().parent.parent
BUNDLED_WORLDS = sorted((ROOT / "envs").glob("*.yaml"))
PAPER_LIKE_WORLDS = sorted((ROOT / "envs" / "paper-like").glob("*.yaml"))


def random_world(rng: np.random.Generator, margin: float | None = None, count: int = 8) -> World:
    """A random 10 m world with spheres, cylinders and boxes (start/goal corners kept clear)."""
    obstacles = []
    for _ in range(count):
        kind = rng.integers(3)
        if kind == 0:
            obstacles.append(
                {
                    "sphere": {
                        "center": rng.uniform(2, 8, 3).tolist(),
                        "radius": float(rng.uniform(0.3, 1.5)),
                    }
                }
            )
        elif kind == 1:
            z_min = float(rng.uniform(0, 5))
            obstacles.append(
                {
                    "cylinder": {
                        "center": rng.uniform(2, 8, 2).tolist(),
                        "radius": float(rng.uniform(0.3, 1.2)),
                        "z_min": z_min,
                        "z_max": z_min + float(rng.uniform(0.5, 5)),
                    }
                }
            )
        else:
            low = rng.uniform(2, 7, 3)
            obstacles.append(
                {"box": {"min": low.tolist(), "max": (low + rng.uniform(0.3, 2.0, 3)).tolist()}}
            )
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 1],
            "goal": [10, 10, 9],
            "safety_margin": float(rng.uniform(0, 0.4)) if margin is None else margin,
            "obstacles": obstacles,
        }
    )


def dense_path_clearance(world: World, path: np.ndarray, spacing: float = 0.002) -> float:
    """Least signed distance minus margin along a polyline, by dense sampling (independent of
    the exact segment tests: it uses only point distances)."""
    from uavplan.geometry import signed_distance

    path = np.asarray(path, dtype=float)
    worst = np.inf
    for a, b in zip(path[:-1], path[1:]):
        count = max(2, int(np.ceil(np.linalg.norm(b - a) / spacing)) + 1)
        points = a + np.linspace(0, 1, count)[:, None] * (b - a)
        worst = min(worst, float(signed_distance(world, points).min()) - world.margin)
    return worst


# uavplan's planners keep every turn and climb of their paths within the limits, and
# post-processing keeps the waypoints within them wherever the planner's path is (issue 25).
# OMPL's planners ignore the limits: these runs break them (searched for once; the first that
# still violates is used, and at least one must).
STRICT_CASES = [
    [
        "envs/A.yaml",
        "--planner",
        "ompl:RRTConnect",
        "--seed",
        str(seed),
        "--param",
        "max_yaw_deg=20",
    ]
    for seed in (2, 3, 4, 5, 6)
]


def violating_plan_args(runner, app) -> list[str]:
    """``plan`` arguments whose mission breaks a yaw or pitch limit, found among STRICT_CASES
    by running them through ``app`` (the uavplan Typer app) with ``runner``. Skips without
    OMPL (an optional extra)."""
    pytest.importorskip("ompl")
    for case in STRICT_CASES:
        args = ["plan", str(ROOT / case[0]), *case[1:], "--iterations", "400"]
        reported = runner.invoke(app, [*args, "--json"])
        assert reported.exit_code == 0, reported.output
        if json.loads(reported.stdout)["constraints"]["violations"]:
            return args
    raise AssertionError("no STRICT_CASES run violates its limits any more: find a new one")


def strict_violating_run(strict: bool = True):
    """A MissionRun on envs/A.yaml whose waypoints break a 20 deg yaw limit because the
    planner's own path does: OMPL's planners ignore the limits (uavplan's keep them, and
    post-processing then keeps them too). Skips without OMPL (an optional extra)."""
    pytest.importorskip("ompl")
    from uavplan.run import RunSettings, plan_mission
    from uavplan.settings import RunChoices
    from uavplan.world import load_world

    for seed in (2, 3, 4, 5, 6):
        choices = RunChoices(
            planner="ompl:RRTConnect",
            seed=seed,
            first_solution=True,
            strict=strict,
            params={"max_yaw_deg": 20.0},
        )
        run = plan_mission(
            load_world(ROOT / "envs" / "A.yaml"), RunSettings.resolve(overrides=choices)
        )
        if run.mission is not None and not run.stages.report.ok:
            return run
    raise AssertionError("no OMPL run on envs/A.yaml breaks a 20 deg yaw limit: find another")


def make_app(*modules) -> typer.Typer:
    """The uavplan app itself (every command, behind its error funnel); ``modules`` are
    the command modules a test relies on, kept for readability."""
    from uavplan.cli import app

    return app


# ----------------------------------------------------------------------------------------------
# Synthetic raw planner paths for the post-processing tests (there is no planner there).
#
# ``roadmap_path`` finds a shortest path on a random roadmap (a PRM: free samples joined to
# their nearest neighbours by exactly free segments, then Dijkstra), then cuts its legs into
# short steps and jitters the intermediate points: a tortuous, collision-free, RRT-like raw
# path from the exact start to the exact goal that hugs obstacles where the roadmap does.


def roadmap_path(
    world: World,
    rng: np.random.Generator,
    nodes: int = 250,
    neighbours: int = 10,
    step: float | None = None,
    jitter: float | None = None,
) -> np.ndarray:
    """An (N, 3) collision-free path start → goal; raises AssertionError if none is found."""
    step = 0.08 * world.scale if step is None else step
    jitter = 0.02 * world.scale if jitter is None else jitter
    for attempt in range(4):
        samples = rng.uniform(world.bounds_min, world.bounds_max, (nodes * (attempt + 1), 3))
        samples = samples[points_free(world, samples)]
        vertices = np.vstack([world.start, world.goal, samples])
        count = min(neighbours + 1, len(vertices))
        _, index = cKDTree(vertices).query(vertices, k=count)
        a = np.repeat(np.arange(len(vertices)), count - 1)
        b = index[:, 1:].ravel()
        free = segments_free(world, vertices[a], vertices[b])
        a, b = a[free], b[free]
        weight = np.linalg.norm(vertices[a] - vertices[b], axis=1)
        graph = coo_matrix((weight, (a, b)), shape=(len(vertices),) * 2).tocsr()
        _, previous = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
        if previous[1] < 0:
            continue
        chain = [1]
        while chain[-1] != 0:
            chain.append(int(previous[chain[-1]]))
        path = vertices[chain[::-1]]
        path = _jittered(world, rng, _subdivided(path, step), jitter)
        assert path_free(world, path)
        assert np.array_equal(path[0], world.start) and np.array_equal(path[-1], world.goal)
        return path
    raise AssertionError("no roadmap path found")


def _subdivided(path: np.ndarray, step: float) -> np.ndarray:
    pieces = []
    for a, b in zip(path[:-1], path[1:], strict=True):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pieces.append(a + np.linspace(0, 1, count, endpoint=False)[:, None] * (b - a))
    return np.vstack(pieces + [path[-1:]])


def _jittered(world: World, rng: np.random.Generator, path: np.ndarray, size: float) -> np.ndarray:
    """Move interior points at random, odd then even indices, keeping each move only where the
    point and both of its legs stay free."""
    path = path.copy()
    for parity in (1, 2, 1, 2):
        index = np.arange(parity, len(path) - 1, 2)
        if len(index) == 0:
            continue
        moved = path[index] + rng.normal(0.0, size, (len(index), 3))
        ok = points_free(world, moved)
        ok &= segments_free(world, path[index - 1], moved)
        ok &= segments_free(world, moved, path[index + 1])
        path[index[ok]] = moved[ok]
    return path


def corner_world(margin: float = 0.0, start: tuple = (1, 3, 5), goal: tuple = (7.5, 9, 5)) -> World:
    """A tall box x, y ∈ [4, 6]; paths in the plane z = 5 turn left around its edge (6, 4)."""
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": list(start),
            "goal": list(goal),
            "safety_margin": margin,
            "obstacles": [{"box": {"min": [4, 4, 0], "max": [6, 6, 10]}}],
        }
    )


@cache
def random_case(seed: int) -> tuple[World, np.ndarray]:
    """A random world (8 or 15 obstacles, random margin) and a roadmap raw path through it."""
    rng = np.random.default_rng(1000 + seed)
    world = random_world(rng, count=8 if seed % 2 else 15)
    return world, roadmap_path(world, rng)


@cache
def bundled_case(path: Path) -> tuple[World, np.ndarray]:
    """A bundled world (envs/*.yaml) and a roadmap raw path through it."""
    world = load_world(path)
    return world, roadmap_path(world, np.random.default_rng(7))


def slalom_world(rng: np.random.Generator) -> World:
    """Four walls across x with one gap each, on alternating sides, and a few spheres between:
    a path must zig-zag through the gaps, hugging their edges (many tight corners)."""
    margin = float(rng.uniform(0.0, 0.25))
    obstacles = []
    for index, x in enumerate((2.0, 4.0, 6.0, 8.0)):
        low, high = (0.5, 4.0) if index % 2 == 0 else (6.0, 9.5)
        gap = float(rng.uniform(low, high - 1.2))
        wall = {"min": [x, 0.0, 0.0], "max": [x + 0.4, 10.0, 10.0]}
        obstacles.append({"box": {**wall, "max": [x + 0.4, gap, 10.0]}})
        obstacles.append({"box": {**wall, "min": [x, gap + 1.2, 0.0]}})
    for x in (3.2, 5.2, 7.2):
        center = [x, float(rng.uniform(2, 8)), float(rng.uniform(2, 8))]
        obstacles.append({"sphere": {"center": center, "radius": float(rng.uniform(0.3, 0.6))}})
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0.5, 9.0, 2.0],
            "goal": [9.5, 9.0, 8.0],
            "safety_margin": margin,
            "obstacles": obstacles,
        }
    )


@cache
def slalom_case(seed: int) -> tuple[World, np.ndarray]:
    """A slalom world and a roadmap raw path through its gaps."""
    rng = np.random.default_rng(2000 + seed)
    world = slalom_world(rng)
    return world, roadmap_path(world, rng, nodes=600, neighbours=12)


SEEDS = range(24)
SLALOM_SEEDS = range(8)


# ----------------------------------------------------------------------------------------------
# The mission layer: the sample files and NaN-safe mission comparison.

# Copies of QGroundControl's own test data (and one Mission Planner file), kept in the repo.
DATA = Path(__file__).resolve().parent / "mission" / "data"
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


# -- MAVLink: missions, fast options, emulated vehicles ------------------------------------------
# Every vehicle binds ``udpin:127.0.0.1:0`` (the kernel picks a free port), so tests can run
# side by side. Timeouts are short (loopback answers in well under a millisecond) and set
# explicitly, so every bound a test checks is the one it configured.

MISSION_HOME = Home.from_degrees(-35.3600000, 149.1600000, 600.0)
VEHICLE_HOME = Home.from_degrees(-35.3632610, 149.1652300, 584.0)  # differs on purpose

FAST = TransferOptions(timeout=0.1, item_timeout=0.01, retries=5)
PATIENT = TransferOptions(timeout=0.1, item_timeout=0.01, retries=25)  # for lossy links
CONNECT = ConnectOptions(heartbeat_timeout=3.0)


def make_mission(count: int, firmware: str = PX4) -> Mission:
    """Takeoff, waypoints (a speed change among them), land: ``count`` items in all.

    Coordinates step by odd amounts of 1e-7 degree and altitudes by odd centimetres, so an
    item out of place or rounded shows; one param is NaN (yaw unset), as in QGC plans.
    """
    assert count >= 3
    items = [
        MissionItem(
            Command.NAV_TAKEOFF,
            Frame.GLOBAL_RELATIVE_ALT,
            (0.0, 0.0, 0.0, math.nan),
            MISSION_HOME.lat_e7,
            MISSION_HOME.lon_e7,
            10.0,
        )
    ]
    for index in range(count - 2):
        if index % 25 == 7:
            items.append(MissionItem(Command.DO_CHANGE_SPEED, Frame.MISSION, (1.0, 4.5, -1.0, 0.0)))
            continue
        items.append(
            MissionItem(
                Command.NAV_WAYPOINT,
                Frame.GLOBAL_RELATIVE_ALT,
                (0.0, 0.5 + index % 3, 0.0, math.nan),
                MISSION_HOME.lat_e7 + 137 * index + 1,
                MISSION_HOME.lon_e7 - 211 * index - 3,
                12.0 + 0.07 * index,
            )
        )
    items.append(
        MissionItem(
            Command.NAV_LAND,
            Frame.GLOBAL_RELATIVE_ALT,
            (0.0, 0.0, 0.0, math.nan),
            MISSION_HOME.lat_e7,
            MISSION_HOME.lon_e7,
            0.0,
        )
    )
    return Mission(items=tuple(items), home=MISSION_HOME, firmware=firmware)


def vehicle_options(
    firmware: str, faults: Faults | None = None, **changes: object
) -> VehicleOptions:
    settings: dict[str, object] = {
        "firmware": firmware,
        "home": VEHICLE_HOME,
        "heartbeat_interval": 0.02,
        "item_timeout": 0.01,
        "transfer_timeout": 2.0,
        "faults": faults or Faults(),
    }
    settings.update(changes)
    return VehicleOptions(**settings)  # type: ignore[arg-type]


def address(vehicle: EmulatedVehicle) -> str:
    return f"udpout:127.0.0.1:{vehicle.port}"

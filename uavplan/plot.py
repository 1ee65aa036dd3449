"""Figures: a world and a plan result (after the paper's Figures 20-25), and the benchmark's
bar charts (Figures 22, 24, 26).

The only module of uavplan that imports matplotlib, and only when a figure is drawn (so the
rest of the CLI starts without it). It uses ``matplotlib.figure.Figure`` directly with the Agg
renderer — no pyplot, no global backend or figure state — and writes every file atomically.

What a plan figure shows, in the paper's colours where it names them:

* obstacles (brown): spheres, capped vertical cylinders, boxes and prisms, as translucent
  surfaces in 3-D, as circles, rectangles and footprints (holes left empty) in the top (x-y)
  view, and as circles and rectangles in the front (x-z) view;
* start (cyan) and goal (green), and the middle point when the planner used one;
* the trees' branches, one colour per tree, and their nodes (black dots);
* the sampling domains: the partition cylinders of radius r1 (the result's, or 0.2·world.scale, 2 m in the
  paper's 10 m world) around the segment between each pair's roots (presets with
  partition-biased sampling), and, once there is a path, the informed ellipsoids (informed
  presets): foci at the pair's roots, C_best = the length of that pair's part of the path,
  semi-axes C_best/2 and √(C_best² − C_min²)/2. Pair 1 (start side) blue, pair 2 red;
* the raw (dark red), pruned, smoothed paths and the waypoints, each in its own colour;
* the swept corridor's corner regions (issue 25: the triangles an autopilot may cut), light
  blue, where the result holds them.
"""

from __future__ import annotations

import io
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan.errors import InputError
from uavplan.fileio import atomic_write_bytes, read_text_file
from uavplan.geometry import orthonormal_frame
from uavplan.planning.presets import PRESETS, PlannerParameters
from uavplan.world import World

if TYPE_CHECKING:  # pragma: no cover
    from uavplan.bench.tables import BenchSummary

VIEWS = ("3d", "top", "front", "profile", "all")
FIGURE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}
DPI = 130

OBSTACLE_COLOUR = "#a0522d"
START_COLOUR = "#00bcd4"
GOAL_COLOUR = "#2ca02c"
MIDDLE_COLOUR = "#000000"
TREE_COLOURS = {"T_s": "#1f77b4", "T_m1": "#9467bd", "T_m2": "#17a589", "T_g": "#7f7f7f"}
PAIR_COLOURS = ("#1f4fd8", "#d62728")  # the paper's translucent blue and red domains
# Drawn in this order: the dashed pruned polyline last, so the smoothed curve cannot hide it.
PATH_STYLES = {
    "path": ("raw path", "#8b0000", "-", 2.2),
    "smoothed_path": ("smoothed path", "#d6008f", "-", 2.2),
    "pruned_path": ("pruned path", "#ff7f0e", "--", 1.5),
}
WAYPOINT_COLOUR = "#ffd700"
CORRIDOR_COLOUR = "#4fa3e0"
GROUND_COLOUR = "#8c6d46"
CLEARANCE_COLOUR = "#f2c14e"
CEILING_COLOUR = "#444444"
# The 3-D view's ground surface has at most this many nodes a side (a coarser copy of the grid).
SURFACE_NODES = 60
# The profile samples the flown line this densely: half a DEM cell, at most this many points.
PROFILE_SAMPLES = 4000
PLANNER_COLOURS = ("#8b0000", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#17becf", "#7f7f7f")


# ----------------------------------------------------------------------------------------------
# Arguments


def check_view(view: str) -> str:
    if view not in VIEWS:
        raise InputError(f"--view: unknown view {view!r} (use one of {', '.join(VIEWS)})")
    return view


def check_figure_path(path: str | os.PathLike[str], option: str = "--output") -> Path:
    """The figure's path, if its extension is a known format and its folder exists."""
    target = Path(path)
    if target.suffix.lower() not in FIGURE_FORMATS:
        known = ", ".join(FIGURE_FORMATS)
        raise InputError(f"{option}: {target}: unknown extension {target.suffix!r} (use {known})")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{option}: {target}: no such folder {folder}")
    return target


# ----------------------------------------------------------------------------------------------
# The plan result, as plain arrays


@dataclass(frozen=True, eq=False)
class PlotData:
    """What a plan result contributes to a figure (all optional)."""

    planner: str | None = None
    seed: int | None = None
    path: np.ndarray | None = None
    pruned_path: np.ndarray | None = None
    smoothed_path: np.ndarray | None = None
    waypoints: np.ndarray | None = None
    middle: np.ndarray | None = None
    trees: tuple[tuple[str, np.ndarray], ...] = ()
    r1: float | None = None  # the partition cylinder's radius, as the result recorded it
    corridor: np.ndarray | None = None  # (K, 3, 3) corner triangles: entry, corner, exit

    @classmethod
    def from_result(cls, result: dict[str, Any] | None, source: str = "result") -> PlotData:
        """Parse the plan result JSON (``uavplan plan --output``); a bad field is an InputError."""
        if result is None:
            return cls()
        if not isinstance(result, dict):
            raise InputError(f"{source}: must be a JSON object (a plan result)")
        nested = result.get("postprocess")
        if isinstance(nested, dict):  # the stages' paths nested under one key
            result = {**nested, **{k: v for k, v in result.items() if v is not None}}
        if result.get("path") is None and result.get("raw_path") is not None:
            result = {**result, "path": result["raw_path"]}
        planner = result.get("planner")
        seed = result.get("seed")
        middle = result.get("middle_point")
        trees = []
        raw_trees = result.get("trees") or []
        if not isinstance(raw_trees, list):
            raise InputError(f"{source}: trees: must be a list of {{name, edges}}")
        for index, tree in enumerate(raw_trees):
            if not isinstance(tree, dict) or "edges" not in tree:
                raise InputError(f"{source}: trees[{index}]: must be an object with name and edges")
            edges = _array(tree["edges"], f"{source}: trees[{index}].edges", (-1, 2, 3))
            trees.append((str(tree.get("name", f"tree {index + 1}")), edges))
        parameters = result.get("parameters")
        r1 = parameters.get("r1") if isinstance(parameters, dict) else None
        if r1 is not None and (
            isinstance(r1, bool) or not isinstance(r1, (int, float)) or not r1 > 0
        ):
            raise InputError(f"{source}: parameters.r1: must be a positive number, got {r1!r}")
        return cls(
            r1=None if r1 is None else float(r1),
            planner=planner if isinstance(planner, str) else None,
            seed=seed if isinstance(seed, int) and not isinstance(seed, bool) else None,
            path=_points(result, "path", source),
            pruned_path=_points(result, "pruned_path", source),
            smoothed_path=_points(result, "smoothed_path", source),
            waypoints=_points(result, "waypoints", source),
            middle=None if middle is None else _array(middle, f"{source}: middle_point", (3,)),
            trees=tuple(trees),
            corridor=_corridor(result.get("corridor"), source),
        )


def _corridor(corridor: Any, source: str) -> np.ndarray | None:
    """(K, 3, 3) the corner triangles of a result's ``corridor`` (None when it has none)."""
    if corridor is None:
        return None
    corners = corridor.get("corners") if isinstance(corridor, dict) else None
    if not isinstance(corners, list) or not all(isinstance(c, dict) for c in corners):
        raise InputError(f"{source}: corridor.corners: must be a list of objects")
    where = f"{source}: corridor.corners"
    return _array(
        [[c.get("entry"), c.get("corner"), c.get("exit")] for c in corners], where, (-1, 3, 3)
    )


def _points(result: dict[str, Any], key: str, source: str) -> np.ndarray | None:
    value = result.get(key)
    if value is None:
        return None
    if isinstance(value, dict):  # e.g. {"points": [...]} from a richer result
        value = value.get("points", value.get("path"))
        if value is None:
            return None
    if isinstance(value, list) and value and isinstance(value[0], dict):
        # waypoints as objects: take their local x, y, z
        try:
            value = [[w["x"], w["y"], w["z"]] for w in value]
        except (KeyError, TypeError):
            raise InputError(f"{source}: {key}: must be points [x, y, z]") from None
    points = _array(value, f"{source}: {key}", (-1, 3))
    return points if len(points) else None


def _array(value: Any, where: str, shape: tuple[int, ...]) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: must be numbers in the shape {_shape_text(shape)}") from None
    if array.size == 0 and len(shape) > 1:
        return np.zeros((0, *shape[1:]))
    if array.ndim != len(shape) or any(
        s != -1 and s != a for s, a in zip(shape, array.shape, strict=True)
    ):
        raise InputError(
            f"{where}: must have the shape {_shape_text(shape)}, got {list(array.shape)}"
        )
    if not np.all(np.isfinite(array)):
        raise InputError(f"{where}: every coordinate must be finite")
    return array


def _shape_text(shape: tuple[int, ...]) -> str:
    return "[" + ", ".join("N" if s == -1 else str(s) for s in shape) + "]"


# ----------------------------------------------------------------------------------------------
# Sampling domains


@dataclass(frozen=True, eq=False)
class Domain:
    """A sampling domain of one pair of roots: a cylinder or an informed ellipsoid."""

    kind: str  # "cylinder" or "ellipsoid"
    pair: int  # 0: start side, 1: goal side (of the middle point)
    pair_count: int  # 1 without a middle point, else 2
    root_a: np.ndarray
    root_b: np.ndarray
    size: float  # cylinder: radius; ellipsoid: C_best

    def surface(self, resolution: int = 28) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, z) grids of the domain's surface, for plot_surface and for projections."""
        axis = self.root_b - self.root_a
        c_min = float(np.linalg.norm(axis))
        direction = axis / c_min if c_min > 0 else np.array([1.0, 0.0, 0.0])
        _, side, up = orthonormal_frame(direction).T
        angle = np.linspace(0.0, 2.0 * np.pi, resolution)
        if self.kind == "cylinder":
            along = np.linspace(0.0, 1.0, 2)
            t, a = np.meshgrid(along, angle)
            ring = self.size * (np.cos(a)[..., None] * side + np.sin(a)[..., None] * up)
            points = self.root_a + t[..., None] * axis + ring
            # closing discs at both ends
            r, a2 = np.meshgrid(np.linspace(0.0, self.size, 2), angle)
            disc = r[..., None] * (np.cos(a2)[..., None] * side + np.sin(a2)[..., None] * up)
            points = np.concatenate(
                [self.root_a + disc[:, ::-1], points, self.root_b + disc], axis=1
            )
        else:
            semi_major = 0.5 * self.size
            semi_minor = 0.5 * math.sqrt(max(self.size**2 - c_min**2, 0.0))
            u, v = np.meshgrid(np.linspace(0.0, np.pi, resolution // 2 + 1), angle)
            centre = 0.5 * (self.root_a + self.root_b)
            points = (
                centre
                + (semi_major * np.cos(u))[..., None] * direction
                + (semi_minor * np.sin(u) * np.cos(v))[..., None] * side
                + (semi_minor * np.sin(u) * np.sin(v))[..., None] * up
            )
        return points[..., 0], points[..., 1], points[..., 2]


def sampling_domains(world: World, data: PlotData, r1: float | None = None) -> list[Domain]:
    """The partition cylinders and informed ellipsoids of ``data``'s planner (see the module
    docstring); an unknown planner gets both kinds. Without a planner: none."""
    if data.planner is None:
        return []
    preset = PRESETS.get(data.planner)
    partition = preset is None or preset.partition
    informed = preset is None or preset.informed
    # Once the four-tree search has released its middle point (the optimisation phase), the
    # path no longer runs through it and one start-goal pair holds the domains.
    through_middle = data.middle is not None and (
        data.path is None or np.min(np.linalg.norm(data.path - data.middle, axis=1)) <= 1e-9
    )
    roots = [world.start, data.middle, world.goal] if through_middle else [world.start, world.goal]
    pairs = list(zip(roots[:-1], roots[1:], strict=True))
    # The radius the run used (recorded in its result), else the planners' default for world.
    if r1 is None:
        r1 = data.r1 if data.r1 is not None else PlannerParameters().resolved(world).r1
    radius = r1
    domains = []
    if partition:
        domains += [
            Domain("cylinder", i, len(pairs), a, b, radius) for i, (a, b) in enumerate(pairs)
        ]
    if informed and data.path is not None and len(data.path) >= 2:
        for i, ((a, b), c_best) in enumerate(
            zip(
                pairs,
                _pair_lengths(data.path, data.middle if through_middle else None),
                strict=True,
            )
        ):
            c_best = max(c_best, float(np.linalg.norm(b - a)))
            domains.append(Domain("ellipsoid", i, len(pairs), a, b, c_best))
    return domains


def _pair_lengths(path: np.ndarray, middle: np.ndarray | None) -> list[float]:
    """The path's length split at the middle point (its nearest vertex), or whole."""
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    if middle is None:
        return [float(steps.sum())]
    split = int(np.argmin(np.linalg.norm(path - middle, axis=1)))
    return [float(steps[:split].sum()), float(steps[split:].sum())]


# ----------------------------------------------------------------------------------------------
# The plan figure


# A plan result has these keys (uavplan plan --output RESULT.json); a JSON without them is not one.
RESULT_KEYS = ("planner", "success", "path")


def other_world(
    world: World, world_file: Path, result: dict[str, Any], result_file: Path
) -> str | None:
    """A sentence if ``result`` was planned on another world than ``world`` (by content:
    the result's world digest, or for older results its start and goal), else None."""
    named = result.get("world_name") or result.get("world") or "another world"
    digest = result.get("world_digest")
    if isinstance(digest, str):
        same = digest == world.digest
    else:
        path = result.get("path")
        ends = (path[0], path[-1]) if isinstance(path, list) and len(path) >= 2 else None
        same = ends is None or (
            np.allclose(ends[0], world.start) and np.allclose(ends[1], world.goal)
        )
    if same:
        return None
    return (
        f"--result: {result_file} was planned on another world ({named}), not {world_file}: "
        "its paths are drawn among obstacles they were not planned around"
    )


def read_result(path: Path) -> dict[str, Any]:
    """The plan result JSON at ``path``; any problem is one InputError line naming the file."""
    text = read_text_file(path, "--result: ")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(
            f"--result: {path}: not valid JSON "
            f"(line {error.lineno}, column {error.colno}): {error.msg}"
        ) from None
    if not isinstance(data, dict):
        raise InputError(f"--result: {path}: must be a JSON object (a plan result)")
    missing = [key for key in RESULT_KEYS if key not in data]
    if missing:
        raise InputError(
            f"--result: {path}: not a plan result (no {', '.join(missing)}; "
            "write one with uavplan plan WORLD --output RESULT.json)"
        )
    return data


def plot_result(
    world: World,
    result: dict[str, Any] | Any | None,
    path: str | os.PathLike[str],
    view: str = "all",
    trees: bool = True,
    domains: bool = True,
    option: str = "--output",
) -> Path:
    """Draw ``world`` and, if given, a plan result (the JSON of ``uavplan plan``, as read by
    ``read_result``, or a ``uavplan.run.MissionRun``) into ``path`` (.png, .pdf or .svg).
    ``view``: 3d, top, front, or all three side by side. ``option`` names the path in error
    messages."""
    target = check_figure_path(path, option)
    figure = plot_figure(world, result, view, trees, domains)
    _save(figure, target)
    return target


def plot_figure(
    world: World,
    result: dict[str, Any] | Any | None,
    view: str = "all",
    trees: bool = True,
    domains: bool = True,
):
    """The matplotlib Figure :func:`plot_result` writes (its arguments), not yet saved."""
    if result is not None and not isinstance(result, dict):
        result = result.to_dict()  # a MissionRun: its JSON plan result
    check_view(view)
    data = PlotData.from_result(result)
    figure_module, _ = _matplotlib()
    views = ["3d", "top", "front"] if view == "all" else [view]
    shown_domains = sampling_domains(world, data) if domains else []
    # The legend's entries are known only once drawn; size the figure for the most it can hold.
    entries = _legend_size(world, data, trees, shown_domains)
    columns = 6 if len(views) == 3 else 3
    legend_height = 0.25 * math.ceil(entries / columns) + 0.25
    plot_height = 6.6 if len(views) == 1 else 6.2
    height = plot_height + legend_height
    width = 8.5 if len(views) == 1 else 20.0
    figure = figure_module.Figure(figsize=(12.0 if view == "profile" else width, height))
    legend: dict[str, Any] = {}
    for index, name in enumerate(views):
        if name == "profile":
            axes = figure.add_subplot(1, 1, 1)
            draw_profile(axes, world, data, legend)
        elif name == "3d":
            axes = figure.add_subplot(1, len(views), index + 1, projection="3d")
            _draw_3d(axes, world, data, trees, shown_domains, legend)
        else:
            axes = figure.add_subplot(1, len(views), index + 1)
            _draw_plane(axes, world, data, trees, shown_domains, legend, name)
            if name == "top":
                draw_fence(axes, result, legend)
    figure.suptitle(_figure_title(world, data), fontsize=13)
    figure.legend(
        list(legend.values()),
        list(legend.keys()),
        loc="lower center",
        ncol=min(max(len(legend), 1), columns),
        fontsize=9,
        frameon=False,
    )
    figure.subplots_adjust(
        left=0.08 if len(views) == 1 else 0.04,
        right=0.97,
        top=1.0 - 0.75 / height,
        bottom=(legend_height + 0.55) / height,
        wspace=0.22,
    )
    return figure


def _legend_size(world: World, data: PlotData, trees: bool, domains: list[Domain]) -> int:
    """How many entries the legend will have (at most)."""
    count = (1 if world.obstacle_count else 0) + 2 + (data.middle is not None) + len(domains)
    count += sum(getattr(data, key) is not None for key in PATH_STYLES)
    count += data.waypoints is not None
    count += data.corridor is not None and len(data.corridor) > 0
    count += 0 if world.terrain is None else 4  # ground, clearance band, ceiling, no room
    if trees:
        count += sum(1 for _, edges in data.trees if len(edges))
    return count


def _figure_title(world: World, data: PlotData) -> str:
    title = f"Environment {world.name}" if world.name else "World"
    if data.planner:
        title += f" — {data.planner}"
        if data.seed is not None:
            title += f" (seed {data.seed})"
    if data.planner and data.path is None:
        title += ": no path"
    if data.path is not None:
        length = float(np.linalg.norm(np.diff(data.path, axis=0), axis=1).sum())
        title += f": raw path {length:.3f} m"
        for key in ("pruned_path", "smoothed_path"):  # the title keeps the pipeline's order
            points = getattr(data, key)
            if points is not None:
                part = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
                title += f", {PATH_STYLES[key][0].split()[0]} {part:.3f} m"
    return title


def _draw_3d(
    axes, world: World, data: PlotData, trees: bool, domains: list[Domain], legend
) -> None:
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    surface = {"color": OBSTACLE_COLOUR, "alpha": 0.35, "linewidth": 0, "shade": True}
    for centre, radius in zip(world.spheres.centers, world.spheres.radii, strict=True):
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.linspace(0, np.pi, 16))
        axes.plot_surface(
            centre[0] + radius * np.cos(u) * np.sin(v),
            centre[1] + radius * np.sin(u) * np.sin(v),
            centre[2] + radius * np.cos(v),
            **surface,
        )
    c = world.cylinders
    for centre, radius, low, high in zip(c.centers, c.radii, c.z_min, c.z_max, strict=True):
        a, z = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.array([low, high]))
        axes.plot_surface(
            centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), z, **surface
        )
        a, r = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.array([0.0, radius]))
        for height in (low, high):
            axes.plot_surface(
                centre[0] + r * np.cos(a),
                centre[1] + r * np.sin(a),
                np.full_like(a, height),
                **surface,
            )
    for low, high in zip(world.boxes.mins, world.boxes.maxs, strict=True):
        axes.add_collection3d(
            Poly3DCollection(
                _box_faces(low, high),
                facecolor=OBSTACLE_COLOUR,
                alpha=0.35,
                edgecolor="#5a2d0c",
                linewidth=0.5,
            )
        )
    p = world.prisms
    for shell, holes, low, high in zip(p.shells, p.holes, p.z_min, p.z_max, strict=True):
        axes.add_collection3d(
            Poly3DCollection(
                _prism_faces(shell, holes, low, high),
                facecolor=OBSTACLE_COLOUR,
                alpha=0.35,
                edgecolor="#5a2d0c",
                linewidth=0.3,
            )
        )
    if world.obstacle_count:
        legend.setdefault("obstacles", Patch(facecolor=OBSTACLE_COLOUR, alpha=0.5))
    if world.terrain is not None:
        _ground_surface(axes, world, legend)
    for domain in domains:
        x, y, z = domain.surface()
        colour = PAIR_COLOURS[domain.pair % 2]
        axes.plot_surface(
            x,
            y,
            z,
            color=colour,
            alpha=0.10 if domain.kind == "cylinder" else 0.07,
            linewidth=0,
            shade=False,
        )
        legend.setdefault(_domain_label(domain, world), Patch(facecolor=colour, alpha=0.25))
    if trees:
        for name, edges in data.trees:
            if len(edges) == 0:
                continue
            colour = TREE_COLOURS.get(name, "#1f77b4")
            axes.add_collection3d(Line3DCollection(edges, colors=colour, linewidths=0.7, alpha=0.8))
            nodes = edges.reshape(-1, 3)
            axes.scatter(nodes[:, 0], nodes[:, 1], nodes[:, 2], s=2, c="black", depthshade=False)
            legend.setdefault(_tree_label(name, len(edges)), _line(colour, 1.2))
    if data.corridor is not None and len(data.corridor):
        axes.add_collection3d(
            Poly3DCollection(data.corridor, facecolor=CORRIDOR_COLOUR, alpha=0.45, linewidth=0)
        )
        legend.setdefault("swept corridor", Patch(facecolor=CORRIDOR_COLOUR, alpha=0.5))
    for key, (label, colour, style, width) in PATH_STYLES.items():
        points = getattr(data, key)
        if points is not None:
            (handle,) = axes.plot(
                points[:, 0], points[:, 1], points[:, 2], style, color=colour, linewidth=width
            )
            legend.setdefault(label, handle)
    if data.waypoints is not None:
        w = data.waypoints
        handle = axes.scatter(
            w[:, 0],
            w[:, 1],
            w[:, 2],
            s=28,
            c=WAYPOINT_COLOUR,
            edgecolors="black",
            linewidths=0.6,
            depthshade=False,
            zorder=5,
        )
        legend.setdefault(f"waypoints ({len(w)})", handle)
    _markers_3d(axes, world, data, legend)
    lo, hi = world.bounds_min, world.bounds_max
    axes.set_xlim(lo[0], hi[0])
    axes.set_ylim(lo[1], hi[1])
    axes.set_zlim(lo[2], hi[2])
    axes.set_box_aspect(tuple(np.maximum(world.extent, 1e-9 * world.scale)))
    axes.set_xlabel("x east (m)")
    axes.set_ylabel("y north (m)")
    axes.set_zlabel("z up (m)")
    axes.set_title("3-D view")


def _markers_3d(axes, world: World, data: PlotData, legend) -> None:
    for point, colour, label, marker in _marker_specs(world, data):
        handle = axes.scatter(
            [point[0]],
            [point[1]],
            [point[2]],
            s=70,
            c=colour,
            marker=marker,
            edgecolors="black",
            linewidths=0.8,
            depthshade=False,
            zorder=6,
        )
        legend.setdefault(label, handle)


def _marker_specs(world: World, data: PlotData):
    specs = [(world.start, START_COLOUR, "start", "o"), (world.goal, GOAL_COLOUR, "goal", "o")]
    if data.middle is not None:
        specs.append((data.middle, MIDDLE_COLOUR, "middle point", "D"))
    return specs


def _draw_plane(
    axes, world: World, data: PlotData, trees: bool, domains: list[Domain], legend, view: str
) -> None:
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle, Patch, PathPatch, Polygon, Rectangle
    from scipy.spatial import ConvexHull, QhullError

    first, second = (0, 1) if view == "top" else (0, 2)
    if world.terrain is not None:
        (_hillshade if view == "top" else _skyline)(axes, world, legend)
    obstacle = {
        "facecolor": OBSTACLE_COLOUR,
        "alpha": 0.45,
        "edgecolor": "#5a2d0c",
        "linewidth": 0.8,
    }
    for centre, radius in zip(world.spheres.centers, world.spheres.radii, strict=True):
        axes.add_patch(Circle((centre[first], centre[second]), radius, **obstacle))
    c = world.cylinders
    for centre, radius, low, high in zip(c.centers, c.radii, c.z_min, c.z_max, strict=True):
        if view == "top":
            axes.add_patch(Circle((centre[0], centre[1]), radius, **obstacle))
        else:
            axes.add_patch(Rectangle((centre[0] - radius, low), 2 * radius, high - low, **obstacle))
    for low, high in zip(world.boxes.mins, world.boxes.maxs, strict=True):
        axes.add_patch(
            Rectangle(
                (low[first], low[second]),
                high[first] - low[first],
                high[second] - low[second],
                **obstacle,
            )
        )
    p = world.prisms
    for shell, holes, low, high in zip(p.shells, p.holes, p.z_min, p.z_max, strict=True):
        if view == "top":
            axes.add_patch(PathPatch(_footprint_path(shell, holes), **obstacle))
        else:  # a prism seen from the front is its x range by its z range
            left, right = float(shell[:, 0].min()), float(shell[:, 0].max())
            axes.add_patch(Rectangle((left, low), right - left, high - low, **obstacle))
    if world.obstacle_count:
        legend.setdefault("obstacles", Patch(facecolor=OBSTACLE_COLOUR, alpha=0.5))
    for domain in domains:
        x, y, z = domain.surface()
        coordinates = np.column_stack([x.ravel(), y.ravel(), z.ravel()])[:, [first, second]]
        colour = PAIR_COLOURS[domain.pair % 2]
        try:
            hull = ConvexHull(coordinates)
        except QhullError:  # a flat domain (e.g. an ellipsoid of a straight path)
            continue
        outline = coordinates[hull.vertices]
        axes.add_patch(Polygon(outline, closed=True, facecolor=colour, alpha=0.10, linewidth=0))
        # The outline above the trees, so a dense tree cannot hide the domain.
        axes.add_patch(
            Polygon(
                outline,
                closed=True,
                fill=False,
                edgecolor=colour,
                alpha=0.7,
                linewidth=1.1,
                linestyle="-" if domain.kind == "cylinder" else "--",
                zorder=3.5,
            )
        )
        legend.setdefault(_domain_label(domain, world), Patch(facecolor=colour, alpha=0.25))
    if trees:
        for name, edges in data.trees:
            if len(edges) == 0:
                continue
            colour = TREE_COLOURS.get(name, "#1f77b4")
            axes.add_collection(
                LineCollection(
                    edges[:, :, [first, second]], colors=colour, linewidths=0.7, alpha=0.8
                )
            )
            nodes = edges.reshape(-1, 3)
            axes.plot(nodes[:, first], nodes[:, second], ".", color="black", markersize=2)
            legend.setdefault(_tree_label(name, len(edges)), _line(colour, 1.2))
    if data.corridor is not None and len(data.corridor):
        from matplotlib.collections import PolyCollection

        axes.add_collection(
            PolyCollection(
                data.corridor[:, :, [first, second]],
                facecolor=CORRIDOR_COLOUR,
                alpha=0.45,
                linewidth=0,
                zorder=3,
            )
        )
        legend.setdefault("swept corridor", _patch(CORRIDOR_COLOUR))
    for key, (label, colour, style, width) in PATH_STYLES.items():
        points = getattr(data, key)
        if points is not None:
            (handle,) = axes.plot(
                points[:, first], points[:, second], style, color=colour, linewidth=width, zorder=4
            )
            legend.setdefault(label, handle)
    if data.waypoints is not None:
        w = data.waypoints
        handle = axes.scatter(
            w[:, first],
            w[:, second],
            s=28,
            c=WAYPOINT_COLOUR,
            edgecolors="black",
            linewidths=0.6,
            zorder=5,
        )
        legend.setdefault(f"waypoints ({len(w)})", handle)
    for point, colour, label, marker in _marker_specs(world, data):
        handle = axes.scatter(
            [point[first]],
            [point[second]],
            s=70,
            c=colour,
            marker=marker,
            edgecolors="black",
            linewidths=0.8,
            zorder=6,
            clip_on=False,
        )
        legend.setdefault(label, handle)
    lo, hi = world.bounds_min, world.bounds_max
    axes.set_xlim(lo[first], hi[first])
    axes.set_ylim(lo[second], hi[second])
    axes.set_aspect("equal")
    axes.grid(True, color="#dddddd", linewidth=0.6)
    axes.set_axisbelow(True)
    names = ("x east (m)", "y north (m)", "z up (m)")
    axes.set_xlabel(names[first])
    axes.set_ylabel(names[second])
    axes.set_title("top view (x-y)" if view == "top" else "front view (x-z)")


# ----------------------------------------------------------------------------------------------
# The ground: hillshade and contours from the top, its skyline from the front, a surface in
# 3-D, and the terrain profile along the flown line


def _ground_grid(world: World) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The terrain's node coordinates (NX,), (NY,) and heights (NY, NX) inside the bounds
    (the grid's padding cell left out)."""
    terrain = world.terrain
    ny, nx = terrain.shape
    xs = terrain.x0 + terrain.dx * np.arange(nx)
    ys = terrain.y0 + terrain.dy * np.arange(ny)
    slack = 1e-9 * world.scale
    columns = (xs >= world.bounds_min[0] - slack) & (xs <= world.bounds_max[0] + slack)
    rows = (ys >= world.bounds_min[1] - slack) & (ys <= world.bounds_max[1] + slack)
    return xs[columns], ys[rows], terrain.heights[np.ix_(rows, columns)]


def _terrain_colours(heights: np.ndarray):
    """The land part of matplotlib's terrain colormap (its blues are water, which a DEM's
    lowest ground is not), scaled to the heights."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap, Normalize

    land = ListedColormap(colormaps["terrain"](np.linspace(0.25, 1.0, 256)), name="land")
    low, high = float(heights.min()), float(heights.max())
    return land, Normalize(low, high if high > low else low + 1.0)


def _hillshade(axes, world: World, legend) -> None:
    """The ground from the top: a hillshade tinted by height, contour lines, and (hatched) the
    ground where the clearance leaves no room under the ceiling."""
    from matplotlib.colors import LightSource
    from matplotlib.patches import Patch

    xs, ys, heights = _ground_grid(world)
    colours, norm = _terrain_colours(heights)
    terrain = world.terrain
    light = LightSource(azdeg=315, altdeg=45)
    shaded = light.shade(
        heights, cmap=colours, norm=norm, blend_mode="soft", dx=terrain.dx, dy=terrain.dy
    )
    image = axes.imshow(
        shaded,
        origin="lower",
        extent=(
            xs[0] - terrain.dx / 2,
            xs[-1] + terrain.dx / 2,
            ys[0] - terrain.dy / 2,
            ys[-1] + terrain.dy / 2,
        ),
        interpolation="bilinear",
        alpha=0.85,
        zorder=0,
    )
    image.set_gid("hillshade")
    legend.setdefault("ground (hillshade)", Patch(facecolor=colours(0.45)))
    from matplotlib.ticker import MaxNLocator

    low, high = float(heights.min()), float(heights.max())
    levels = [v for v in MaxNLocator(10).tick_values(low, high) if low < v < high]
    if levels:
        lines = axes.contour(
            xs, ys, heights, levels=levels, colors="#3b2f22", linewidths=0.5, zorder=1
        )
        lines.set_gid("contours")
        axes.clabel(lines, fontsize=6, fmt="%.0f m")
    # No room under the ceiling: the ground plus the clearance above the bounds' top.
    blocked = heights + terrain.clearance > world.bounds_max[2]
    if blocked.any():
        hatched = axes.contourf(
            xs,
            ys,
            blocked.astype(float),
            levels=[0.5, 1.5],
            colors="none",
            hatches=["xx"],
            zorder=1,
        )
        hatched.set_gid("no room")
        legend.setdefault(
            "ground + clearance above the ceiling", Patch(facecolor="white", hatch="xx")
        )


def _skyline(axes, world: World, legend) -> None:
    """The ground from the front: its highest point across y at each x, filled."""
    from matplotlib.patches import Patch

    xs, _, heights = _ground_grid(world)
    skyline = heights.max(axis=0)
    floor = min(float(world.bounds_min[2]), float(skyline.min()))
    area = axes.fill_between(xs, floor, skyline, color=GROUND_COLOUR, alpha=0.35, zorder=0)
    area.set_gid("skyline")
    legend.setdefault("ground (highest across y)", Patch(facecolor=GROUND_COLOUR, alpha=0.35))


def _ground_surface(axes, world: World, legend) -> None:
    """The ground as a 3-D surface (every k-th node, at most SURFACE_NODES a side), cut at the
    ceiling so the view keeps the bounds' box."""
    from matplotlib.patches import Patch

    xs, ys, heights = _ground_grid(world)
    row_step = max(1, math.ceil(len(ys) / SURFACE_NODES))
    column_step = max(1, math.ceil(len(xs) / SURFACE_NODES))
    rows = np.unique(np.r_[np.arange(0, len(ys), row_step), len(ys) - 1])
    columns = np.unique(np.r_[np.arange(0, len(xs), column_step), len(xs) - 1])
    gx, gy = np.meshgrid(xs[columns], ys[rows])
    z = np.minimum(heights[np.ix_(rows, columns)], world.bounds_max[2])
    colours, norm = _terrain_colours(heights)
    surface = axes.plot_surface(
        gx, gy, z, cmap=colours, norm=norm, alpha=0.6, linewidth=0, antialiased=False
    )
    surface.set_gid("ground surface")
    legend.setdefault("ground (cut at the ceiling)", Patch(facecolor=colours(0.45)))


@dataclass(frozen=True, eq=False)
class Profile:
    """A polyline sampled for the terrain profile: ``distance`` (S,) metres along it
    (horizontally, as QGroundControl's profile), ``points`` (S, 3) on it, ``ground`` (S,)
    under them (None without terrain), and ``vertices`` (N,) the distance of each vertex."""

    name: str
    distance: np.ndarray
    points: np.ndarray
    ground: np.ndarray | None
    vertices: np.ndarray
    vertex_points: np.ndarray


def flown_line(world: World, data: PlotData) -> tuple[str, np.ndarray]:
    """The line the profile follows: the waypoints' legs (what the vehicle flies), else the
    smoothed, pruned or raw path, else the straight line from start to goal."""
    for key, name in (
        ("waypoints", "waypoint legs"),
        ("smoothed_path", "smoothed path"),
        ("pruned_path", "pruned path"),
        ("path", "raw path"),
    ):
        points = getattr(data, key)
        if points is not None and len(points) >= 2:
            return name, points
    return "straight line start to goal", np.vstack([world.start, world.goal])


def terrain_profile(world: World, name: str, points: np.ndarray) -> Profile:
    """``points`` (N, 3) sampled every half DEM cell (or 1/500 of the world's scale), with at
    most PROFILE_SAMPLES samples, every vertex among them."""
    legs = np.diff(points, axis=0)
    horizontal = np.linalg.norm(legs[:, :2], axis=1)
    vertices = np.concatenate([[0.0], np.cumsum(horizontal)])
    total = float(vertices[-1])
    terrain = world.terrain
    spacing = 0.5 * min(terrain.dx, terrain.dy) if terrain is not None else world.scale / 500
    # Fine enough that the narrowest obstacle spans several samples where the line crosses it.
    spacing = min(spacing, _narrowest_footprint(world) / 8)
    spacing = max(spacing, total / PROFILE_SAMPLES, 1e-12)
    samples = [points[:1]]
    distances = [vertices[:1]]
    for leg, (a, b) in enumerate(zip(points[:-1], points[1:])):
        count = max(1, math.ceil(horizontal[leg] / spacing))
        t = np.arange(1, count + 1) / count
        samples.append(a + t[:, None] * (b - a))
        distances.append(vertices[leg] + t * horizontal[leg])
    sampled = np.vstack(samples)
    ground = None if terrain is None else terrain.ground(sampled)
    return Profile(name, np.concatenate(distances), sampled, ground, vertices, points)


def _narrowest_footprint(world: World) -> float:
    """The least half-width of an obstacle's footprint (its radius, or half its box's or
    footprint's shorter side); inf without obstacles."""
    p = world.prisms
    sizes = [
        world.spheres.radii,
        world.cylinders.radii,
        0.5 * np.min(world.boxes.maxs[:, :2] - world.boxes.mins[:, :2], axis=1),
        0.5 * np.min(p.xy_high - p.xy_low, axis=1) if len(p) else np.zeros(0),
    ]
    every = np.concatenate([np.ravel(size) for size in sizes])
    return float(every.min()) if len(every) else math.inf


def _vertical_extents(world: World, xy: np.ndarray):
    """Each obstacle over the (S, 2) points: (S,) whether a point is inside its footprint, and
    (S,) the obstacle's lowest and highest z there."""
    for centre, radius in zip(world.spheres.centers, world.spheres.radii, strict=True):
        reach2 = radius**2 - np.sum((xy - centre[:2]) ** 2, axis=1)
        half = np.sqrt(np.maximum(reach2, 0.0))
        yield reach2 > 0, centre[2] - half, centre[2] + half
    c = world.cylinders
    for centre, radius, low, high in zip(c.centers, c.radii, c.z_min, c.z_max, strict=True):
        inside = np.sum((xy - centre) ** 2, axis=1) <= radius**2
        yield inside, np.full(len(xy), low), np.full(len(xy), high)
    for low, high in zip(world.boxes.mins, world.boxes.maxs, strict=True):
        inside = np.all((xy >= low[:2]) & (xy <= high[:2]), axis=1)
        yield inside, np.full(len(xy), low[2]), np.full(len(xy), high[2])
    p = world.prisms
    for shell, holes, low, high in zip(p.shells, p.holes, p.z_min, p.z_max, strict=True):
        inside = _footprint_path(shell, holes).contains_points(xy)
        yield inside, np.full(len(xy), low), np.full(len(xy), high)


def draw_profile(axes, world: World, data: PlotData, legend) -> Profile:
    """The terrain profile (after QGroundControl's): along the flown line, distance on x and
    altitude on y — the ground, the clearance band above it, the ceiling, every obstacle the
    line passes under, over or through (its vertical extent over the stretch it covers), the
    line and its waypoints (numbered, 0 = start)."""
    from matplotlib.patches import Patch

    name, points = flown_line(world, data)
    profile = terrain_profile(world, name, points)
    s = profile.distance
    floor = float(world.bounds_min[2])
    if profile.ground is not None:
        floor = min(floor, float(profile.ground.min()))
        clearance = world.terrain.clearance
        ground = axes.fill_between(s, floor, profile.ground, color=GROUND_COLOUR, alpha=0.55)
        ground.set_gid("ground")
        legend.setdefault("ground", Patch(facecolor=GROUND_COLOUR, alpha=0.55))
        band = axes.fill_between(
            s,
            profile.ground,
            profile.ground + clearance,
            color=CLEARANCE_COLOUR,
            alpha=0.45,
            linewidth=0,
        )
        band.set_gid("clearance band")
        legend.setdefault(
            f"clearance band ({clearance:g} m)", Patch(facecolor=CLEARANCE_COLOUR, alpha=0.45)
        )
    crossed = 0
    for inside, low, high in _vertical_extents(world, profile.points[:, :2]):
        if not inside.any():
            continue
        crossed += 1
        area = axes.fill_between(
            s,
            low,
            high,
            where=inside,
            color=OBSTACLE_COLOUR,
            alpha=0.5,
            linewidth=0.6,
            edgecolor="#5a2d0c",
        )
        area.set_gid("obstacle")
    if crossed:
        legend.setdefault(
            "obstacles the line passes (under, over or through)",
            Patch(facecolor=OBSTACLE_COLOUR, alpha=0.5),
        )
    ceiling = axes.axhline(world.bounds_max[2], color=CEILING_COLOUR, linestyle="--", linewidth=1)
    ceiling.set_gid("ceiling")
    legend.setdefault("ceiling (bounds' top)", ceiling)
    (line,) = axes.plot(s, profile.points[:, 2], color="#d6008f", linewidth=1.8, zorder=4)
    line.set_gid("flown line")
    legend.setdefault(name, line)
    if profile.name == "waypoint legs":
        marks = axes.scatter(
            profile.vertices,
            profile.vertex_points[:, 2],
            s=28,
            c=WAYPOINT_COLOUR,
            edgecolors="black",
            linewidths=0.6,
            zorder=5,
        )
        marks.set_gid("waypoints")
        legend.setdefault(f"waypoints ({len(profile.vertices)})", marks)
        every = max(1, math.ceil(len(profile.vertices) / 25))  # numbers that stay legible
        for index in range(0, len(profile.vertices), every):
            axes.annotate(
                str(index),
                (profile.vertices[index], profile.vertex_points[index, 2]),
                textcoords="offset points",
                xytext=(0, 6),
                ha="center",
                fontsize=7,
            )
    top = max(float(world.bounds_max[2]), float(profile.points[:, 2].max()))
    if profile.ground is not None:
        top = max(top, float(profile.ground.max()))
    axes.set_xlim(0.0, max(float(s[-1]), 1e-9 * world.scale))
    axes.set_ylim(floor, top + 0.05 * (top - floor))
    axes.grid(True, color="#dddddd", linewidth=0.6)
    axes.set_axisbelow(True)
    axes.set_xlabel(f"distance along the {name} (m, horizontal)")
    axes.set_ylabel("z up (m)")
    axes.set_title(f"terrain profile along the {name}")
    return profile


def draw_fence(axes, result: dict[str, Any] | None, legend) -> None:
    """The plan result's geofence (``mission.fence``) on a top view: inclusion zones dashed
    green, exclusion zones hatched red; the view widens to show the inclusion margin."""
    mission_data = result.get("mission") if isinstance(result, dict) else None
    if not isinstance(mission_data, dict) or not mission_data.get("fence"):
        return
    from matplotlib.patches import Polygon

    from uavplan.mission.fence import fence_local_outlines
    from uavplan.mission.serialize import mission_from_dict

    mission = mission_from_dict(mission_data, source="result: mission")
    for inclusion, outline in fence_local_outlines(mission.fence, mission.home):
        style = (
            {"fill": False, "edgecolor": "#2ca02c", "linestyle": "--", "linewidth": 1.4}
            if inclusion
            else {"facecolor": "none", "edgecolor": "#d62728", "hatch": "//", "linewidth": 1.0}
        )
        patch = Polygon(outline, closed=True, zorder=3.6, **style)
        axes.add_patch(patch)
        legend.setdefault("fence inclusion" if inclusion else "fence exclusion", patch)
        if inclusion:
            (x0, x1), (y0, y1) = axes.get_xlim(), axes.get_ylim()
            pad = 0.03 * (outline.max(axis=0) - outline.min(axis=0))
            low, high = outline.min(axis=0) - pad, outline.max(axis=0) + pad
            axes.set_xlim(min(x0, low[0]), max(x1, high[0]))
            axes.set_ylim(min(y0, low[1]), max(y1, high[1]))


def _domain_label(domain: Domain, world: World) -> str:
    side = f" ({('start', 'goal')[domain.pair % 2]} side)" if domain.pair_count > 1 else ""
    if domain.kind == "cylinder":
        return f"partition cylinder, r1 = {domain.size:.3g} m{side}"
    return f"informed ellipsoid, C_best = {domain.size:.3f} m{side}"


def _tree_label(name: str, branches: int) -> str:
    return f"tree {name} ({branches} branch{'' if branches == 1 else 'es'})"


def _counter_clockwise(ring: np.ndarray, wanted: bool = True) -> np.ndarray:
    x, y = ring[:, 0], ring[:, 1]
    area = float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    return ring if (area > 0) == wanted else ring[::-1]


def _footprint_path(shell: np.ndarray, holes: tuple[np.ndarray, ...]):
    """A footprint as one matplotlib path: the shell counter-clockwise, the holes clockwise,
    so that the holes stay empty under either fill rule."""
    from matplotlib.path import Path as DrawnPath

    rings = [_counter_clockwise(shell)] + [_counter_clockwise(h, False) for h in holes]
    vertices, codes = [], []
    for ring in rings:
        vertices += [*ring.tolist(), ring[0].tolist()]
        codes += [DrawnPath.MOVETO] + [DrawnPath.LINETO] * (len(ring) - 1) + [DrawnPath.CLOSEPOLY]
    return DrawnPath(vertices, codes)


def _prism_faces(
    shell: np.ndarray, holes: tuple[np.ndarray, ...], low: float, high: float
) -> list[np.ndarray]:
    """(n, 3) polygons: a wall per ring edge, the floor and the roof (triangulated when the
    footprint has holes, which a drawn polygon cannot have)."""
    faces = []
    for ring in (shell, *holes):
        nxt = np.roll(ring, -1, axis=0)
        for (x0, y0), (x1, y1) in zip(ring, nxt, strict=True):
            faces.append(np.array([[x0, y0, low], [x1, y1, low], [x1, y1, high], [x0, y0, high]]))
    if holes:
        import shapely

        triangles = shapely.constrained_delaunay_triangles(shapely.Polygon(shell, holes))
        caps = [np.asarray(t.exterior.coords)[:3] for t in shapely.get_parts(triangles)]
    else:
        caps = [shell]
    for cap in caps:
        for height in (low, high):
            faces.append(np.column_stack([cap, np.full(len(cap), height)]))
    return faces


def _box_faces(low: np.ndarray, high: np.ndarray) -> list[np.ndarray]:
    x0, y0, z0 = low
    x1, y1, z1 = high
    corners = np.array(
        [
            [x0, y0, z0],
            [x1, y0, z0],
            [x1, y1, z0],
            [x0, y1, z0],
            [x0, y0, z1],
            [x1, y0, z1],
            [x1, y1, z1],
            [x0, y1, z1],
        ]
    )
    faces = ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (0, 3, 7, 4))
    return [corners[list(face)] for face in faces]


def _line(colour: str, width: float):
    from matplotlib.lines import Line2D

    return Line2D([], [], color=colour, linewidth=width)


# ----------------------------------------------------------------------------------------------
# The benchmark's bar charts


_BAR_METRICS = (
    ("length_m", "Average path length (m)"),
    ("time_ms", "Average running time (ms)"),
    ("samples", "Average number of samples"),
    ("nodes", "Average number of tree nodes"),
)


def bench_bar_chart(summary: BenchSummary, path: str | os.PathLike[str]) -> Path:
    """Bar charts of the benchmark's tables, after the paper's Figures 22, 24 and 26.

    One row per world and kind of budget (first path; fixed budgets), one panel per quantity:
    average path length, running time, samples (and, for fixed budgets, tree nodes — with an
    iteration budget every run draws the same number of samples). Bars are grouped by budget,
    one colour per planner; the whiskers span min to max over the successful runs."""
    target = check_figure_path(path, "--plot")
    figure_module, _ = _matplotlib()
    rows: list[tuple[str, list[str], bool]] = []
    for world in summary.worlds:
        budgets = [b for b in summary.budgets if summary.rows_for(world, b)]
        first = [b for b in budgets if summary.rows_for(world, b)[0].first_solution]
        fixed = [b for b in budgets if b not in first]
        if first:
            rows.append((world, first, True))
        if fixed:
            rows.append((world, fixed, False))
    if not rows:
        raise InputError("--plot: the benchmark has no results to draw")
    columns = 4 if any(not is_first for _, _, is_first in rows) else 3
    height = 3.6 * len(rows) + 1.4
    figure = figure_module.Figure(figsize=(4.6 * columns, height))
    planners = list(summary.planners)
    colours = {p: PLANNER_COLOURS[i % len(PLANNER_COLOURS)] for i, p in enumerate(planners)}
    for row_index, (world, budgets, is_first) in enumerate(rows):
        metrics = _BAR_METRICS[:3] if is_first else _BAR_METRICS
        world_name = summary.rows_for(world, budgets[0])[0].world_name
        for column, (attribute, label) in enumerate(metrics):
            axes = figure.add_subplot(len(rows), columns, row_index * columns + column + 1)
            width = 0.8 / max(len(planners), 1)
            for p_index, planner in enumerate(planners):
                averages, low, high, xs = [], [], [], []
                for b_index, budget in enumerate(budgets):
                    try:
                        stat = getattr(summary.row(world, budget, planner), attribute)
                    except KeyError:
                        continue
                    if stat is None:
                        continue
                    xs.append(b_index - 0.4 + width * (p_index + 0.5))
                    averages.append(stat.average)
                    # Whiskers are lengths: never negative, whatever the rounding.
                    low.append(max(stat.average - stat.minimum, 0.0))
                    high.append(max(stat.maximum - stat.average, 0.0))
                axes.bar(
                    xs,
                    averages,
                    width * 0.92,
                    color=colours[planner],
                    label=planner,
                    yerr=[low, high],
                    capsize=2,
                    error_kw={"linewidth": 0.7, "ecolor": "#333333"},
                )
            axes.set_xticks(range(len(budgets)))
            axes.set_xticklabels(budgets, fontsize=8)
            axes.set_ylabel(label, fontsize=9)
            axes.grid(True, axis="y", color="#dddddd", linewidth=0.6)
            axes.set_axisbelow(True)
            kind = "first path" if is_first else "fixed budgets"
            axes.set_title(
                f"{world_name}, {kind}: {label.split('(')[0].strip().lower()}", fontsize=9
            )
    handles = [_patch(colours[p]) for p in planners]
    labels = [
        p if any(r.successes for r in summary.rows if r.planner == p) else f"{p} (no path found)"
        for p in planners
    ]
    figure.legend(handles, labels, loc="lower center", ncol=len(planners), frameon=False)
    figure.subplots_adjust(
        left=0.07,
        right=0.98,
        top=1.0 - 0.75 / height,
        bottom=0.75 / height,
        hspace=0.45,
        wspace=0.32,
    )
    figure.suptitle("Benchmark: averages over the successful runs (whiskers: min to max)")
    _save(figure, target)
    return target


def _patch(colour: str):
    from matplotlib.patches import Patch

    return Patch(facecolor=colour)


# ----------------------------------------------------------------------------------------------
# Files


def _save(figure, target: Path) -> None:
    buffer = io.BytesIO()
    figure.savefig(buffer, format=FIGURE_FORMATS[target.suffix.lower()], dpi=DPI)
    try:
        atomic_write_bytes(target, buffer.getvalue())
    except OSError as error:
        raise InputError(f"{target}: cannot write: {error.strerror}") from None


def _matplotlib():
    """matplotlib's Figure module (and mplot3d registered), imported on first use."""
    try:
        import matplotlib.figure as figure_module
        import mpl_toolkits.mplot3d as mplot3d
    except ImportError:  # pragma: no cover - matplotlib is a dependency
        raise InputError("plotting needs matplotlib: pip install matplotlib") from None
    return figure_module, mplot3d

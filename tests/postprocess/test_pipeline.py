"""The whole post-processing pipeline: each stage switchable, output certified, JSON-ready."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support import (
    BUNDLED_WORLDS,
    SEEDS,
    SLALOM_SEEDS,
    bundled_case,
    corner_world,
    dense_path_clearance,
    random_case,
    slalom_case,
)

import uavplan.postprocess.pipeline as pipeline_module
from uavplan.errors import InputError
from uavplan.geometry import path_free
from uavplan.kinematics import KinematicLimits
from uavplan.postprocess import PostprocessOptions, check_path, path_length, postprocess
from uavplan.postprocess.resample import ResampleResult

OPTIONS = {
    "default": PostprocessOptions(),
    "adaptive": PostprocessOptions(adaptive=True),
    "capped": PostprocessOptions(max_waypoints=8),
    "no-smooth": PostprocessOptions(smooth=False),
    "no-prune": PostprocessOptions(prune=False),
    "raw-only": PostprocessOptions(prune=False, smooth=False, spacing=0.5),
}


def _check_result(world, raw, result, options):
    for stage in (result.pruned_path, result.smoothed_path, result.waypoints):
        assert np.array_equal(stage[0], world.start) and np.array_equal(stage[-1], world.goal)
        assert path_free(world, stage)
    # (test_smooth holds the dense curve to the independent dense check; here, what is flown.)
    assert dense_path_clearance(world, result.waypoints) >= -1e-9
    assert np.array_equal(result.raw_path, raw)
    assert path_length(result.pruned_path) <= path_length(raw) + 1e-9
    if not options.prune:
        assert np.array_equal(result.pruned_path, raw)
    if not options.smooth:
        assert np.array_equal(result.smoothed_path, result.pruned_path)
    cap = options.max_waypoints
    if cap is not None and len(result.waypoints) > cap:
        # Only when even the pruned polyline's own vertices are too many.
        assert any("cannot be met" in note for note in result.notes)
        assert len(result.waypoints) <= len(result.pruned_path)
        assert len(result.pruned_path) > cap
    if not options.adaptive and options.max_waypoints is None:
        spacing = options.spacing or 0.1 * world.scale
        assert np.linalg.norm(np.diff(result.waypoints, axis=0), axis=1).max() <= spacing + 1e-9
    assert set(result.min_clearance) == {"raw", "pruned", "smoothed", "waypoints"}
    assert min(result.min_clearance.values()) >= -1e-9
    assert result.report == check_path(result.waypoints, options.limits)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", list(OPTIONS))
def test_random_worlds(seed, name):
    world, raw = random_case(seed)
    options = OPTIONS[name]
    _check_result(world, raw, postprocess(world, raw, options), options)


@pytest.mark.parametrize("seed", SLALOM_SEEDS)
@pytest.mark.parametrize("name", list(OPTIONS))
def test_slalom_worlds(seed, name):
    world, raw = slalom_case(seed)
    options = OPTIONS[name]
    _check_result(world, raw, postprocess(world, raw, options), options)


@pytest.mark.parametrize("path", BUNDLED_WORLDS, ids=lambda p: p.stem)
@pytest.mark.parametrize("name", list(OPTIONS))
def test_bundled_worlds(path, name):
    world, raw = bundled_case(path)
    options = OPTIONS[name]
    _check_result(world, raw, postprocess(world, raw, options), options)


def test_to_dict_is_strict_json():
    world, raw = bundled_case(BUNDLED_WORLDS[0])
    result = postprocess(world, raw, PostprocessOptions(limits=KinematicLimits(max_yaw_deg=5)))
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert data["waypoints"][0] == world.start.tolist()
    assert data["waypoints"][-1] == world.goal.tolist()
    assert len(data["waypoints"]) == len(result.waypoints)
    assert data["report"]["violations"] == [v.to_dict() for v in result.report.violations]
    assert set(data["min_clearance"]) == {"raw", "pruned", "smoothed", "waypoints"}


def test_empty_world_clearance_is_null_in_json():
    world = corner_world(start=(1, 1, 5), goal=(9, 2, 7))
    empty = type(world)(world.bounds_min, world.bounds_max, world.start, world.goal)
    result = postprocess(empty, np.array([empty.start, empty.goal]))
    legs = int(np.ceil(path_length(result.pruned_path) / (0.1 * empty.scale)))
    assert len(result.waypoints) == legs + 1
    assert json.loads(json.dumps(result.to_dict(), allow_nan=False))["min_clearance"]["raw"] is None


def test_fallback_is_noted_and_the_output_still_free():
    world = corner_world()
    raw = np.array([world.start, [3.5, 3.5, 5], [6.0, 4.0, 5.0], [6.8, 7.0, 5], world.goal])
    result = postprocess(world, raw)
    _check_result(world, raw, result, PostprocessOptions())
    assert any("polyline itself is flown" in note for note in result.notes)


@pytest.mark.parametrize(
    "raw, problem",
    [
        (np.zeros((1, 3)), "N×3"),
        (np.zeros((3, 2)), "N×3"),
        (np.array([[1, 3, 5], [np.nan, 0, 0], [7.5, 9, 5]]), "NaN"),
        (np.array([[1, 3.1, 5], [7.5, 9, 5]]), "first point"),
        (np.array([[1, 3, 5], [7.5, 9, 4]]), "last point"),
        (np.array([[1, 3, 5], [7.5, 9, 5]]), "collides"),
    ],
)
def test_bad_raw_paths_are_refused(raw, problem):
    with pytest.raises(InputError, match=problem):
        postprocess(corner_world(), raw)


def test_a_colliding_output_is_never_returned(monkeypatch):
    world = corner_world()
    raw = np.array([world.start, [6.0, 4.0, 5.0], world.goal])

    def broken_resample(world, curve, **_):
        return ResampleResult(np.array([world.start, world.goal]), 1.0, 0, 0, (), np.zeros(2))

    monkeypatch.setattr(pipeline_module, "resample_curve", broken_resample)
    with pytest.raises(RuntimeError, match="collide"):
        postprocess(world, raw)


TIGHT_CAP_CASES = [("slalom", s) for s in SLALOM_SEEDS] + [("random", 8), ("random", 23)]


@pytest.mark.parametrize("case", TIGHT_CAP_CASES)
def test_a_cap_the_pruned_path_meets_is_always_met(case):
    kind, seed = case
    world, raw = slalom_case(seed) if kind == "slalom" else random_case(seed)
    cap = len(postprocess(world, raw).pruned_path)
    options = PostprocessOptions(max_waypoints=cap)
    result = postprocess(world, raw, options)
    _check_result(world, raw, result, options)
    assert len(result.waypoints) <= cap


# ----------------------------------------------------------------------------------------------
# The limits: kept by the waypoints wherever the planner's path keeps them (issue 25)

LIMIT_OPTIONS = {
    "default": {},
    "adaptive": {"adaptive": True},
    "no-smooth": {"smooth": False},
}


def _own_limits(world, raw):
    """The tightest limits the pruned path keeps: its own largest turn, climb and descent."""
    pruned = postprocess(world, raw, PostprocessOptions(smooth=False)).pruned_path
    report = check_path(pruned, KinematicLimits(180.0, 90.0, 90.0))
    return pruned, KinematicLimits(report.max_yaw_deg, report.max_climb_deg, report.max_descent_deg)


@pytest.mark.parametrize("name", list(LIMIT_OPTIONS))
@pytest.mark.parametrize(
    "case", [("random", s) for s in SEEDS] + [("slalom", s) for s in SLALOM_SEEDS]
)
def test_waypoints_keep_the_limits_the_pruned_path_keeps(case, name):
    # The limits are the pruned path's own largest angles: every corner of it is at a limit,
    # where a fitted curve and the chords between its waypoints break them most easily.
    kind, seed = case
    world, raw = random_case(seed) if kind == "random" else slalom_case(seed)
    pruned, limits = _own_limits(world, raw)
    options = PostprocessOptions(limits=limits, **LIMIT_OPTIONS[name])
    result = postprocess(world, pruned, options)  # a planner path that keeps the limits
    _check_result(world, pruned, result, options)
    assert result.report.ok, result.report.violations
    assert result.raw_report.ok
    # Every repair says where: a corner named by its point.
    for note in result.notes:
        if "broke the" in note:
            assert "near corner" in note and "(" in note


def test_a_repair_is_noted_and_keeps_the_curve_elsewhere():
    # Slalom 0 at its own limits needs repairs (and today's smoother alone breaks them).
    world, raw = slalom_case(0)
    pruned, limits = _own_limits(world, raw)
    plain = postprocess(world, pruned, PostprocessOptions(limits=KinematicLimits(180, 90, 90)))
    assert not check_path(plain.waypoints, limits).ok
    result = postprocess(world, pruned, PostprocessOptions(limits=limits))
    assert result.report.ok
    repairs = [note for note in result.notes if "broke the" in note]
    assert repairs and all(note.startswith("smooth: the waypoints broke the") for note in repairs)
    # Local: the corners not named keep their curve (the waypoints are not the polyline's).
    assert len(repairs) < len(pruned) - 2


def test_the_planner_s_own_violations_are_left_and_reported():
    world = corner_world()
    raw = np.array([world.start, [6.5, 3.0, 5.0], world.goal])  # turns about 81 deg at (6.5, 3)
    options = PostprocessOptions(limits=KinematicLimits(max_yaw_deg=10), spacing=3.0)
    result = postprocess(world, raw, options)
    assert not result.raw_report.ok and not result.report.ok
    assert result.raw_report.violations[0].index == 1
    assert not any("broke the" in note for note in result.notes)  # nothing to repair there
    assert json.loads(json.dumps(result.to_dict()))["raw_report"]["ok"] is False

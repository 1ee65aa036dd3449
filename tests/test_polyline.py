"""Polyline pruning: the one-call path (short paths) and the per-point path (long paths) agree;
pulling a path taut never lengthens it and keeps it collision-free."""

from __future__ import annotations

import numpy as np
import pytest
from support import dense_path_clearance, random_world, roadmap_path

from uavplan import polyline
from uavplan.geometry import segments_free
from uavplan.world import world_from_data


def _random_free_path(world, rng, count):
    """A free (count, 3) polyline from the start (kept clear): a random walk of visible steps."""
    path = [world.start]
    while len(path) < count:
        step = path[-1] + rng.normal(0, 1.2, 3)
        if world.contains(step) and segments_free(world, path[-1][None], step[None])[0]:
            path.append(step)
    return np.array(path)


@pytest.mark.parametrize("seed", range(12))
def test_short_and_long_pruning_take_the_same_jumps(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    world = random_world(rng)
    for count in (5, 9, 12):
        path = _random_free_path(world, rng, count)
        all_pairs = polyline.prune_path(world, path)
        monkeypatch.setattr(polyline, "_ALL_PAIRS_LIMIT", 0)  # force one call per kept point
        per_point = polyline.prune_path(world, path)
        monkeypatch.undo()
        assert np.array_equal(all_pairs, per_point)
        assert polyline.path_length(all_pairs) <= polyline.path_length(path) + 1e-9


@pytest.mark.parametrize("seed", range(10))
def test_long_paths_tested_in_chunks_from_the_far_end_take_the_same_jumps(seed, monkeypatch):
    rng = np.random.default_rng(100 + seed)
    world = random_world(rng)
    for count in (20, 40, 70):
        path = _random_free_path(world, rng, count)
        chunked = polyline.prune_path(world, path)  # the shipped chunk
        monkeypatch.setattr(polyline, "_SIGHT_CHUNK", 7)  # many chunks, not dividing the count
        small = polyline.prune_path(world, path)
        monkeypatch.setattr(polyline, "_SIGHT_CHUNK", count)  # every later point in one call
        whole = polyline.prune_path(world, path)
        monkeypatch.undo()
        assert np.array_equal(chunked, whole)
        assert np.array_equal(small, whole)


def test_a_long_path_through_a_window_is_pruned_as_with_every_point_at_once(monkeypatch):
    """From the path's first points the far end is behind the wall: the farthest point they
    see lies chunks before it, where the chunked test must still find it."""
    wall = [([4.8, 0, 0], [5.2, 7, 10]), ([4.8, 9, 0], [5.2, 10, 10]),
            ([4.8, 7, 0], [5.2, 9, 1]), ([4.8, 7, 3], [5.2, 9, 10])]  # fmt: skip
    world = world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [1, 1, 1],
            "goal": [9, 9, 9],
            "obstacles": [{"box": {"min": low, "max": high}} for low, high in wall],
        }
    )
    corners = np.array([[1.0, 1, 1], [2, 5, 6], [4, 8, 2], [6, 8, 2], [9, 2, 8], [9, 9, 9]])
    # Spaced so that the path spans four chunks, whatever the chunk.
    path = polyline.sample_polyline(
        corners, polyline.path_length(corners) / (4 * polyline._SIGHT_CHUNK)
    )
    assert len(path) > 3 * polyline._SIGHT_CHUNK
    chunked = polyline.prune_path(world, path)
    monkeypatch.setattr(polyline, "_SIGHT_CHUNK", len(path))
    assert np.array_equal(chunked, polyline.prune_path(world, path))
    assert dense_path_clearance(world, chunked) >= -1e-9


@pytest.mark.parametrize("seed", range(12))
def test_a_path_pulled_taut_is_shorter_free_and_keeps_its_ends(seed):
    # By the independent dense check, on tortuous roadmap paths that hug obstacles.
    rng = np.random.default_rng(100 + seed)
    world = random_world(rng)
    path = roadmap_path(world, rng)
    taut = polyline.shorten_path(world, path, sweeps=8)
    assert taut.shape == path.shape
    assert np.array_equal(taut[0], path[0]) and np.array_equal(taut[-1], path[-1])
    assert dense_path_clearance(world, taut) >= -1e-9
    assert polyline.path_length(taut) < polyline.path_length(path) - 1e-6
    # More sweeps never undo fewer: each sweep only shortens.
    assert polyline.path_length(polyline.shorten_path(world, path, sweeps=16)) <= (
        polyline.path_length(taut) + 1e-9
    )

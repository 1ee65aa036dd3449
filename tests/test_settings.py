"""Run choices: layers merge field by field, later ones winning; params merge name by name."""

from __future__ import annotations

import dataclasses

import pytest

from uavplan.settings import DEFAULTS, MISSION_FILE, RunChoices, merge


def test_every_field_has_a_default_or_means_automatic():
    # The automatic ones: search's default budget, a spacing scaled to the world, no cap.
    automatic = {"iterations", "time_s", "spacing", "max_waypoints"}
    for item in dataclasses.fields(RunChoices):
        assert (getattr(DEFAULTS, item.name) is None) == (item.name in automatic), item.name


def test_later_layers_win_and_none_is_not_a_choice():
    merged = merge(
        DEFAULTS,
        RunChoices(planner="rrt-star", seed=4, smooth=False),
        RunChoices(seed=9, smooth=None, spacing=0.5),
    )
    assert (merged.planner, merged.seed, merged.smooth, merged.spacing) == (
        "rrt-star",
        9,
        False,
        0.5,
    )
    assert merged.prune is DEFAULTS.prune and merged.iterations is None


def test_a_mission_file_is_strict_unless_it_says_so():
    assert merge(DEFAULTS).strict is False
    assert merge(DEFAULTS, MISSION_FILE).strict is True
    assert merge(DEFAULTS, MISSION_FILE, RunChoices(strict=False)).strict is False


def test_params_merge_name_by_name_and_cannot_be_changed():
    merged = merge(
        DEFAULTS,
        RunChoices(params={"step": 1.0, "p1": 0.5}),
        RunChoices(params={"step": 2.0}),
    )
    assert dict(merged.params) == {"step": 2.0, "p1": 0.5}
    with pytest.raises(TypeError):
        merged.params["step"] = 3.0  # type: ignore[index]

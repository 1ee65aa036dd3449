"""Figures: every view writes a real image; bad views, extensions and results are InputErrors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from support import make_app
from typer.testing import CliRunner

from uavplan.bench.tables import Stat, summarize
from uavplan.commands import plot as plot_command
from uavplan.errors import EXIT_BAD_INPUT, InputError
from uavplan.planning.planner import plan
from uavplan.planning.presets import PlannerParameters, get_preset
from uavplan.planning.problem import Budget
from uavplan.plot import PlotData, bench_bar_chart, plot_result, sampling_domains
from uavplan.run import result_to_dict
from uavplan.world import load_world

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def world(world_b):
    return load_world(world_b)


def planned(world, world_file, planner, iterations=80, seed=2, first_solution=False):
    result, setup_s = plan(
        world,
        get_preset(planner),
        PlannerParameters(),
        Budget(iterations, 30.0, first_solution),
        seed,
    )
    data = result_to_dict(world, world_file, planner, seed, result, setup_s)
    data["trees"] = [{"name": name, "edges": edges.tolist()} for name, edges in result.trees]
    return data


@pytest.fixture(scope="module")
def baifr_result(world, world_b):
    data = planned(world, world_b, "baifr")
    assert data["success"] and data["middle_point"] is not None
    path = np.asarray(data["path"])
    data["pruned_path"] = path[[0, len(path) // 2, -1]].tolist()
    data["smoothed_path"] = path.tolist()
    data["waypoints"] = path[::2].tolist()
    return data


def assert_png(path):
    content = path.read_bytes()
    assert content.startswith(PNG_SIGNATURE) and len(content) > 10_000


@pytest.mark.parametrize("view", ["3d", "top", "front", "all"])
def test_every_view_writes_a_png(world, baifr_result, tmp_path, view):
    target = plot_result(world, baifr_result, tmp_path / f"{view}.png", view=view)
    assert target == tmp_path / f"{view}.png"
    assert_png(target)
    assert [p.name for p in tmp_path.iterdir()] == [f"{view}.png"]  # no temporary file left


def test_world_alone_and_other_formats(world, tmp_path):
    assert_png(plot_result(world, None, tmp_path / "world.png", view="top"))
    assert (tmp_path / "world.svg").exists() is False
    plot_result(world, None, tmp_path / "world.svg", view="front")
    assert (tmp_path / "world.svg").read_text(encoding="utf-8").lstrip().startswith("<?xml")
    plot_result(world, None, tmp_path / "world.pdf", view="top", trees=False, domains=False)
    assert (tmp_path / "world.pdf").read_bytes().startswith(b"%PDF")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"view": "side"}, "--view"),
        ({"path": "figure.jpgx"}, "unknown extension"),
        ({"path": "figure"}, "unknown extension"),
        ({"path": "no/such/folder/figure.png"}, "no such folder"),
    ],
)
def test_bad_view_extension_or_folder_is_an_input_error(world, tmp_path, kwargs, message):
    path = tmp_path / kwargs.pop("path", "figure.png")
    with pytest.raises(InputError, match=message):
        plot_result(world, None, path, **kwargs)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("result", "message"),
    [
        ({"path": [[0, 0], [1, 1]]}, "path"),
        ({"path": [[0, 0, "x"]]}, "path"),
        ({"smoothed_path": [[0, 0, float("nan")]]}, "finite"),
        ({"trees": [{"name": "T_s", "edges": [[[0, 0, 0]]]}]}, "trees"),
        ({"trees": "T_s"}, "trees"),
        ({"middle_point": [1, 2]}, "middle_point"),
    ],
)
def test_a_malformed_result_is_an_input_error(result, message):
    with pytest.raises(InputError, match=message):
        PlotData.from_result(result)


def test_domains_follow_the_planner_and_split_the_path_at_the_middle(world, world_b, baifr_result):
    # The first path runs through the middle point (pruned at its vertices only: cut into
    # legs, it may cut the corner there): two pairs, two domains of each kind.
    data = PlotData.from_result(
        planned(world, world_b, "baifr-no-dense-prune", iterations=2000, first_solution=True)
    )
    assert np.min(np.linalg.norm(data.path - data.middle, axis=1)) <= 1e-9
    domains = sampling_domains(world, data)
    cylinders = [d for d in domains if d.kind == "cylinder"]
    ellipsoids = [d for d in domains if d.kind == "ellipsoid"]
    assert len(cylinders) == 2 and len(ellipsoids) == 2
    assert all(d.size == pytest.approx(0.2 * world.scale) for d in cylinders)
    np.testing.assert_allclose(cylinders[0].root_b, data.middle)
    # C_best of the two pairs add up to the path's length
    length = float(np.linalg.norm(np.diff(data.path, axis=0), axis=1).sum())
    assert sum(d.size for d in ellipsoids) == pytest.approx(length)
    for domain in ellipsoids:  # foci inside: every surface point's focal distances sum to C_best
        x, y, z = domain.surface()
        points = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
        sums = np.linalg.norm(points - domain.root_a, axis=1) + np.linalg.norm(
            points - domain.root_b, axis=1
        )
        np.testing.assert_allclose(sums, domain.size, rtol=1e-9)
    # Optimising releases the middle point; a path that bypasses it has one start-goal pair.
    optimised = PlotData.from_result(baifr_result)
    if np.min(np.linalg.norm(optimised.path - optimised.middle, axis=1)) > 1e-9:
        assert len([d for d in sampling_domains(world, optimised) if d.kind == "ellipsoid"]) == 1
    assert (
        sampling_domains(world, PlotData.from_result(planned(world, world_b, "bi-rrt-star"))) == []
    )
    informed = planned(world, world_b, "informed-rrt-star", iterations=1500, seed=1)
    assert informed["success"]
    kinds = [d.kind for d in sampling_domains(world, PlotData.from_result(informed))]
    assert kinds == ["ellipsoid"]


def test_bench_bar_chart(tiny_bench, tmp_path):
    assert_png(bench_bar_chart(summarize(tiny_bench.records), tmp_path / "bars.png"))
    with pytest.raises(InputError, match="--plot"):
        bench_bar_chart(summarize(tiny_bench.records), tmp_path / "bars.gif")


def invoke(*args):
    return CliRunner().invoke(make_app(plot_command), [str(a) for a in args])


@pytest.mark.parametrize("runs", [5, 10, 20])
def test_bench_plot_with_equal_runs_and_failed_runs(world_b, tmp_path, runs):
    # On B every baifr run is the same straight pair of halves (0 samples), so its lengths are
    # all equal, and their mean once rounded below their minimum (a matplotlib ValueError);
    # rrt-star with 3 samples fails every run and draws no bar.
    chart = tmp_path / "bars.png"
    result = invoke(
        "bench",
        world_b,
        "--planners",
        "baifr,rrt-star",
        "--iterations",
        "3",
        "--runs",
        str(runs),
        "--workers",
        "1",
        "--plot",
        chart,
    )
    assert result.exit_code == 0, result.output
    assert_png(chart)


def test_a_stat_of_equal_values_is_exact():
    for value in (14.577, 0.1, 1e-3 / 3, 123.456789):
        for count in (3, 5, 10, 20, 49):
            stat = Stat.of([value] * count)
            assert stat.minimum <= stat.average <= stat.maximum


def test_cli_plot_reads_the_result_json(world_b, baifr_result, tmp_path):
    result_file = tmp_path / "result.json"
    result_file.write_text(json.dumps(baifr_result), encoding="utf-8")
    out = tmp_path / "fig.png"
    result = invoke(
        "plot", world_b, "--result", result_file, "--output", out, "--view", "top", "--no-trees"
    )
    assert result.exit_code == 0, result.output
    assert_png(out)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--view", "iso"], "--view"),
        (["--output", "x.tiff"], "unknown extension"),
        (["--result", "missing.json"], "no such file"),
        (["--result", "bad.json"], "not valid JSON"),
        (["--result", "list.json"], "JSON object"),
        (["--result", "other.json"], "not a plan result"),
    ],
)
def test_cli_plot_bad_input_exits_2(world_b, tmp_path, args, message):
    (tmp_path / "bad.json").write_text("{nope", encoding="utf-8")
    (tmp_path / "list.json").write_text("[1, 2]", encoding="utf-8")
    (tmp_path / "other.json").write_text('{"ok": true, "command": "upload"}', encoding="utf-8")
    args = [tmp_path / a if a.endswith(".json") else a for a in args]
    if "--output" not in args:
        args += ["--output", tmp_path / "fig.png"]
    result = invoke("plot", world_b, *args)
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_cli_plot_says_when_the_result_is_of_another_world(world_b, tmp_path):
    # A's result drawn in C: said on stderr, by content (a copy of A under another name and
    # file is the same world, and draws without a word).
    root = Path(world_b).parent
    saved = tmp_path / "a.json"
    planned_a = CliRunner().invoke(
        make_app(), ["plan", str(root / "A.yaml"), "-n", "50", "--output", str(saved)]
    )
    assert planned_a.exit_code == 0, planned_a.output
    other = invoke("plot", root / "C.yaml", "--result", saved, "--output", tmp_path / "c.png")
    assert other.exit_code == 0 and "planned on another world (A)" in other.stderr
    renamed = tmp_path / "copy-of-a.yaml"
    renamed.write_text(
        (root / "A.yaml").read_text(encoding="utf-8").replace("name: A", "name: copy"),
        encoding="utf-8",
    )
    same = invoke("plot", renamed, "--result", saved, "--output", tmp_path / "a.png")
    assert same.exit_code == 0 and "another world" not in same.stderr


def test_plot_uses_the_recorded_partition_radius(world, baifr_result):
    data = PlotData.from_result({**baifr_result, "parameters": {"r1": 1.25}})
    cylinders = [d for d in sampling_domains(world, data) if d.kind == "cylinder"]
    assert cylinders and all(d.size == 1.25 for d in cylinders)
    default = PlotData.from_result(baifr_result)
    assert all(
        d.size == pytest.approx(0.2 * world.scale)
        for d in sampling_domains(world, default)
        if d.kind == "cylinder"
    )


def test_plot_takes_a_mission_run_as_its_result(world_b, tmp_path):
    # The run API's result draws as its JSON plan result does, and that JSON reads back.
    from uavplan.plot import read_result
    from uavplan.run import RunSettings, plan_mission
    from uavplan.settings import RunChoices

    world = load_world(world_b)
    run = plan_mission(world, RunSettings.resolve(overrides=RunChoices(first_solution=True)))
    figure = plot_result(world, run, tmp_path / "run.png", view="top")
    assert_png(figure)
    saved = tmp_path / "run.json"
    saved.write_text(json.dumps(run.to_dict()))
    assert read_result(saved)["path"] == run.to_dict()["path"]

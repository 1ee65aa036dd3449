"""A fast CLI start: `uavplan --help` and `uavplan planners` import nothing they do not need,
and `uavplan plan` does not import scikit-fuzzy (its table is package data)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from support import ROOT

HEAVY = ("numpy", "scipy", "skfuzzy", "networkx", "matplotlib", "pymavlink", "yaml", "pymap3d")
# The JIT of the compiled engine (issue 24): ~0.6 s to import, so only runs that choose it.
JIT = ("numba", "llvmlite")
# Typer 0.29 checks option values with pydantic (~0.1-0.15 s of imports; pyproject keeps typer
# below 0.29), and rich renders help and errors when asked to (uavplan.cli does not ask).
NOT_FOR_ANY = ("pydantic", "pydantic_core", "rich")
NOT_FOR_HELP = (*NOT_FOR_ANY, "tempfile")
# Modules of uavplan itself that --help and planners do not need (the link, the mission layer).
NOT_FOR_HELP_INSIDE = ("uavplan.mavlink.link", "uavplan.mission.items", "uavplan.mission.files")


def imported_by(args: list[str], *, full: bool = False) -> set[str]:
    """Top-level packages (every module with ``full``) in sys.modules after `uavplan ARGS` ran
    in a fresh interpreter."""
    code = (
        "import json, sys\n"
        "from uavplan.cli import main\n"
        f"sys.argv = ['uavplan', *{args!r}]\n"
        "try:\n"
        "    main()\n"
        "except SystemExit:\n"
        "    pass\n"
        "finally:\n"
        f"    names = sys.modules if {full!r} else {{m.split('.')[0] for m in sys.modules}}\n"
        "    sys.stderr.write(json.dumps(sorted(names)))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    return set(json.loads(done.stderr.strip().splitlines()[-1]))


@pytest.mark.parametrize(
    "args", [["--help"], ["planners"], ["plan", "--help"], ["bench", "--help"]]
)
def test_help_and_planners_import_no_heavy_library(args):
    modules = imported_by(args, full=True)
    assert {m.split(".")[0] for m in modules}.isdisjoint(HEAVY + JIT + NOT_FOR_HELP)
    assert modules.isdisjoint(NOT_FOR_HELP_INSIDE)


@pytest.mark.parametrize(
    "args",
    [["world", "generate", "paper", "--seed", "x"], ["plan", "envs/A.yaml", "--iterations", "x"]],
)
def test_a_bad_option_value_imports_no_pydantic_nor_rich(args):
    # Typer still rejects the value (test_cli.py), with neither.
    assert imported_by(args).isdisjoint(NOT_FOR_ANY)


def test_plan_does_not_import_scikit_fuzzy():
    modules = imported_by(["plan", "envs/A.yaml", "--iterations", "50", "--seed", "1"])
    assert "numpy" in modules and "scipy" in modules  # it did plan and smooth
    assert modules.isdisjoint({"skfuzzy", "networkx", "matplotlib", "pymavlink", *NOT_FOR_ANY})
    assert "shapely" not in modules  # only worlds with prisms validate footprints with it
    # A short run on a small world: "auto" keeps numpy (the JIT's import would cost more).
    assert modules.isdisjoint(JIT)


def test_plan_with_the_numpy_engine_never_imports_the_jit():
    # A world with terrain, where "auto" would choose the compiled engine.
    args = ["plan", "envs/jacksboro/jacksboro.yaml", "--first-solution", "--engine", "numpy"]
    assert imported_by(args).isdisjoint(JIT)

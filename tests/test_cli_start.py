"""A fast CLI start: `uavplan --help` and `uavplan planners` import nothing they do not need,
and `uavplan plan` does not import scikit-fuzzy (its table is package data)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from support import ROOT

HEAVY = ("numpy", "scipy", "skfuzzy", "networkx", "matplotlib", "pymavlink", "yaml", "pymap3d")


def imported_by(args: list[str]) -> set[str]:
    """Top-level packages in sys.modules after `uavplan ARGS` ran in a fresh interpreter."""
    code = (
        "import json, sys\n"
        "from uavplan.cli import main\n"
        f"sys.argv = ['uavplan', *{args!r}]\n"
        "try:\n"
        "    main()\n"
        "except SystemExit:\n"
        "    pass\n"
        "finally:\n"
        "    sys.stderr.write(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    return set(json.loads(done.stderr.strip().splitlines()[-1]))


@pytest.mark.parametrize(
    "args", [["--help"], ["planners"], ["plan", "--help"], ["bench", "--help"]]
)
def test_help_and_planners_import_no_heavy_library(args):
    assert imported_by(args).isdisjoint(HEAVY)


def test_plan_does_not_import_scikit_fuzzy():
    modules = imported_by(["plan", "envs/A.yaml", "--iterations", "50"])
    assert "numpy" in modules and "scipy" in modules  # it did plan and smooth
    assert modules.isdisjoint({"skfuzzy", "networkx", "matplotlib", "pymavlink"})

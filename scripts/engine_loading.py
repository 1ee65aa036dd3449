"""How long the compiled engine takes to load (issue 24): ``import numba``, the first compile
of every kernel into an empty cache, a later process loading them from the cache, and the
first calls in a process.

    python scripts/engine_loading.py [--repeats 3]

Each figure is the best of ``--repeats`` fresh processes. The cold runs get an empty
``NUMBA_CACHE_DIR`` each; the warm runs reuse the last cold run's. Prints seconds, and the
per-kernel times of the last cold run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

IMPORT_NUMBA = """
import json, time
started = time.perf_counter()
import numba
print(json.dumps({"import_numba_s": time.perf_counter() - started}))
"""

LOAD = """
import json, time
started = time.perf_counter()
from uavplan import compiled
imported = time.perf_counter()
events = []
compiled.load(progress=events.append)
loaded = time.perf_counter()
import numpy as np
from uavplan.compiled import kinematics, trees
from uavplan.kinematics import KinematicLimits
points = np.random.default_rng(0).normal(size=(3, 10, 3))
limits = KinematicLimits(60.0)
calls = {}
for name, call in (
    ("turn_within", lambda: kinematics.turn_within(*points, limits)),
    ("nearest", lambda: trees.nearest(points[0], 10, points[1, 0])),
):
    times = []
    for _ in range(2):
        begun = time.perf_counter()
        call()
        times.append(time.perf_counter() - begun)
    calls[name] = times
kernels, before = [], 0.0
for event in events[1:]:
    kernels.append((event.name, event.elapsed_s - before))
    before = event.elapsed_s
print(json.dumps({
    "import_s": imported - started, "load_s": loaded - imported,
    "compiled": events[0].compiling, "total": events[0].total,
    "estimate_s": events[0].estimate_s, "kernels": kernels, "calls": calls,
}))
"""


def run(script: str, cache: str) -> dict:
    environ = dict(os.environ, NUMBA_CACHE_DIR=cache)
    done = subprocess.run(
        [sys.executable, "-c", script], env=environ, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    repeats = parser.parse_args().repeats
    with tempfile.TemporaryDirectory() as scratch:
        numba_s = min(run(IMPORT_NUMBA, scratch)["import_numba_s"] for _ in range(repeats))
        colds = []
        for index in range(repeats):
            cache = os.path.join(scratch, f"cold{index}")
            colds.append(run(LOAD, cache))
        warms = [run(LOAD, cache) for _ in range(repeats)]
    cold = min(colds, key=lambda answer: answer["load_s"])
    warm = min(warms, key=lambda answer: answer["load_s"])
    print(f"import numba                      {numba_s:6.3f} s")
    print(f"import uavplan.compiled           {warm['import_s']:6.3f} s (numba included)")
    print(
        f"load(), cold: {cold['compiled']} of {cold['total']} kernels compiled "
        f"{cold['load_s']:6.3f} s (notice's estimate {cold['estimate_s']:.1f} s)"
    )
    print(f"load(), warm: {warm['compiled']} compiled              {warm['load_s']:6.3f} s")
    for name, (first, second) in warm["calls"].items():
        print(f"first call of {name:<12} (warm)    {first * 1e3:7.3f} ms, then {second * 1e6:.1f} µs")
    print("the last cold run, per kernel:")
    for name, seconds in colds[-1]["kernels"]:
        print(f"  {name:<32} {seconds:6.3f} s")


if __name__ == "__main__":
    main()

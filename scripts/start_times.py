"""Wall time of CLI start-up: the median of 5 process runs of each command after one warm-up,
the commands interleaved run by run so a change in the machine's load falls on all alike.

    python scripts/start_times.py            # from the repository root, in the venv

Prints the load average, then one line per command: the median wall time and the five runs,
and the median CPU time (user + system) of the process, in seconds. On a loaded machine the
CPU time is the steadier figure: waiting for a core counts in the wall time only.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import time

COMMANDS = {
    "python -c 'import numpy, scipy.interpolate'": [
        sys.executable, "-c", "import numpy, scipy.interpolate"
    ],
    "uavplan --help": [sys.executable, "-m", "uavplan", "--help"],
    "uavplan planners": [sys.executable, "-m", "uavplan", "planners"],
    "uavplan plan envs/A.yaml": [sys.executable, "-m", "uavplan", "plan", "envs/A.yaml"],
    "uavplan plan envs/A.yaml --first-solution": [
        sys.executable, "-m", "uavplan", "plan", "envs/A.yaml", "--first-solution"
    ],
}  # fmt: skip
RUNS = 5
# The warm-up writes .pyc files, as any installed run does: a session that forbids them
# (PYTHONDONTWRITEBYTECODE) would compile uavplan's own modules (an editable install) on every
# run, ~0.07 s that no user pays.
CHILD_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def measure(command: list[str]) -> tuple[float, float]:
    """Wall time and CPU time (user + system) of one run of ``command``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run(
        command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=CHILD_ENV
    )
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    for command in COMMANDS.values():  # warm-up: the file cache, .pyc files
        measure(command)
    walls: dict[str, list[float]] = {name: [] for name in COMMANDS}
    cpus: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(RUNS):
        for name, command in COMMANDS.items():
            wall, cpu = measure(command)
            walls[name].append(wall)
            cpus[name].append(cpu)
    print("load average (1, 5, 15 min): " + ", ".join(f"{v:.2f}" for v in os.getloadavg()))
    if "PYTHONDONTWRITEBYTECODE" in os.environ:
        print("(PYTHONDONTWRITEBYTECODE is set here; the runs measured write .pyc files)")
    width = max(len(name) for name in COMMANDS)
    for name, runs in walls.items():
        shown = " ".join(f"{t:.3f}" for t in runs)
        print(
            f"{name:<{width}}  median {statistics.median(runs):.3f} s  ({shown})  "
            f"CPU {statistics.median(cpus[name]):.3f} s"
        )


if __name__ == "__main__":
    main()

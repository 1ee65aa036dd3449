"""Wall time of CLI start-up: the median of 5 process runs of each command after one warm-up,
the commands interleaved run by run so a change in the machine's load falls on all alike.

    python scripts/start_times.py            # from the repository root, in the venv

Prints one line per command: median and the five runs, in seconds.
"""

from __future__ import annotations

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
}  # fmt: skip
RUNS = 5


def wall(command: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - started


def main() -> None:
    for command in COMMANDS.values():  # warm-up: the file cache, .pyc files
        wall(command)
    times: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(RUNS):
        for name, command in COMMANDS.items():
            times[name].append(wall(command))
    width = max(len(name) for name in COMMANDS)
    for name, runs in times.items():
        shown = " ".join(f"{t:.3f}" for t in runs)
        print(f"{name:<{width}}  median {statistics.median(runs):.3f} s  ({shown})")


if __name__ == "__main__":
    main()

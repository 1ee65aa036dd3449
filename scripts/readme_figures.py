"""Draw the README's two pictures from fixed seeds: a planned mission and a bench chart.

    python scripts/readme_figures.py            # writes docs/img/mission.png, docs/img/bench.png

Both come from uavplan's own commands, so they show what a user gets: `uavplan plan` and
`uavplan plot` on the bundled world C (seed 1, 400 samples), and `uavplan bench --plot` on the
bundled world B (the paper's Table 3 budgets, 10 runs a planner, seeds 0-9). The lengths and
sample counts are the same on every machine; the bench chart's time panel is this machine's.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def uavplan(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "uavplan", *args], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="folder to write")
    out = parser.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as folder:
        result = str(Path(folder) / "C.json")
        uavplan("plan", "envs/C.yaml", "--seed", "1", "--iterations", "400", "--output", result)
        uavplan("plot", "envs/C.yaml", "--result", result, "--output", str(out / "mission.png"))
    uavplan("bench", "envs/B.yaml", "--planners", "baifr,bi-rrt-star,bi-informed-rrt-star",
            "--iterations", "100,200,300,400", "--runs", "10", "--seed", "0", "--workers", "1",
            "--plot", str(out / "bench.png"))
    print(f"wrote {out / 'mission.png'} and {out / 'bench.png'}")


if __name__ == "__main__":
    main()

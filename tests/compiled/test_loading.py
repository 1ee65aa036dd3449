"""Loading the compiled engine: where the cache goes (next to the modules, the user's cache
directory of a read-only install, or nowhere), whether a kernel is cached, the progress
reports, and ``EngineUnavailable`` when numba cannot be imported. The installs are copies of
the package in temporary directories, run in subprocesses."""

from __future__ import annotations

import io
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

from uavplan import compiled  # noqa: E402
from uavplan.engines import EngineUnavailable  # noqa: E402

PACKAGE = Path(compiled.__file__).parents[2]  # the directory holding uavplan/

# Compiles one kernel (or loads it from the cache) and says where it went.
PROBE = """
import json, sys
import numpy as np
import uavplan, uavplan.compiled as compiled
from uavplan.compiled import kinematics
from uavplan.kinematics import KinematicLimits, turn_angles
kernel = kinematics.turn_codes
cached = compiled._cached(kernel, kernel.uavplan_signature)
rng = np.random.default_rng(5)
points = [rng.normal(size=(30, 3)) for _ in range(3)]
limits = KinematicLimits(60.0)
same = bool((kinematics.turn_within(*points, limits) == (turn_angles(*points) <= 60.0 + 1e-9)).all())
stats = kernel.stats
print(json.dumps({"package": uavplan.__file__, "cache": str(compiled.CACHE), "cached": cached,
                  "same": same, "hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values())}))
"""


def unprivileged(command: list[str]) -> list[str]:
    """``command`` run by a user whom permission bits bind: as is, or, for root (whom they
    do not), in a user namespace as uid 1000."""
    if os.geteuid() != 0:
        return command
    wrapped = ["unshare", "--user", "--map-user=1000", "--map-group=1000", *command]
    if shutil.which("unshare") is None or subprocess.run(wrapped[:-len(command)] + ["true"]).returncode:
        pytest.skip("running as root, and no user namespace to drop the privilege in")
    return wrapped


def read_only(path: Path) -> None:
    for root, dirs, files in os.walk(path):
        for name in [*dirs, *files]:
            entry = Path(root) / name
            entry.chmod(entry.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    path.chmod(path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))


def writable(path: Path) -> None:
    for root, dirs, _ in os.walk(path):
        for name in dirs:
            (Path(root) / name).chmod(0o755)
    path.chmod(0o755)


@pytest.fixture
def install(tmp_path):
    """A copy of the package in a read-only ``site`` directory (made writable again after)."""
    site = tmp_path / "site"
    shutil.copytree(PACKAGE / "uavplan", site / "uavplan", ignore=shutil.ignore_patterns("__pycache__"))
    read_only(site)
    yield site
    writable(site)


def run(site: Path, home: Path, script: str, **extra: str) -> subprocess.CompletedProcess:
    environ = {
        key: value
        for key, value in os.environ.items()
        if key not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME", "PYTHONPATH", "UAVPLAN_ENGINE")
    }
    environ.update(HOME=str(home), PYTHONPATH=str(site), **extra)
    command = unprivileged([sys.executable, "-c", script])
    return subprocess.run(
        command, env=environ, cwd=home, capture_output=True, text=True, timeout=300
    )


def probe(site: Path, home: Path) -> dict:
    done = run(site, home, PROBE)
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout.strip().splitlines()[-1])
    assert answer["package"] == str(site / "uavplan" / "__init__.py")
    assert answer["same"]
    return answer


def files_under(path: Path, pattern: str) -> list[Path]:
    return sorted(path.rglob(pattern))


def test_a_read_only_install_caches_in_the_users_cache_directory(install, tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    first = probe(install, home)
    user = home / ".cache" / "uavplan" / "numba"
    assert first["cache"] == str(user)
    assert not first["cached"] and first["misses"] == 1 and first["hits"] == 0
    assert files_under(user, "kinematics.turn_codes-*.nbi")
    assert not files_under(install, "*.nb[ic]")
    # The next process loads the kernel from there.
    second = probe(install, home)
    assert second["cached"] and second["hits"] == 1 and second["misses"] == 0


def test_with_no_writable_cache_the_kernels_run_uncached(install, tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    read_only(home)
    try:
        answer = probe(install, home)
    finally:
        writable(home)
    assert answer["cache"] == "None"
    assert not answer["cached"] and answer["hits"] == 0
    assert not files_under(home, "*") and not files_under(install, "*.nb[ic]")


def test_a_writable_install_caches_next_to_its_modules(tmp_path):
    site = tmp_path / "site"
    shutil.copytree(PACKAGE / "uavplan", site / "uavplan", ignore=shutil.ignore_patterns("__pycache__"))
    home = tmp_path / "home"
    home.mkdir()
    answer = probe(site, home)
    assert answer["cache"] == "in-tree"
    assert files_under(site / "uavplan" / "compiled" / "__pycache__", "kinematics.turn_codes-*.nbi")
    assert not files_under(home, "*.nb[ic]")


def test_the_cache_location_in_order_of_preference(tmp_path):
    package = tmp_path / "site" / "uavplan" / "compiled"
    package.mkdir(parents=True)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    unwritable = blocker / "compiled"  # under a file: no directory can be made there
    home, xdg = tmp_path / "home", tmp_path / "xdg"
    place = compiled.cache_location
    assert place(package, {"HOME": str(home)}) == "in-tree"
    assert place(package, {"HOME": str(home), "NUMBA_CACHE_DIR": str(xdg)}) == "numba"
    assert place(unwritable, {"HOME": str(home)}) == home / ".cache" / "uavplan" / "numba"
    assert place(package, {"HOME": str(home), "NUMBA_CACHE_DIR": str(unwritable)}) == "in-tree"
    assert place(unwritable, {"HOME": str(home), "XDG_CACHE_HOME": str(xdg)}) == (
        xdg / "uavplan" / "numba"
    )
    # a relative XDG_CACHE_HOME is invalid (the XDG specification): ignored
    assert place(unwritable, {"HOME": str(home), "XDG_CACHE_HOME": "cache"}) == (
        home / ".cache" / "uavplan" / "numba"
    )
    assert place(unwritable, {}) is None
    assert place(unwritable, {"HOME": str(blocker)}) is None


BLOCK_NUMBA = """
import sys

class BlockNumba:
    def find_spec(self, name, path=None, target=None):
        if name == "numba" or name.startswith("numba."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)

sys.meta_path.insert(0, BlockNumba())
"""

WITHOUT_NUMBA = """
from uavplan import compiled
from uavplan.engines import EngineUnavailable, load_compiled
for attempt in (load_compiled, compiled.load, lambda: __import__("uavplan.compiled.kinematics")):
    try:
        attempt()
    except EngineUnavailable as error:
        print(error)
    else:
        print("loaded")
"""


def test_without_numba_loading_raises_engine_unavailable_with_one_line(tmp_path):
    blocker = tmp_path / "blocker"
    blocker.mkdir()
    (blocker / "sitecustomize.py").write_text(BLOCK_NUMBA)
    environ = {key: value for key, value in os.environ.items() if key != "UAVPLAN_ENGINE"}
    environ["PYTHONPATH"] = os.pathsep.join([str(blocker), str(PACKAGE)])
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_NUMBA],
        env=environ,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) == 3
    for line in lines:
        assert line.startswith("the compiled engine needs numba") and "No module named 'numba'" in line


def test_load_reports_every_declared_kernel_in_order():
    events = []
    compiled.load(progress=events.append)
    assert [event.done for event in events] == list(range(len(events)))
    total = events[0].total
    assert total == len(events) - 1 >= 2
    assert all(event.total == total and event.compiling == events[0].compiling for event in events)
    assert events[0].name == "" and {"kinematics.turn_codes", "kinematics.pitch_codes"} <= {
        event.name for event in events
    }
    assert all(a.elapsed_s <= b.elapsed_s for a, b in zip(events, events[1:]))
    # Everything is compiled or loaded now: a second load has nothing to compile.
    again = []
    compiled.load(progress=again.append)
    assert again[0].compiling in (0, events[0].compiling)


def test_the_console_display_says_the_notice_once_and_counts_after_a_second():
    stream = io.StringIO()
    display = compiled.ConsoleProgress(stream)
    for done, elapsed in ((0, 0.0), (1, 0.5), (2, 1.5), (3, 2.5)):
        display(compiled.Loading(done, 3, 3, 4.5, elapsed, f"k{done}"))
    assert stream.getvalue() == (
        "compiling the engine's kernels once (about 4 s); later runs load them from the cache\n"
        "\r  kernel 2 of 3\r  kernel 3 of 3\n"
    )
    quiet = io.StringIO()
    display = compiled.ConsoleProgress(quiet)
    for done in range(4):
        display(compiled.Loading(done, 3, 0, 0.0, 5.0 * done))
    assert quiet.getvalue() == ""


def test_kernel_rows_are_float64_c_contiguous_writable_arrays():
    rows = np.zeros((4, 3))
    assert compiled.as_rows(rows) is rows
    frozen = rows.copy()
    frozen.setflags(write=False)
    for other in (frozen, rows.T, rows[:, :2], rows.astype(np.float32), [[1, 2, 3]], np.zeros(3)):
        converted = compiled.as_rows(other)
        assert converted.dtype == np.float64 and converted.ndim == 2
        assert converted.flags.c_contiguous and converted.flags.writeable
        np.testing.assert_array_equal(converted, np.atleast_2d(np.asarray(other, float)))


def test_a_kernel_that_fails_to_compile_raises_engine_unavailable(monkeypatch):
    @compiled.jit(compiled.ROWS)
    def broken(rows):
        return rows.no_such_attribute

    module = type(sys)("uavplan.compiled.trees")
    module.broken = broken
    broken.py_func.__module__ = module.__name__
    monkeypatch.setitem(sys.modules, module.__name__, module)
    # That module alone: the other kernels use the real one's (a cold cache compiles them).
    monkeypatch.setattr(compiled, "KERNEL_MODULES", ("trees",))
    with pytest.raises(EngineUnavailable, match=r"^the compiled engine failed to compile trees\.broken: "):
        compiled.load()


# Loads the kinematics and trees kernels only (a cold compile of a few seconds), with argv[1]
# as the second process's program when given (or no Python to start it: "no python", a path),
# and says how it went.
SPLIT_LOAD = """
import json, sys
import uavplan.compiled as compiled
compiled.KERNEL_MODULES = ("kinematics", "trees")
if len(sys.argv) > 1 and sys.argv[1] == "no python":  # the child cannot start
    sys.executable = sys.argv[2]
elif len(sys.argv) > 1:
    compiled._CHILD = sys.argv[1]
tasks = compiled._tasks(())
split = compiled._Split.of(tasks)
events = []
compiled.load(progress=events.append)
kernels = [task.kernel for task in tasks]
print(json.dumps({
    "child": [task.name for task in split.child],
    "events": [[e.done, e.total, e.compiling, e.name] for e in events],
    "cached": [compiled._cached(k, k.uavplan_signature) for k in kernels],
    "ready": [k.signatures == [k.uavplan_signature] for k in kernels],
    "hits": {task.name: sum(task.kernel.stats.cache_hits.values()) for task in tasks},
}))
"""


def split_load(tmp_path, *child: str) -> dict:
    environ = {key: value for key, value in os.environ.items() if key != "UAVPLAN_ENGINE"}
    environ.update(NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(PACKAGE))
    done = subprocess.run(
        [sys.executable, "-c", SPLIT_LOAD, *child],
        env=environ,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout.strip().splitlines()[-1])
    total = len(answer["cached"])
    # One report per kernel made ready, in either process, counted to the end.
    assert [event[0] for event in answer["events"]] == list(range(total + 1))
    assert all(event[1:3] == [total, total] for event in answer["events"])
    assert sorted(event[3] for event in answer["events"][1:]) == sorted(answer["hits"])
    assert all(answer["cached"]) and all(answer["ready"])
    return answer


def test_a_cold_load_compiles_half_in_a_second_process_into_the_same_cache(tmp_path):
    answer = split_load(tmp_path)
    assert 0 < len(answer["child"]) < len(answer["hits"])
    # The child's kernels were loaded here from the cache it filled; the others compiled.
    assert all(answer["hits"][name] == 1 for name in answer["child"])
    assert sum(answer["hits"].values()) == len(answer["child"])


@pytest.mark.parametrize(
    "child",
    [
        ["import sys; sys.exit(1)"],
        ["import os, signal; os.kill(os.getpid(), signal.SIGKILL)"],
        ["no python", "/no/such/python"],
    ],
)
def test_when_the_second_process_dies_this_one_compiles_its_share(tmp_path, child):
    answer = split_load(tmp_path, *child)
    assert answer["child"] and not any(answer["hits"].values())


def test_the_split_balances_the_cold_work_on_two_processes(monkeypatch):
    monkeypatch.setattr(compiled, "CACHE", "numba")
    costs = {"a": 8.0, "b.1": 3.0, "b.2": 2.0, "c": 4.0, "d": 3.0, "e": 1.0}
    monkeypatch.setattr(compiled, "_COMPILE_COST_S", costs)
    tasks = [compiled._Task(name, True) for name in costs] + [compiled._Task("warm", False)]
    split = compiled._Split.of(tasks, cpus=2)
    shares = [sum(costs.get(task.name, 0.0) for task in share) for share in (split.parent, split.child)]
    assert sorted(shares) == [10.0, 11.0] and split.estimate_s == 11.0 and split.compiling == 6
    assert {task.name for task in split.parent + split.child} == {*costs, "warm"}
    assert {"b.1", "b.2"} <= {task.name for task in split.parent} or {"b.1", "b.2"} <= {
        task.name for task in split.child
    }  # one module's tasks in one process
    assert "warm" in {task.name for task in split.parent}  # nothing to compile: loaded here
    for few in (tasks, tasks[-2:]):  # one CPU, or too little to compile for a second process
        alone = compiled._Split.of(few, cpus=1 if few is tasks else 2)
        assert not alone.child and alone.parent == tuple(few)
    monkeypatch.setattr(compiled, "CACHE", None)  # no cache to share: all compiled here
    uncached = compiled._Split.of(tasks, cpus=2)
    assert not uncached.child and uncached.estimate_s == sum(costs.values())

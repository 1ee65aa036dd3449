"""The compiled engine: numba kernels of the numpy engine's formulas, bit for bit.

Imported only when the compiled engine is chosen (``uavplan.engines``): importing numba costs
a good part of a second. Every kernel is compiled with ``jit`` below: no ``fastmath`` and no
``parallel`` (both reorder floating-point operations), numpy's error model (inf and nan, not
ZeroDivisionError), and cached on disk so that only the first run compiles.

Where the cache goes (``cache_location``, decided once when this package is imported):
``$NUMBA_CACHE_DIR`` if the user set a writable one (numba's own rule); else next to the kernel
modules (``__pycache__``) when that directory is writable; else
``$XDG_CACHE_HOME/uavplan/numba`` (or ``~/.cache/uavplan/numba``); else nowhere, and the
kernels compile in every process. numba picks a function's cache directory when it is
decorated, so ``jit`` sets ``numba.config.CACHE_DIR`` around each decoration only and restores
it.

``load`` compiles (or loads from the cache) every kernel that declares its argument types
(``@jit(ROWS, ROWS, FLOAT)``) and runs the modules' warm-ups before the search starts,
reporting to the caller's ``progress`` callable; a kernel declared without types (``@jit``)
compiles at its first call. numba compiles one function at a time in a process, and caches
each function in files of its own: so a cold cache is filled by two processes, this one and a
child compiling about half of the work into the same cache (``_Split``, ``_Child``).
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import os
import queue
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Collection, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavplan.engines import EngineUnavailable

try:
    import numba
    from numba import types as _types
except ImportError as _error:  # numba missing (Python 3.10), or its numpy is not this one
    numba = None
    _NUMBA_MISSING = f"the compiled engine needs numba, which does not import here ({_error})"
else:
    _NUMBA_MISSING = ""

try:
    import fcntl as _fcntl  # the child's and the parent's cache saves take turns with it
except ImportError:  # Windows: no second process
    _fcntl = None

# Kernel modules warmed up by ``load`` only for the worlds that need them.
OPTIONAL_WARM_UPS = ("prisms", "terrain")

# The kernel modules, in the order ``load`` compiles them (those not written yet are skipped).
KERNEL_MODULES = (
    "geometry", "prisms", "terrain", "kinematics", "trees", "growth", "sampling", "steering"
)

# numba's options for every kernel (see the module docstring).
_OPTIONS = {"error_model": "numpy", "fastmath": False, "nogil": True}

# The argument types kernels declare: float64 C-contiguous writable arrays (``as_rows`` makes
# them) and float64 scalars. One type per argument keeps one compiled version per kernel.
if numba is not None:
    ROWS = _types.Array(_types.float64, 2, "C")
    CUBE = _types.Array(_types.float64, 3, "C")
    VALUES = _types.Array(_types.float64, 1, "C")
    INDICES = _types.Array(_types.int64, 1, "C")
    CODES = _types.Array(_types.uint8, 1, "C")  # a kernel's answers: 0, 1 or a code of its own
    FLOAT = _types.float64
    INT = _types.int64
else:  # so that the kernel modules import, and their first ``jit`` says numba is missing
    ROWS = CUBE = VALUES = INDICES = CODES = FLOAT = INT = None

# A rough compile time per declared kernel, for the first run's notice only.
_COMPILE_ESTIMATE_S = 1.0

_FLOAT64 = np.dtype(np.float64)


def as_rows(array) -> np.ndarray:
    """``array`` as the (N, D) float64 C-contiguous writable array a kernel is compiled for
    (itself when it is one already: no copy)."""
    return _kernel_array(array, 2)


def as_values(array) -> np.ndarray:
    """``array`` as the (N,) float64 C-contiguous writable array a kernel is compiled for
    (itself when it is one already)."""
    return _kernel_array(array, 1)


def _kernel_array(array, ndim: int) -> np.ndarray:
    # flags.carray: C-contiguous, aligned and writeable, as numba's type of the kernels' arrays
    if (
        type(array) is np.ndarray
        and array.dtype is _FLOAT64
        and array.ndim == ndim
        and array.flags.carray
    ):
        return array
    converted = np.array(array, dtype=np.float64, order="C", ndmin=ndim)
    return converted if ndim != 1 else converted.reshape(-1)


def cache_location(package: Path, environ: Mapping[str, str]) -> str | Path | None:
    """Where the kernels of ``package`` (a directory) are cached: "numba" (the user's
    ``NUMBA_CACHE_DIR``), "in-tree" (its ``__pycache__``), a directory, or None (no writable
    place: uncached)."""
    if environ.get("NUMBA_CACHE_DIR") and _writable(Path(environ["NUMBA_CACHE_DIR"])):
        return "numba"
    if _writable(package / "__pycache__"):
        return "in-tree"
    base = environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):  # unset, or relative: invalid (the XDG specification)
        base = os.path.join(environ.get("HOME", ""), ".cache")
    if os.path.isabs(base):
        user = Path(base) / "uavplan" / "numba"
        if _writable(user):
            return user
    return None


def _writable(directory: Path) -> bool:
    """Can files be created in ``directory`` (made if missing)? Tried, as numba does: the
    permission bits do not tell (root, read-only mounts)."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError:
        return False
    return True


CACHE = cache_location(Path(__file__).parent, os.environ) if numba is not None else None


@contextlib.contextmanager
def _cache_dir(directory: Path) -> Iterator[None]:
    """numba's cache directory set to ``directory`` for one decoration, then restored."""
    config = numba.core.config
    saved = config.CACHE_DIR
    config.CACHE_DIR = str(directory)
    try:
        yield
    finally:
        config.CACHE_DIR = saved


def jit(*signature, inline: str = "never"):
    """The decorator of every kernel: ``@jit`` (compiled at its first call) or
    ``@jit(ROWS, ROWS, FLOAT)`` (its argument types, compiled by ``load``; call it with exactly
    those types, see ``as_rows``, or numba compiles another version). ``inline="always"``: a
    kernel called from one place only, inlined into its caller by numba (its IR, before
    LLVM: the same operations), so that it does not compile on its own as well."""
    if numba is None:
        raise EngineUnavailable(_NUMBA_MISSING)
    if len(signature) == 1 and callable(signature[0]) and not isinstance(signature[0], _types.Type):
        return _decorate(signature[0], None, inline)
    return lambda function: _decorate(function, tuple(signature) or None, inline)


def _decorate(function: Callable, signature: tuple | None, inline: str = "never"):
    options = {**_OPTIONS, "inline": inline}
    if CACHE is None:
        kernel = numba.njit(cache=False, **options)(function)
    elif isinstance(CACHE, Path):
        with _cache_dir(CACHE):
            kernel = numba.njit(cache=True, **options)(function)
    else:
        kernel = numba.njit(cache=True, **options)(function)
    kernel.uavplan_signature = signature
    return kernel


@dataclass(frozen=True)
class Loading:
    """Where ``load`` is: kernel ``done`` of ``total`` ready, ``compiling`` of them to be
    compiled (not in the cache) in about ``estimate_s``, ``elapsed_s`` since it began, the
    kernel just made ready (``name``; "" before the first)."""

    done: int
    total: int
    compiling: int
    estimate_s: float
    elapsed_s: float
    name: str = ""

    @property
    def notice(self) -> str:
        """The one line to say before a first compile."""
        return (
            f"compiling the engine's kernels once (about {max(1, round(self.estimate_s))} s); "
            "later runs load them from the cache"
        )


class ConsoleProgress:
    """A ``load`` progress display on a text stream (the CLI's stderr): the one-line notice
    before a first compile, then "kernel k of n" on one line once it has taken a second."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.shown = False

    def __call__(self, loading: Loading) -> None:
        if not loading.compiling:
            return
        if loading.done == 0:
            print(loading.notice, file=self.stream, flush=True)
            return
        if loading.elapsed_s > 1.0:
            self.stream.write(f"\r  kernel {loading.done} of {loading.total}")
            self.shown = True
        if self.shown and loading.done == loading.total:
            self.stream.write("\n")
        self.stream.flush()


def load(
    progress: Callable[[Loading], None] | None = None, needs: Collection[str] = ()
) -> None:
    """Import every kernel module and make each declared kernel ready: loaded from the cache,
    or compiled (and cached). Modules whose kernels type themselves at a first call are warmed
    up on a tiny world: the geometry always, ``prisms`` and ``terrain`` when named in ``needs``
    (the world has them: their compile takes seconds that a world without them should not
    pay). ``progress`` is called before the first task (a kernel or a warm-up) and after each
    one. A cold cache compiles on two processes where it can (``_Split``). Raises
    ``EngineUnavailable`` (one line) when numba is missing or a kernel fails to compile."""
    started = time.perf_counter()
    if numba is None:
        raise EngineUnavailable(_NUMBA_MISSING)
    tasks = _tasks(needs)
    split = _Split.of(tasks)
    ready: list[str] = []

    def report(name: str = "") -> None:
        if name:
            ready.append(name)
        if progress is not None:
            elapsed = time.perf_counter() - started
            progress(
                Loading(len(ready), len(tasks), split.compiling, split.estimate_s, elapsed, name)
            )

    report()
    with contextlib.ExitStack() as stack:
        child = stack.enter_context(_Child.start(split.child, needs)) if split.child else None
        for task in split.parent if child is not None else split.parent + split.child:
            task.run(needs)
            report(task.name)
            for name in child.finished() if child else ():
                report(name)
        if child is not None:
            for name in child.wait():
                report(name)
            # Ready here too: loaded from the cache the child filled, or compiled here where
            # the child failed or was killed before it.
            for task in split.child:
                task.run(needs)
                if task.name not in ready:
                    report(task.name)


# A cold compile's rough CPU cost in seconds, by task (see ``_tasks``), for the notice's
# estimate and the split between two processes; a kernel not named costs
# ``_COMPILE_ESTIMATE_S``. The kernels a task calls compile with it, in the process it runs
# in: the costs are those of the tasks in ``_tasks``' order, one module's after another's of
# the same module (``_Split`` keeps a module's tasks in one process: they share callees).
_COMPILE_COST_S = {
    "growth.insert_kernel": 19.5,
    "growth.link_kernel": 4.0,
    "geometry": 8.0,
    "sampling": 3.0,
    "steering": 6.0,
    "prisms": 3.0,
    "terrain": 3.0,
}

# Below this cold cost, a second process (which imports numba and the modules itself) does
# not pay.
_SPLIT_MIN_S = 4.0


@dataclass(frozen=True)
class _Task:
    """One thing ``load`` makes ready: a declared kernel ("module.function", ``kernel``) or a
    module's warm-up (its short name, ``module``); ``cold`` when it will compile."""

    name: str
    cold: bool
    kernel: object = None
    module: object = None

    @property
    def cost_s(self) -> float:
        return _COMPILE_COST_S.get(self.name, _COMPILE_ESTIMATE_S) if self.cold else 0.0

    def run(self, needs: Collection[str]) -> None:
        """Compile this task, or load it from the cache."""
        if self.kernel is not None:
            try:
                self.kernel.compile(self.kernel.uavplan_signature)
            except Exception as error:
                raise EngineUnavailable(
                    f"the compiled engine failed to compile {self.name}: {_first_line(error)}"
                ) from None
            return
        warm_up = self.module.warm_up
        try:
            # A warm-up with a parameter compiles variants for the world's ``needs``.
            warm_up(needs) if inspect.signature(warm_up).parameters else warm_up()
        except Exception as error:
            raise EngineUnavailable(
                f"the compiled engine failed to load {self.module.__name__}: {_first_line(error)}"
            ) from None


def _tasks(needs: Collection[str]) -> list[_Task]:
    """Every declared kernel of the kernel modules, then the warm-ups ``needs`` asks for."""
    try:
        modules = _kernel_modules()
        kernels = [
            (f"{module.__name__.rpartition('.')[2]}.{name}", kernel)
            for module in modules
            for name, kernel in vars(module).items()
            if getattr(kernel, "uavplan_signature", None) is not None
            and kernel.py_func.__module__ == module.__name__
        ]
    except EngineUnavailable:
        raise
    except Exception as error:  # a kernel module fails to import: numba refused it
        raise EngineUnavailable(f"the compiled engine failed to load: {_first_line(error)}") from None
    tasks = [
        _Task(name, not _cached(kernel, kernel.uavplan_signature), kernel=kernel)
        for name, kernel in kernels
    ]
    for module in modules:
        name = module.__name__.rpartition(".")[2]
        if hasattr(module, "warm_up") and (name in needs or name not in OPTIONAL_WARM_UPS):
            tasks.append(_Task(name, _module_cold(module), module=module))
    return tasks


def _module_cold(module) -> bool:
    """Will ``module``'s warm-up compile? Yes when none of its kernels (those it defines, or,
    defining none, those of the private kernel modules it uses) is in the cache yet: a first
    run. (A variant missing from a cached kernel is not seen: it compiles all the same.)"""
    owners = [module] + [
        value
        for value in vars(module).values()
        if inspect.ismodule(value) and value.__name__.startswith(f"{__name__}._")
    ]
    for owner in owners:
        kernels = [
            kernel
            for kernel in vars(owner).values()
            if isinstance(kernel, numba.core.registry.CPUDispatcher)
            and kernel.py_func.__module__ == owner.__name__
        ]
        if kernels:
            try:
                return not any(kernel._cache._cache_file._load_index() for kernel in kernels)
            except Exception:  # no cache (NullCache), or numba's internals moved
                return True
    return True


@dataclass(frozen=True)
class _Split:
    """``load``'s tasks between this process (``parent``) and a child (``child``; empty: no
    child), balanced by their cold cost; ``compiling`` of them are cold, compiled in about
    ``estimate_s`` (the busier process's share)."""

    parent: tuple[_Task, ...]
    child: tuple[_Task, ...]
    compiling: int
    estimate_s: float

    @staticmethod
    def of(tasks: list[_Task], cpus: int | None = None) -> _Split:
        """Two processes when the cache is writable (the child compiles into it for this
        one), there are two CPUs (``os.cpu_count()`` unless given) and the cold work pays
        for a second process; else all here."""
        cpus = os.cpu_count() if cpus is None else cpus
        cold = [task for task in tasks if task.cold]
        total = sum(task.cost_s for task in cold)
        if CACHE is None or (cpus or 1) < 2 or total < _SPLIT_MIN_S or _fcntl is None:
            return _Split(tuple(tasks), (), len(cold), total)
        # A module's tasks together (they compile the same callees), the costliest module
        # first to the less busy process (longest processing time first).
        modules: dict[str, list[_Task]] = {}
        for task in cold:
            modules.setdefault(task.name.partition(".")[0], []).append(task)
        shares: tuple[list[_Task], list[_Task]] = ([], [])
        for module in sorted(modules.values(), key=lambda module: -sum(t.cost_s for t in module)):
            min(shares, key=lambda share: sum(t.cost_s for t in share)).extend(module)
        child = {task.name for task in shares[1]}
        parent = tuple(task for task in tasks if task.name not in child)  # the warm ones too
        estimate = max(sum(task.cost_s for task in share) for share in shares)
        return _Split(parent, tuple(task for task in tasks if task.name in child), len(cold), estimate)


# The child's program: compile the tasks named in argv (the needs first, comma-separated),
# saying each name on stdout once it is ready; the cache saves under ``_one_saver``.
_CHILD = """
import sys
from uavplan.compiled import _compile_in_child
_compile_in_child(sys.argv[1], sys.argv[2:])
"""


def _compile_in_child(needs: str, names: list[str]) -> None:
    """The child's side of ``load``: compile the tasks ``names``, in that order, for
    ``needs`` (comma-separated), printing each name once it is in the cache; a task that
    fails is left to the parent (which says why)."""
    needs_ = tuple(filter(None, needs.split(",")))
    tasks = {task.name: task for task in _tasks(needs_)}
    with _one_saver():
        for name in names:
            if name in tasks:
                try:
                    tasks[name].run(needs_)
                except EngineUnavailable:
                    continue
                print(name, flush=True)


class _Child:
    """A child process compiling some of ``load``'s tasks into the same cache, and the names
    it has said are ready (read on a thread, so that the parent's compiles need not poll)."""

    def __init__(self, process: subprocess.Popen) -> None:
        self.process = process
        self._names: queue.Queue[str | None] = queue.Queue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    @staticmethod
    @contextlib.contextmanager
    def start(tasks: tuple[_Task, ...], needs: Collection[str]) -> Iterator[_Child | None]:
        """The child compiling ``tasks`` for ``needs`` (None if it cannot start), this
        process's cache saves under ``_one_saver`` meanwhile; killed if still running at
        the end."""
        environ = dict(os.environ)
        # The child imports this very package, whatever the parent's working directory.
        package = str(Path(__file__).parents[2])
        environ["PYTHONPATH"] = os.pathsep.join(filter(None, [package, environ.get("PYTHONPATH")]))
        try:
            process = subprocess.Popen(
                [sys.executable, "-c", _CHILD, ",".join(needs), *(task.name for task in tasks)],
                env=environ,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
            )
        except OSError:
            yield None
            return
        child = _Child(process)
        try:
            with _one_saver():
                yield child
        finally:
            if process.poll() is None:
                process.kill()
            process.wait()
            process.stdout.close()

    def _read(self) -> None:
        for line in self.process.stdout:
            self._names.put(line.strip())
        self._names.put(None)

    def finished(self) -> list[str]:
        """The names said ready since the last call (without waiting)."""
        names = []
        with contextlib.suppress(queue.Empty):
            while (name := self._names.get_nowait()) is not None:
                names.append(name)
            self._names.put(None)  # the end, for ``wait``
        return names

    def wait(self) -> Iterator[str]:
        """Each name said ready from now until the child ends."""
        while (name := self._names.get()) is not None:
            yield name
        self._names.put(None)
        self.process.wait()


@contextlib.contextmanager
def _one_saver() -> Iterator[None]:
    """numba's cache saves in this process one at a time across processes (a lock file in
    the function's cache directory): a save reads a function's index, picks the next free
    data file and writes both, so two processes saving two versions of one function at once
    could give them one data file."""
    cache_file = numba.core.caching.IndexDataCacheFile
    save = cache_file.save

    def locked_save(self, key, data):
        with open(os.path.join(os.path.dirname(self._index_path), "uavplan.lock"), "a") as lock:
            _fcntl.flock(lock, _fcntl.LOCK_EX)
            save(self, key, data)

    cache_file.save = locked_save
    try:
        yield
    finally:
        cache_file.save = save


def _kernel_modules() -> list:
    modules = []
    for name in KERNEL_MODULES:
        try:
            modules.append(importlib.import_module(f"{__name__}.{name}"))
        except ModuleNotFoundError as error:
            if error.name != f"{__name__}.{name}":
                raise
    return modules


def _cached(kernel, signature: tuple) -> bool:
    """Does numba's cache hold ``kernel`` compiled for ``signature``, fresh? Read from its
    index file (what ``Dispatcher.compile`` looks up); False when uncached or unknown."""
    try:
        cache = kernel._cache
        key = cache._index_key(signature, kernel.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:  # no cache (NullCache), or numba's internals moved: assume a compile
        return False


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0] if text else ''}".rstrip(": ")

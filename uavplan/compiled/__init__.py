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
(``@jit(ROWS, ROWS, FLOAT)``) before the search starts, reporting to the caller's ``progress``
callable; a kernel declared without types (``@jit``) compiles at its first call.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import os
import tempfile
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


def jit(*signature):
    """The decorator of every kernel: ``@jit`` (compiled at its first call) or
    ``@jit(ROWS, ROWS, FLOAT)`` (its argument types, compiled by ``load``; call it with exactly
    those types, see ``as_rows``, or numba compiles another version)."""
    if numba is None:
        raise EngineUnavailable(_NUMBA_MISSING)
    if len(signature) == 1 and callable(signature[0]) and not isinstance(signature[0], _types.Type):
        return _decorate(signature[0], None)
    return lambda function: _decorate(function, tuple(signature))


def _decorate(function: Callable, signature: tuple | None):
    if CACHE is None:
        kernel = numba.njit(cache=False, **_OPTIONS)(function)
    elif isinstance(CACHE, Path):
        with _cache_dir(CACHE):
            kernel = numba.njit(cache=True, **_OPTIONS)(function)
    else:
        kernel = numba.njit(cache=True, **_OPTIONS)(function)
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
    or compiled (and cached). ``progress`` is called before the first kernel and after each
    one. Modules whose kernels type themselves at a first call are warmed up on a tiny world:
    the geometry always, ``prisms`` and ``terrain`` when named in ``needs`` (the world has
    them: their compile takes seconds that a world without them should not pay). Raises ``EngineUnavailable`` (one line) when numba is missing or a kernel fails to
    compile."""
    started = time.perf_counter()
    if numba is None:
        raise EngineUnavailable(_NUMBA_MISSING)
    try:
        kernels = [
            (f"{module.__name__.rpartition('.')[2]}.{name}", kernel)
            for module in _kernel_modules()
            for name, kernel in vars(module).items()
            if getattr(kernel, "uavplan_signature", None) is not None
            and kernel.py_func.__module__ == module.__name__
        ]
    except EngineUnavailable:
        raise
    except Exception as error:  # a kernel module fails to import: numba refused it
        raise EngineUnavailable(f"the compiled engine failed to load: {_first_line(error)}") from None
    cold = sum(not _cached(kernel, kernel.uavplan_signature) for _, kernel in kernels)
    total = len(kernels)

    def report(done: int, name: str = "") -> None:
        if progress is not None:
            elapsed = time.perf_counter() - started
            progress(Loading(done, total, cold, cold * _COMPILE_ESTIMATE_S, elapsed, name))

    report(0)
    for done, (name, kernel) in enumerate(kernels, 1):
        try:
            kernel.compile(kernel.uavplan_signature)
        except Exception as error:
            raise EngineUnavailable(
                f"the compiled engine failed to compile {name}: {_first_line(error)}"
            ) from None
        report(done, name)
    # Modules whose kernels take their types from a first call warm them up on a tiny world.
    for module in _kernel_modules():
        warm_up = getattr(module, "warm_up", None)
        name = module.__name__.rpartition(".")[2]
        if warm_up is not None and (name in needs or name not in OPTIONAL_WARM_UPS):
            try:
                # A warm-up with a parameter compiles variants for the world's ``needs``.
                warm_up(needs) if inspect.signature(warm_up).parameters else warm_up()
            except Exception as error:
                raise EngineUnavailable(
                    f"the compiled engine failed to load {module.__name__}: {_first_line(error)}"
                ) from None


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

"""Which engine runs the geometry and the kinematic checks: numpy (the specification) or the
compiled kernels of ``uavplan.compiled`` (the same formulas, the same answers bit for bit).

The choice is a value that flows down the chain: ``--engine`` or ``UAVPLAN_ENGINE`` →
``RunSettings.engine`` → ``World.with_engine`` → the world's ``Geometry`` builds the segment
checker and the point field of that engine, and ``MotionValidator.for_world`` takes the
kinematic kernels of the same engine. Nothing here imports numba: ``uavplan.compiled`` is
imported only when the compiled engine is chosen.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from uavplan.planning.problem import Budget
    from uavplan.world import World

ENGINES = ("numpy", "compiled")
ENGINE_CHOICES = ("auto", *ENGINES)
ENGINE_VARIABLE = "UAVPLAN_ENGINE"


class EngineUnavailable(RuntimeError):
    """The compiled engine cannot load here (its message is one line: why, and what to do)."""


@dataclass(frozen=True)
class KinematicKernels:
    """The turn and pitch checks of one engine (signatures of ``uavplan.kinematics``)."""

    turn_within: Callable
    pitch_within: Callable


def kinematic_kernels(engine: str) -> KinematicKernels:
    if engine == "compiled":
        from uavplan.compiled import kinematics

        return KinematicKernels(kinematics.turn_within, kinematics.pitch_within)
    from uavplan import kinematics

    return KinematicKernels(kinematics.turn_within, kinematics.pitch_within)


def requested_engine(option: str | None, environ: Mapping[str, str]) -> str:
    """The engine asked for: the option, else ``UAVPLAN_ENGINE``, else "auto". Raises
    ValueError naming the source of a value that is not one of ``ENGINE_CHOICES``."""
    if option is not None:
        value, source = option, "--engine"
    else:
        value, source = environ.get(ENGINE_VARIABLE, "auto"), ENGINE_VARIABLE
    value = value.strip().lower() or "auto"
    if value not in ENGINE_CHOICES:
        raise ValueError(f"{source}: unknown engine {value!r} (choose {', '.join(ENGINE_CHOICES)})")
    return value


def load_compiled(progress: Callable | None = None, worlds: Iterable[World] = ()) -> None:
    """Load the compiled kernels (compiling them on the first run, then from the cache),
    reporting to ``progress`` (see ``uavplan.compiled.load``), with those of the prisms and
    the ground when one of ``worlds`` has them. Raises ``EngineUnavailable`` with a one-line
    reason when they cannot load (numba missing, an unsupported Python, a kernel that does not
    compile)."""
    from uavplan import compiled

    worlds = list(worlds)
    needs = [
        name
        for name, needed in (
            ("prisms", any(len(w.prisms) for w in worlds)),
            ("terrain", any(w.terrain is not None for w in worlds)),
        )
        if needed
    ]
    compiled.load(progress, needs)


# "auto" picks the compiled engine for the work where it pays for itself: importing numba and
# loading the cached kernels costs a fixed part of a second per process (docs/engine.md has the
# figure), which a short run on a small world never wins back.
AUTO_MIN_SAMPLES = 5000  # a sample budget at least this large
AUTO_MIN_TIME_S = 2.0  # or a time budget at least this long (without --first-solution)
AUTO_MIN_OBSTACLES = 200  # or a world with this many obstacles, or terrain


def auto_engine(world: World, budget: Budget) -> str:
    """The engine "auto" chooses for a run of ``budget`` on ``world``: "compiled" where the
    work ahead is large (see the AUTO_* constants), else "numpy"."""
    if world.terrain is not None or world.obstacle_count >= AUTO_MIN_OBSTACLES:
        return "compiled"
    if budget.first_solution:
        return "numpy"
    samples = [n for n in (budget.iterations, budget.refine_iterations) if n is not None]
    if samples and min(samples) >= AUTO_MIN_SAMPLES:
        return "compiled"
    if budget.time_s is not None and budget.iterations is None and budget.refine_time_s is None:
        return "compiled" if budget.time_s >= AUTO_MIN_TIME_S else "numpy"
    return "numpy"


@dataclass(frozen=True)
class EngineChoice:
    """The engine a run uses, and the one line that says why it is not the one asked for."""

    engine: str
    notice: str | None = None


def choose_engine(
    requested: str,
    world: World,
    budget: Budget,
    progress: Callable | None = None,
) -> EngineChoice:
    """Resolve ``requested`` ("auto", "numpy" or "compiled") for this run, and load the compiled
    kernels if they are chosen (``progress`` receives the loader's lines: a first compile is
    announced; see ``uavplan.compiled.load``). Where they cannot load, the run falls back to numpy with a notice."""
    engine = auto_engine(world, budget) if requested == "auto" else requested
    if engine == "numpy":
        return EngineChoice("numpy")
    try:
        load_compiled(progress, [world])
    except EngineUnavailable as error:
        return EngineChoice("numpy", f"engine: planning with numpy: {error}")
    return EngineChoice("compiled")


# A benchmark's planner may name its engine: "baifr@compiled", "ompl:RRTConnect@numpy".
ENGINE_SEPARATOR = "@"


def split_engine_label(label: str) -> tuple[str, str | None]:
    """(preset name, engine or None) of a benchmark's planner label. Raises ValueError for an
    engine that is not one of ``ENGINES``."""
    name, separator, engine = label.rpartition(ENGINE_SEPARATOR)
    if not separator:
        return label, None
    if engine not in ENGINES:
        raise ValueError(
            f"--planners: {label!r}: unknown engine {engine!r} (choose {', '.join(ENGINES)})"
        )
    return name, engine


def bench_engine(
    requested: str, labels: tuple[str, ...], progress: Callable | None = None
) -> EngineChoice:
    """The engine of a benchmark's planners that name none: "auto" is the compiled engine
    (a benchmark's workers load the kernels once, before any timed run). Where the kernels
    cannot load, those planners run numpy with a notice, and a planner that names the
    compiled engine is an error (``EngineUnavailable``): its rows would be mislabelled."""
    engine = "compiled" if requested == "auto" else requested
    named = any(split_engine_label(label)[1] == "compiled" for label in labels)
    if engine == "numpy" and not named:
        return EngineChoice("numpy")
    try:
        load_compiled(progress)
    except EngineUnavailable as error:
        if named:
            raise
        return EngineChoice("numpy", f"engine: benchmarking with numpy: {error}")
    return EngineChoice(engine)

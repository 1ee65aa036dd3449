"""Which engine runs the geometry and the kinematic checks: numpy (the specification) or the
compiled kernels of ``uavplan.compiled`` (the same formulas, the same answers bit for bit).

The choice is a value that flows down the chain: ``--engine`` or ``UAVPLAN_ENGINE`` →
``RunSettings.engine`` → ``World.with_engine`` → the world's ``Geometry`` builds the segment
checker and the point field of that engine, and ``MotionValidator.for_world`` takes the
kinematic kernels of the same engine. Nothing here imports numba: ``uavplan.compiled`` is
imported only when the compiled engine is chosen.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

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


def load_compiled(progress: Callable | None = None) -> None:
    """Load the compiled kernels (compiling them on the first run, then from the cache),
    reporting to ``progress`` (see ``uavplan.compiled.load``). Raises ``EngineUnavailable``
    with a one-line reason when they cannot load (numba missing, an unsupported Python, a
    kernel that does not compile)."""
    from uavplan import compiled

    compiled.load(progress)

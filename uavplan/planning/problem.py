"""What a search is asked and what it answers: the budget, the status and the result.

The engine's own vocabulary, after OMPL's ``PlannerStatus`` and termination conditions, kept
apart from the engine so the modules that only read results (the CLI, the bench, the OMPL
yardstick) need not import the engine.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np


class PlannerStatus(str, Enum):
    """How a search ended (after OMPL's PlannerStatus)."""

    SOLVED = "solved"
    NO_PATH = "no path within the budget"
    INVALID_START = "invalid start"
    INVALID_GOAL = "invalid goal"


@dataclass(frozen=True)
class Budget:
    """When to stop: after ``iterations`` samples, after ``time_s`` seconds, or at the first
    path if ``first_solution`` — whichever comes first. Once a first path exists, the search
    also stops after ``refine_iterations`` more samples or ``refine_time_s`` more seconds."""

    iterations: int | None = None
    time_s: float | None = None
    first_solution: bool = False
    refine_iterations: int | None = None
    refine_time_s: float | None = None

    def refine_ends(self, samples: int, elapsed_s: float) -> tuple[float, float]:
        """(samples, seconds since the start) at which refining a first path found after
        ``samples`` and ``elapsed_s`` ends; inf where the refine phase sets no bound."""
        return (
            math.inf if self.refine_iterations is None else samples + self.refine_iterations,
            math.inf if self.refine_time_s is None else elapsed_s + self.refine_time_s,
        )


# `plan` without --iterations, --time or --first-solution: search until the first path (up to
# 30 s), then refine it for 1 s or 1000 samples, whichever ends first (issue 10).
DEFAULT_BUDGET = Budget(time_s=30.0, refine_iterations=1000, refine_time_s=1.0)


@dataclass(frozen=True)
class FirstSolution:
    samples: int
    time_s: float
    length_m: float


@dataclass(frozen=True)
class SearchResult:
    """What a search produced. ``path`` is (N, 3) from start to goal, or None."""

    status: PlannerStatus
    path: np.ndarray | None
    length_m: float
    samples: int
    time_s: float
    first_solution: FirstSolution | None
    nodes: int
    trees: tuple[tuple[str, np.ndarray], ...]  # (name, edges (E, 2, 3))
    middle: np.ndarray | None = None
    notes: tuple[str, ...] = ()
    history: tuple[tuple[int, float, float], ...] = field(default=())  # (samples, time, length)

    @property
    def solved(self) -> bool:
        return self.status is PlannerStatus.SOLVED


class Termination:
    """When a run of ``budget`` started at ``clock_start`` (perf_counter) stops: after so many
    samples or at a deadline, both tightened by the refine phase once a first path exists
    (after OMPL's PlannerTerminationCondition)."""

    def __init__(self, budget: Budget, clock_start: float):
        self.budget = budget
        self.clock_start = clock_start
        self.limit: float | None = budget.iterations
        self.deadline = None if budget.time_s is None else clock_start + budget.time_s

    def refine_from(self, samples: int, elapsed_s: float) -> None:
        """A first path was found after ``samples`` and ``elapsed_s``: the refine phase's
        bounds apply from now on."""
        most, until = self.budget.refine_ends(samples, elapsed_s)
        self.limit = min(math.inf if self.limit is None else self.limit, most)
        self.deadline = min(
            math.inf if self.deadline is None else self.deadline, self.clock_start + until
        )

    def reached(self, samples: int) -> bool:
        if self.limit is not None and samples >= self.limit:
            return True
        return self.deadline is not None and time.perf_counter() >= self.deadline

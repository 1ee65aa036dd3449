"""OMPL's geometric planners on a uavplan world, as presets ``ompl:<Planner>`` (extra ``ompl``).

The yardstick a user would otherwise pick. Each run sets up the same problem uavplan solves:
a 3-D real vector space within the world's bounds, a state validity checker that is uavplan's
point test with the margin (``points_free``), and as OMPL's motion validator uavplan's exact
segment test (``world.segment_checker``, with the margin) in place of OMPL's discrete checking,
so every OMPL path is exactly collision-free too. The objective is path length.

Budgets (``Budget``), as OMPL sees them:

- ``time_s``: wall time inside ``solve()``.
- ``refine_iterations``, ``refine_time_s``: after the first path (seen at a check), so many more
  iterations or seconds at most.
- ``first_solution``: the cost threshold is +inf, so an optimising planner is satisfied by any
  path, and the termination condition also ends the run once the problem holds an exact path.
- ``iterations``: the planner's own iteration count where the bindings expose one
  (``numIterations``: RRT*, Informed-RRT*, SORRT* draw one sample per iteration, as uavplan
  counts samples; BIT* counts one vertex or edge expansion per iteration, its samples come in
  batches); for RRT, RRTConnect and AORRTC, which expose none, the number of times the planner
  checks its termination condition (RRT and RRTConnect check it once per iteration, i.e. once
  per sample; AORRTC once per sampling attempt and per extension, and in its path simplifier).
  ``samples`` in the result is that same count.

Seeding: OMPL's generator is process-wide and is seeded once, before the first object that
owns a generator exists; a process cannot reseed per run. So every run is solved in a forked
child process (``os.fork``) that seeds ``ompl.util.RNG`` with ``seed + 1`` (OMPL rejects 0),
builds the problem, solves it, and sends the result back through a pipe; the parent only ever
imports the bindings, never builds an OMPL object. Times are measured inside the child, around
``solve()``. The child leaves by ``os._exit``, so nanobind's "leaked instances" report at
interpreter exit (the bindings' reference cycles, not a uavplan leak) is never printed.
"""

from __future__ import annotations

import importlib.util
import math
import os
import pickle
import signal
import time
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

from uavplan.errors import InputError, UavplanError

if TYPE_CHECKING:
    import numpy as np

    from uavplan.planning.problem import Budget, SearchResult
    from uavplan.world import World

# This module is imported by the preset table (``uavplan planners`` must start fast), so numpy,
# the geometry and the engine's types are imported where a run needs them, not here.

INSTALL_HINT = "pip install 'uavplan[ompl]'"
PREFIX = "ompl:"


@dataclass(frozen=True)
class OmplPlanner:
    """One OMPL geometric planner: its class in ``ompl.geometric`` and how it counts work."""

    name: str  # the class name in ompl.geometric
    summary: str
    counter: str  # "iterations" (numIterations) or "checks" (termination-condition checks)
    optimising: bool  # keeps improving after its first path


# The geometric planners of the ompl 2.0.1 bindings that run with a Python two-argument motion
# validator and a Python validity checker. Left out: KPIECE1, BKPIECE1 and LBKPIECE1 call the
# ``checkMotion(s1, s2, lastValid)`` overload, which the bindings do not forward to Python;
# PRM and PRMstar grow their roadmap in a second thread, so their runs are not reproducible
# by seed; FMT and BFMT sample a fixed batch (numSamples) up front and have neither an
# iteration count nor a time-anytime behaviour that the budgets could steer.
OMPL_PLANNERS: dict[str, OmplPlanner] = {
    p.name: p
    for p in (
        OmplPlanner(
            "RRTConnect", "OMPL RRT-Connect: two trees, greedy connection", "checks", False
        ),
        OmplPlanner("RRT", "OMPL RRT: one tree, no optimisation", "checks", False),
        OmplPlanner("RRTstar", "OMPL RRT*: one tree, rewiring", "iterations", True),
        OmplPlanner(
            "InformedRRTstar", "OMPL Informed RRT*: ellipsoid sampling", "iterations", True
        ),
        OmplPlanner("SORRTstar", "OMPL SORRT*: sorted informed RRT* (batches)", "iterations", True),
        OmplPlanner("BITstar", "OMPL BIT*: batch informed trees", "iterations", True),
        OmplPlanner("AORRTC", "OMPL AORRTC: asymptotically optimal RRT-Connect", "checks", True),
    )
}


def ompl_available() -> bool:
    """True when the ``ompl`` bindings are installed (looked up, not imported)."""
    try:
        return importlib.util.find_spec("ompl") is not None
    except (ImportError, ValueError):  # blocked by an import hook, or a stub module
        return False


def require_ompl(preset_name: str) -> None:
    """One InputError line saying how to install the extra, when the bindings are missing."""
    if not ompl_available():
        raise InputError(f"planner {preset_name}: needs OMPL, not installed: {INSTALL_HINT}")


def ompl_seed(seed: int) -> int:
    """OMPL's seed for uavplan's ``seed``: positive and 32-bit (OMPL ignores 0)."""
    return seed % (2**32 - 1) + 1


def plan_ompl(world: World, planner: str, budget: Budget, seed: int) -> tuple[SearchResult, float]:
    """Solve ``world`` with OMPL's ``planner`` (a key of OMPL_PLANNERS) in a forked child.

    Returns (result, setup_s): setup_s is the child's time to build OMPL's problem and planner.
    """
    spec = OMPL_PLANNERS[planner]
    require_ompl(PREFIX + planner)
    import ompl.geometric  # noqa: F401 - imported once here, inherited by every child

    if not hasattr(os, "fork"):
        raise InputError(f"planner ompl:{planner}: needs os.fork (Linux or macOS)")
    read_fd, write_fd = os.pipe()
    with warnings.catch_warnings():
        # Python 3.12+ warns when a process with other (native, e.g. BLAS) threads forks. The
        # child touches no lock those threads hold: it runs OMPL and numpy and leaves by _exit.
        warnings.filterwarnings("ignore", ".*fork", DeprecationWarning)
        pid = os.fork()
    if pid == 0:  # the child: seed, build, solve, send, leave without interpreter shutdown
        os.close(read_fd)
        code = 0
        try:
            payload = pickle.dumps(("ok", _solve(world, spec, budget, seed)))
        except BaseException as error:  # noqa: BLE001 - reported to the parent, which raises
            payload = pickle.dumps(("error", f"{type(error).__name__}: {error}"))
            code = 1
        try:
            with os.fdopen(write_fd, "wb") as pipe:
                pipe.write(payload)
        finally:
            os._exit(code)
    os.close(write_fd)
    try:
        with os.fdopen(read_fd, "rb") as pipe:
            data = pipe.read()
    except BaseException:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        raise
    _, status = os.waitpid(pid, 0)
    if not data:
        raise UavplanError(
            f"ompl:{planner}: the OMPL child process died ({_describe_wait(status)})"
        )
    kind, value = pickle.loads(data)
    if kind == "error":
        raise UavplanError(f"ompl:{planner}: {value}")
    return value


def _describe_wait(status: int) -> str:
    if os.WIFSIGNALED(status):
        return f"signal {os.WTERMSIG(status)}"
    return f"exit code {os.waitstatus_to_exitcode(status)}"


def _solve(
    world: World, spec: OmplPlanner, budget: Budget, seed: int
) -> tuple[SearchResult, float]:
    """In the child: the whole OMPL run. The seed must be set before any OMPL object exists."""
    import numpy as np
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    from uavplan.geometry import points_free
    from uavplan.planning.problem import FirstSolution, PlannerStatus, SearchResult

    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(ompl_seed(seed))
    built = time.perf_counter()
    checker = world.segment_checker

    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for axis in range(3):
        bounds.setLow(axis, float(world.bounds_min[axis]))
        bounds.setHigh(axis, float(world.bounds_max[axis]))
    space.setBounds(bounds)
    info = ob.SpaceInformation(space)

    def state_valid(state) -> bool:
        return bool(points_free(world, np.array([[state[0], state[1], state[2]]]))[0])

    class ExactMotionValidator(ob.MotionValidator):
        """uavplan's exact segment test (with the margin) as OMPL's motion check."""

        def checkMotion(self, s1, s2) -> bool:  # noqa: N802 - OMPL's name
            a = np.array([s1[0], s1[1], s1[2]])
            b = np.array([s2[0], s2[1], s2[2]])
            # s1 is valid by OMPL's contract; s2 may be any state, and the bounds are convex,
            # so s2 inside the bounds keeps the whole segment inside them.
            return bool(world.contains(b[None])[0] and checker.free(a, b)[0])

    info.setStateValidityChecker(state_valid)
    validator = ExactMotionValidator(info)
    info.setMotionValidator(validator)
    info.setup()
    start, goal = space.allocState(), space.allocState()
    for axis in range(3):
        start[axis] = float(world.start[axis])
        goal[axis] = float(world.goal[axis])
    problem = ob.ProblemDefinition(info)
    problem.setStartAndGoalStates(start, goal)
    objective = ob.PathLengthOptimizationObjective(info)
    problem.setOptimizationObjective(objective)
    planner = getattr(og, spec.name)(info)
    planner.setProblemDefinition(problem)
    planner.setup()
    setup_s = time.perf_counter() - built

    # Counting for planners without numIterations: every check of the termination condition
    # that answers "go on" lets one iteration run; one that answers "stop" does no work. (RRT
    # and RRTConnect leave their loop without a check when they find a path.)
    checks = 0  # checks that answered "go on"
    limit_iterations = budget.iterations if budget.iterations is not None else math.inf
    limit_time = budget.time_s if budget.time_s is not None else math.inf
    first: FirstSolution | None = None
    history: list[tuple[int, float, float]] = []  # (samples, time_s, length_m) at improvements

    def work() -> int:
        """Iterations done: OMPL's own count, or the checks that let an iteration run."""
        return planner.numIterations() if spec.counter == "iterations" else checks

    def best_cost() -> float:
        """The planner's best path length so far (inf before one). RRT* and BIT* hand their
        path to the problem only when solve() returns, so the optimising planners are asked
        for their own best cost (AORRTC's is 0 before its first path)."""
        if spec.optimising:
            cost = planner.bestCost().value()
            return cost if cost > 0 else math.inf  # NaN > 0 is False too
        return _path(problem)[1] if problem.hasExactSolution() else math.inf

    def observe(elapsed: float) -> None:
        """Record the first path and each improvement, as seen at a check (the bindings
        cannot take OMPL's intermediate-solution callback)."""
        nonlocal first
        if first is None or spec.optimising:
            cost = best_cost()
            if cost < (history[-1][2] if history else math.inf):
                history.append((work(), elapsed, cost))
                if first is None:
                    first = FirstSolution(work(), elapsed, cost)

    refining = False

    def terminate() -> bool:
        nonlocal checks, limit_iterations, limit_time, refining
        elapsed = time.perf_counter() - started
        observe(elapsed)
        if first is not None and not refining:
            # The refine phase of the budget (the default budget of `plan`, issue 10): so many
            # more iterations or seconds after the first path, as for uavplan's own presets.
            refining = True
            most, until = budget.refine_ends(first.samples, first.time_s)
            limit_iterations, limit_time = min(limit_iterations, most), min(limit_time, until)
        stop = (
            work() >= limit_iterations
            or elapsed >= limit_time
            or (budget.first_solution and first is not None)
        )
        if not stop:
            checks += 1
        return stop

    if budget.first_solution:
        # Any path satisfies the objective: the optimising planners that heed the threshold
        # stop by themselves; the check above stops the others (AORRTC).
        objective.setCostThreshold(ob.Cost(math.inf))
    started = time.perf_counter()
    planner.solve(ob.PlannerTerminationCondition(terminate))
    solving = time.perf_counter() - started
    observe(solving)  # a planner that leaves its loop on a path makes no further check
    samples = work()
    note = (
        f"OMPL {spec.name} with OMPL's default settings: uavplan's planner parameters and "
        "yaw/pitch limits do not apply (the limits are only checked on the waypoints)"
    )
    data = ob.PlannerData(info)
    planner.getPlannerData(data)
    edges = _edges(data)
    if first is None:
        result = SearchResult(
            PlannerStatus.NO_PATH, None, math.inf, samples, solving, None,
            data.numVertices(), (("OMPL", edges),), notes=(note,),
        )  # fmt: skip
        return result, setup_s
    path, length = _path(problem)
    flaw = _path_flaw(world, path) if problem.hasExactSolution() else "no exact solution"
    if flaw is not None:
        # OMPL said it had a path (its best cost) but handed back none that joins the start
        # to the goal through free space: AORRTC on some large worlds. Not counted as solved.
        note += f"; OMPL {spec.name} reported a path but returned an invalid one ({flaw})"
        result = SearchResult(
            PlannerStatus.NO_PATH, None, math.inf, samples, solving, None,
            data.numVertices(), (("OMPL", edges),), notes=(note,),
        )  # fmt: skip
        return result, setup_s
    if budget.first_solution:
        # The first path is what the planner hands back when stopped at it (AORRTC simplifies
        # it in place while the stop is being noticed).
        first = FirstSolution(samples, solving, length)
        history[:] = [(samples, solving, length)]
    elif length < history[-1][2]:  # improved after the last check (e.g. by a path simplifier)
        history.append((samples, solving, length))
    result = SearchResult(
        status=PlannerStatus.SOLVED,
        path=path,
        length_m=length,
        samples=samples,
        time_s=solving,
        first_solution=first,
        nodes=data.numVertices(),
        trees=(("OMPL", edges),),
        notes=(note,),
        history=tuple(history),
    )
    return result, setup_s


def _path(problem) -> tuple[np.ndarray, float]:
    """The problem's best exact path as (N, 3) points, and its length in metres."""
    import numpy as np

    from uavplan.polyline import path_length

    geometric = problem.getSolutionPath()
    states = (geometric.getState(i) for i in range(geometric.getStateCount()))
    points = np.array([[s[0], s[1], s[2]] for s in states])
    return points, path_length(points)


def _path_flaw(world: World, path: np.ndarray) -> str | None:
    """What is wrong with OMPL's returned (N, 3) ``path`` as a start-goal path through free
    space (the ends within a micrometre per kilometre of the world's), or None."""
    import numpy as np

    tolerance = 1e-9 * world.scale
    if len(path) < 2:
        return f"{len(path)} points"
    if np.abs(path[0] - world.start).max() > tolerance:
        return f"it starts at {path[0].tolist()}, not at the start"
    if np.abs(path[-1] - world.goal).max() > tolerance:
        return f"it ends at {path[-1].tolist()}, not at the goal"
    free = world.segment_checker.free(path[:-1], path[1:]) & world.contains(path).all()
    if not free.all():
        return f"its segment {int(np.flatnonzero(~free)[0])} is not free"
    return None


def _edges(data) -> np.ndarray:
    """(E, 2, 3) edges of OMPL's planner data (the trees' branches, for plots)."""
    import numpy as np

    vertices = [data.getVertex(i).getState() for i in range(data.numVertices())]
    points = np.array([[s[0], s[1], s[2]] for s in vertices]).reshape(-1, 3)
    pairs = [(i, j) for i in range(len(points)) for j in data.getEdges(i)]
    if not pairs:
        return np.zeros((0, 2, 3))
    index = np.array(pairs)
    return np.stack([points[index[:, 0]], points[index[:, 1]]], axis=1)

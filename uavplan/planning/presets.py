"""Planner presets: every baseline and ablation of the paper is a configuration of one engine.

| preset                       | trees | sampler           | guidance | step  | after first path      |
|------------------------------|-------|-------------------|----------|-------|-----------------------|
| rrt-star                     | 1     | uniform           | none     | fixed | uniform               |
| bi-rrt-star (BR)             | 2     | uniform           | none     | fixed | uniform               |
| informed-rrt-star (IR)       | 1     | uniform           | none     | fixed | ellipsoid             |
| bi-informed-rrt-star (BIR)   | 2     | uniform           | none     | fixed | ellipsoid             |
| bd-informed-rrt-star         | 4     | uniform           | none     | fixed | ellipsoid             |
| bpd-informed-rrt-star        | 4     | partition-biased  | none     | fixed | ellipsoid + partition |
| bpd-apf-informed-rrt-star    | 4     | partition-biased  | APF      | fixed | ellipsoid + partition |
| baifr-unpruned               | 4     | partition-biased  | APF      | fuzzy | ellipsoid + partition |
| baifr-paper                  | 4     | partition-biased  | APF      | fuzzy | ellipsoid + partition |
| baifr-v1                     | 4     | partition-biased  | APF      | fuzzy | ellipsoid + partition |
| baifr (BPD-APF-Informed-FARRT*) | 4  | partition-biased  | APF      | fuzzy | ellipsoid + partition |

The baifr family prunes each path it finds by the triangle inequality (section 4.5, part of the
paper's algorithm: its flowchart, 4.6, ends in pruning) and keeps the pruned path as its
incumbent, so C_best, the first-path length and the returned path are the pruned ones.
``baifr-paper`` is sections 4.1-4.5 with the paper's parameters (eq. 9 and eq. 17 corrected).
``baifr-v1`` is the planner as tuned on envs/ (issue 9); ``baifr-unpruned`` is baifr-v1 without
pruning. ``baifr`` adds its deviations, each measured in docs/baifr.md, as the parts it
composes (``parts.py``: its target policy, growth order, joiner and refiner), and ``baifr-no-X``
swaps one part for one without that deviation, for ablations.

``ompl:<Planner>`` presets (RRTConnect, RRT, RRTstar, InformedRRTstar, SORRTstar, BITstar,
AORRTC; extra ``ompl``) run OMPL's planner of that name on the same problem instead of this
engine (``ompl_planner.py``), as the yardstick; uavplan's parameters do not apply to them.

Every length parameter defaults to a multiple of ``world.scale`` (10 in the paper's 10 m
cube), so the paper's values come out in its world and scale with any other.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from uavplan.errors import InputError
from uavplan.planning.ompl_planner import OMPL_PLANNERS, require_ompl
from uavplan.planning.ompl_planner import PREFIX as OMPL_PREFIX
from uavplan.planning.parts import (
    Alternate,
    Balanced,
    EagerTarget,
    Joiner,
    Refiner,
    TargetBackoff,
)

if TYPE_CHECKING:
    from uavplan.kinematics import KinematicLimits
    from uavplan.planning.fuzzy import FuzzyStepTable
    from uavplan.planning.parts import SamplerT, TargetPolicy
    from uavplan.planning.search import Strategy
    from uavplan.world import World

# The table of presets is read by `uavplan planners` and `--help`, which must start fast: the
# engine, its strategies and numpy are imported where a strategy is built, not here.


@dataclass(frozen=True)
class Preset:
    name: str
    summary: str
    trees: int
    partition: bool = False
    informed: bool = False
    apf: bool = False
    fuzzy: bool = False
    ompl: str | None = None  # an OMPL geometric planner's class instead of uavplan's engine
    # How the middle point is chosen (4.1): "paper" moves only a midpoint inside an obstacle;
    # "clearance" asks ΔPQ of every midpoint; "sight" picks among bisecting-plane candidates;
    # "sight-or-none" as "sight", but two trees when no candidate sees either end.
    middle: str = "clearance"
    # middle="sight*": the ΔPQ rule's point (marched out of the obstacles) is a candidate too;
    # else only a clear midpoint is.
    sight_march: bool = True
    # The engine's parts (parts.py); the joiner's deviations are on for the issue-9 design
    # (baifr-v1 and its ablations).
    targets: EagerTarget | TargetBackoff = EagerTarget()
    order: Alternate | Balanced = Alternate()
    joiner: Joiner = Joiner(straight_halves=True, release_middle=True)
    refiner: Refiner | None = None  # None: no pruning of the incumbents (4.5)
    long_links: int = 0  # X_new also tries links to this many nearest opposite nodes, any length


# The paper's parts: the target always steered at, strictly alternating trees, the halves
# chained through the middle point, each new path pruned (4.5).
PAPER_JOIN = Joiner()
PRUNE = Refiner()

# The bridge test (TargetBackoff.bridge): the share of a blocked tree's free points it draws,
# and its pairs' spread as a multiple of world.scale (1 m in the 10 m cube, about a window's
# width).
BRIDGE_SHARE = 0.75
BRIDGE_SIGMA = 0.1

# Balanced growth: a tree this many times the other's size gives the other its turn (tuning
# seeds 100-109: 1, 1.5 and 2 alike within noise; 1.5 kept).
BALANCE_RATIO = 1.5

# baifr's refiner, in steps: the dense prune's legs a quarter of a step, the taut pull's half a
# step, 8 sweeps a round, up to 8 rounds (what each choice was tuned on and is worth:
# docs/baifr.md, items 5 and 10).
BAIFR_REFINER = Refiner(dense_spacing=0.25, taut_sweeps=8, taut_spacing=0.5, taut_rounds=8)
BAIFR_TARGETS = TargetBackoff(uniform=True, blocked_uniform=True, guidance=True, bridge=True)


PRESETS: dict[str, Preset] = {
    p.name: p
    for p in (
        Preset("rrt-star", "RRT*: one tree, uniform sampling, fixed step", 1),
        Preset("bi-rrt-star", "Bi-RRT* (BR): two trees grown alternately, uniform sampling", 2),
        Preset(
            "informed-rrt-star",
            "Informed-RRT* (IR): one tree, ellipsoid sampling after the first path",
            1,
            informed=True,
        ),
        Preset(
            "bi-informed-rrt-star",
            "Bi-Informed-RRT* (BIR): two trees, ellipsoid sampling after the first path",
            2,
            informed=True,
        ),
        Preset(
            "bd-informed-rrt-star",
            "BD-Informed-RRT*: four trees through a middle point (section 4.1)",
            4,
            informed=True,
        ),
        Preset(
            "bpd-informed-rrt-star",
            "BPD-Informed-RRT*: four trees + partition-biased sampling (4.2)",
            4,
            partition=True,
            informed=True,
        ),
        Preset(
            "bpd-apf-informed-rrt-star",
            "BPD-APF-Informed-RRT*: four trees + partition sampling + APF guidance (4.3)",
            4,
            partition=True,
            informed=True,
            apf=True,
        ),
        Preset(
            "baifr-unpruned",
            "BAIFR without pruning its paths: four trees, partition, APF, fuzzy step (4.1-4.4)",
            4,
            partition=True,
            informed=True,
            apf=True,
            fuzzy=True,
        ),
        Preset(
            "baifr-v1",
            "baifr as tuned on envs/ (issue 9): baifr-paper + ΔPQ kept, straight halves, "
            "middle released",
            4,
            partition=True,
            informed=True,
            apf=True,
            fuzzy=True,
            refiner=PRUNE,
        ),
        Preset(
            "baifr-paper",
            "BPD-APF-Informed-FARRT* as the paper has it (4.1-4.5, eq. 9 and 17 corrected)",
            4,
            partition=True,
            informed=True,
            apf=True,
            fuzzy=True,
            middle="paper",
            joiner=PAPER_JOIN,
            refiner=PRUNE,
        ),
        Preset(
            "baifr",
            "BAIFR: baifr-paper + middle point in sight (else two trees), target and guidance "
            "backoff (uniform samples while blocked), long links, pruning with the legs cut, "
            "straight halves, balanced growth, middle released, refined paths pulled taut",
            4,
            partition=True,
            informed=True,
            apf=True,
            fuzzy=True,
            middle="sight-or-none",
            sight_march=False,
            targets=BAIFR_TARGETS,
            order=Balanced(BALANCE_RATIO),
            refiner=BAIFR_REFINER,
            long_links=4,
        ),
    )
}
PRESETS.update(
    (OMPL_PREFIX + p.name, Preset(OMPL_PREFIX + p.name, p.summary, 0, ompl=p.name))
    for p in OMPL_PLANNERS.values()
)

# Ablations: baifr with one of its deviations from baifr-paper switched off, to measure what
# each is worth (docs/baifr.md's list of deviations): each swaps one part of baifr's.
_BAIFR = PRESETS["baifr"]
_TARGETS, _JOINER, _REFINER = BAIFR_TARGETS, _BAIFR.joiner, BAIFR_REFINER
_ABLATIONS: dict[str, tuple[str, dict[str, Any]]] = {
    "sight": ("the middle point in sight (ΔPQ rule instead)", {"middle": "clearance"}),
    "drop": ("two trees when no middle point is in sight", {"middle": "sight"}),
    "backoff": ("target backoff", {"targets": EagerTarget()}),
    "bridge": (
        "bridge-test samples while blocked (uniform ones only)",
        {"targets": dataclasses.replace(_TARGETS, bridge=False)},
    ),
    "balance": ("balanced growth (the two trees strictly alternate)", {"order": Alternate()}),
    "blocked-uniform": (
        "uniform random points while target steps fail (eq. 7's regions)",
        {"targets": dataclasses.replace(_TARGETS, blocked_uniform=False)},
    ),
    "guidance-backoff": (
        "guidance backoff (APF always on)",
        {"targets": dataclasses.replace(_TARGETS, guidance=False)},
    ),
    "long": ("long links", {"long_links": 0}),
    "taut": (
        "pulling the refined paths taut",
        {"refiner": dataclasses.replace(_REFINER, taut_sweeps=0)},
    ),
    "uniform": (
        "uniform samples when backed off (eq. 7's instead)",
        {"targets": dataclasses.replace(_TARGETS, uniform=False)},
    ),
    "dense-prune": (
        "pruning with the legs cut",
        {"refiner": dataclasses.replace(_REFINER, dense_spacing=None)},
    ),
    "straight": (
        "straight halves",
        {"joiner": dataclasses.replace(_JOINER, straight_halves=False)},
    ),
    "release": (
        "the released middle point",
        {"joiner": dataclasses.replace(_JOINER, release_middle=False)},
    ),
}
# Tried and not kept in baifr (CHANGELOG.md: worth nothing measurable): links between any start-side
# and any goal-side tree.
PRESETS["baifr-cross"] = dataclasses.replace(
    _BAIFR,
    name="baifr-cross",
    summary="baifr + links between any start- and goal-side trees (T_s-T_g, T_s-T_m2, T_m1-T_g)",
    joiner=dataclasses.replace(_JOINER, cross_links=True),
)
for _key, (_what, _changes) in _ABLATIONS.items():
    _name = f"baifr-no-{_key}"
    PRESETS[_name] = dataclasses.replace(
        _BAIFR, name=_name, summary=f"ablation: baifr without {_what}", **_changes
    )

MAIN_PRESETS = ("baifr", "bi-rrt-star", "informed-rrt-star", "bi-informed-rrt-star", "rrt-star")


@dataclass(frozen=True)
class PlannerParameters:
    """The paper's parameters. Lengths in metres; ``None`` means "scaled to the world"
    (the multiple of world.scale in the comment, which gives the paper's value at scale 10)."""

    step: float | None = None  # 0.1: the baselines' fixed step, 1 m in the paper
    min_step: float | None = None  # 0.03: fuzzy step's lower clamp
    max_step: float | None = None  # 0.2: fuzzy step's upper clamp
    sensing_radius: float | None = None  # = max_step: ObsDensity's neighbourhood
    rewire_radius: float | None = None  # 0.4: r_max of the RRT* neighbourhood, every preset
    r1: float | None = None  # 0.2: centre-cylinder radius while searching (2 m)
    p1: float = 0.7  # eq. 7: probability of the centre region
    p2: float = 0.3  # eq. 7: probability of a random point (else the target)
    p2_optimising: float | None = None  # P2 after the first path (None: the same as p2)
    radius_coefficient: float = 0.5  # λ: centre-cylinder radius λ·r2 while optimising
    k_att: float = 0.2
    k_rep: float = 0.06
    eta: float = 0.7
    influence: float | None = None  # 0.1: ρ0, the obstacles' influence distance
    exponent: int = 2  # t, the improved repulsion's adjustment factor
    max_guidance: float | None = None  # 0.2: cap on the APF shift of a sample
    middle_clearance: float | None = None  # 0.02: ΔPQ, the middle point's clearance
    max_yaw_deg: float = 90.0  # ψ_max (π/2 in the paper)
    max_climb_deg: float = 90.0  # θ_max (π/2 in the paper)
    max_descent_deg: float = 90.0
    # Single-tree presets: probability of sampling the goal itself until it is reached
    # (OMPL's default goal bias; 0 is the paper's reading, uniform sampling only).
    goal_bias: float = 0.05

    def resolved(self, world: World) -> PlannerParameters:
        """A copy with every scaled default filled in for ``world``."""
        s = world.scale
        max_step = self.max_step if self.max_step is not None else 0.2 * s
        filled = {
            "step": 0.1 * s,
            "min_step": 0.03 * s,
            "max_step": max_step,
            "sensing_radius": max_step,
            "rewire_radius": 0.4 * s,
            "r1": 0.2 * s,
            "influence": 0.1 * s,
            "max_guidance": 0.2 * s,
            "middle_clearance": 0.02 * s,
        }
        missing = {k: v for k, v in filled.items() if getattr(self, k) is None}
        resolved = dataclasses.replace(self, **missing) if missing else self
        for low, high in ORDERED_PARAMETERS:
            if getattr(resolved, low) > getattr(resolved, high):
                given = [name for name in (low, high) if getattr(self, name) is not None]
                raise InputError(
                    f"--param: {low} ({getattr(resolved, low):g} m) must not exceed {high} "
                    f"({getattr(resolved, high):g} m{'' if high in given else ', its default in this world'})"
                )
        return resolved

    @property
    def limits(self) -> KinematicLimits:
        from uavplan.kinematics import KinematicLimits

        return KinematicLimits(self.max_yaw_deg, self.max_climb_deg, self.max_descent_deg)


_PROBABILITIES = {"p1", "p2", "p2_optimising", "radius_coefficient", "goal_bias"}
# Parameters that must come in order (low <= high), checked like single ones.
ORDERED_PARAMETERS = (("min_step", "max_step"),)
_ANGLES = {"max_yaw_deg", "max_climb_deg", "max_descent_deg"}


def parameters_from_mapping(values: dict[str, Any], source: str) -> PlannerParameters:
    """Validated parameters from ``{name: number}`` (CLI ``--param`` or a YAML file)."""
    known = {f.name: f for f in dataclasses.fields(PlannerParameters)}
    chosen: dict[str, Any] = {}
    for name, value in values.items():
        key = name.replace("-", "_")
        if key not in known:
            raise InputError(
                f"{source}: {name}: unknown planner parameter (known: {', '.join(sorted(known))})"
            )
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{source}: {name}: must be a number, got {value!r}")
        number = float(value)
        if not number == number or number in (float("inf"), float("-inf")):
            raise InputError(f"{source}: {name}: must be finite, got {value}")
        if key in _PROBABILITIES and not 0.0 <= number <= 1.0:
            raise InputError(f"{source}: {name}: must lie in [0, 1], got {number:g}")
        elif key in _ANGLES and not 0.0 < number <= 180.0:
            raise InputError(f"{source}: {name}: must lie in (0, 180] degrees, got {number:g}")
        elif key == "exponent":
            if number < 1 or number != int(number):
                raise InputError(f"{source}: {name}: must be a positive integer, got {value}")
            number = int(number)
        elif key not in _PROBABILITIES and key not in _ANGLES and number < 0:
            raise InputError(f"{source}: {name}: must be >= 0, got {number:g}")
        elif key in {"step", "max_step", "rewire_radius", "sensing_radius"} and number == 0:
            raise InputError(f"{source}: {name}: must be > 0")
        chosen[key] = number
    for low, high in ORDERED_PARAMETERS:
        if low in chosen and high in chosen and chosen[low] > chosen[high]:
            raise InputError(
                f"{source}: {low} ({chosen[low]:g}) must not exceed {high} ({chosen[high]:g})"
            )
    return PlannerParameters(**chosen)


def get_preset(name: str) -> Preset:
    """The preset called ``name``; an OMPL preset needs the ``ompl`` extra installed."""
    try:
        preset = PRESETS[name]
    except KeyError:
        raise InputError(
            f"--planner: unknown planner {name!r} (known: {', '.join(PRESETS)})"
        ) from None
    if preset.ompl is not None:
        require_ompl(name)
    return preset


def build_strategy(
    preset: Preset, params: PlannerParameters, world: World, fuzzy_table: FuzzyStepTable | None
) -> Strategy:
    """The strategy objects for ``preset`` with resolved ``params``."""
    from uavplan.planning.guidance import APFGuidance, Guidance, NoGuidance
    from uavplan.planning.samplers import PartitionSampler, UniformSampler
    from uavplan.planning.search import Strategy
    from uavplan.planning.steps import FixedStep, FuzzyStep, Step

    p = params.resolved(world)
    guidance: Guidance = (
        APFGuidance(
            k_att=p.k_att,
            k_rep=p.k_rep,
            eta=p.eta,
            influence=p.influence,
            exponent=p.exponent,
            unit=world.scale / 10.0,
            max_shift=p.max_guidance,
        )
        if preset.apf
        else NoGuidance()
    )
    step: Step
    if preset.fuzzy:
        if fuzzy_table is None:
            raise ValueError("the fuzzy step needs its table")
        step = FuzzyStep(
            table=fuzzy_table,
            min_length=p.min_step,
            max_length=p.max_step,
            sensing_radius=p.sensing_radius,
        )
    else:
        step = FixedStep(length=p.step)
    refiner = None if preset.refiner is None else preset.refiner.resolved(p.step)

    def compose(sampler: SamplerT, targets: TargetPolicy[SamplerT]) -> Strategy[SamplerT]:
        return Strategy(
            trees=preset.trees,
            sampler=sampler,
            guidance=guidance,
            step=step,
            rewire_radius=p.rewire_radius,
            limits=p.limits,
            targets=targets,
            order=preset.order,
            joiner=preset.joiner,
            refiner=refiner,
            long_links=preset.long_links,
        )

    if preset.partition:
        partition = PartitionSampler(
            p1=p.p1,
            p2=p.p2,
            r1=p.r1,
            radius_coefficient=p.radius_coefficient,
            informed=preset.informed,
            p2_optimising=p.p2_optimising,
            # The share of bridge-test points when the target policy offers some (bridge).
            bridge_share=BRIDGE_SHARE,
            bridge_sigma=BRIDGE_SIGMA * world.scale,
        )
        return compose(partition, preset.targets)
    # The target backoff draws free points, which only the partition sampler offers.
    if not isinstance(preset.targets, EagerTarget):
        raise ValueError(f"{preset.name}: a target backoff needs the partition sampler")
    # The goal bias is the single-tree planners' (OMPL's RRT*): two trees grow toward each
    # other already.
    bias = p.goal_bias if preset.trees == 1 else 0.0
    uniform = UniformSampler(informed=preset.informed, goal_bias=bias)
    return compose(uniform, preset.targets)

"""The parts a preset composes the engine from, besides its sampler, guidance and step.

- a **target policy**: what a tree does with its target (the opposite root) when eq. 7 draws
  it: ``EagerTarget`` (the paper: always steer at it) or ``TargetBackoff`` (give way while the
  way there is blocked);
- a **growth order**: which tree of a pair grows next: ``Alternate`` or ``Balanced``;
- a **joiner**: how the four-tree search's two halves become one path (``Joiner``; run by
  ``join.Join``);
- a **refiner**: how the trees' best path becomes the incumbent (``Refiner``; run by
  ``refine.Incumbent``), or none.

An ablation swaps one part. These are values the preset table holds, so this module imports
no numpy (``uavplan planners`` and ``--help`` read the table and must start fast); the parts
that act on arrays are run by the engine's own modules.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, TypeVar

if TYPE_CHECKING:
    import numpy as np

    from uavplan.planning.pair import SearchPair
    from uavplan.planning.samplers import BackoffSampler, Sample, Sampler
    from uavplan.planning.tree import Tree

# A target policy needs its sampler to offer what it calls: EagerTarget any Sampler,
# TargetBackoff a BackoffSampler (Strategy pairs them, so the composition type-checks).
SamplerT = TypeVar("SamplerT", bound="Sampler", contravariant=True)

# Nodes a tree holds before its blocked samples may come from the bridge test (bridge).
BRIDGE_MIN_NODES = 20
# Balanced growth: a larger tree gives its turn away only while the other has had fewer than
# this many turns in a row, so it still grows once in every few turns.
BALANCE_RUN = 3


class TargetPolicy(Protocol[SamplerT]):
    """What a tree does with its target: X_rand, whether guidance applies, the failed steps."""

    def draw(
        self,
        sampler: SamplerT,
        rng: np.random.Generator,
        pair: SearchPair,
        tree: Tree,
        target: np.ndarray,
        pool: list[Sample],
    ) -> tuple[Sample, int | None]:
        """X_rand for ``tree`` of ``pair`` growing toward ``target`` (3,), and the node to
        steer from when X_rand is the target and the policy already found it (None: the node
        nearest to X_guided). ``pool``: the run's unused bridge-test points."""
        ...

    def guides(self, tree: Tree) -> bool:
        """May guidance bend ``tree``'s random points now?"""
        ...

    def step_done(self, tree: Tree, added: bool) -> None:
        """``tree``'s step toward its target added a node (``added``) or failed."""
        ...


@dataclass(frozen=True)
class EagerTarget:
    """Eq. 7 as the paper has it: a drawn target is always steered at, guidance always on."""

    def draw(self, sampler: Sampler, rng, pair, tree, target, pool):
        return sampler.sample(rng, pair, target), None

    def guides(self, tree: Tree) -> bool:
        return True

    def step_done(self, tree: Tree, added: bool) -> None:
        pass


@dataclass(frozen=True)
class TargetBackoff:
    """The target gives way while steps toward it fail (``Tree.target_failures`` in a row).

    Eq. 7 aims 1 − P2 of the samples at the target. Where the way there is blocked (a wall, a
    building) those samples are wasted, so the target's share halves with every step toward it
    that failed in a row, and the target gives way at once when the step from the tree's node
    nearest to it is already known to fail. A target that gives way becomes a free random point
    (uniform over the bounds with ``uniform``, else eq. 7's regions). While blocked:

    - ``blocked_uniform``: every random point is uniform: eq. 7's centre region lies around the
      line to the target, so its points heap up in front of the obstacle like the target's own
      (eq. 7's choice of region is still drawn);
    - ``guidance`` (guidance backoff): random points are left unguided: eq. 10 pulls them toward
      the target, heaping them against the obstacle in between, and the repulsion pushes them
      away from the gaps in it;
    - ``bridge``: once the tree holds ``BRIDGE_MIN_NODES``, a share of its free points come from
      the bridge test (a search that joins within a few dozen samples, as on streets and in
      forests, has no narrow passage worth the test's cost).
    """

    uniform: bool = True
    blocked_uniform: bool = True
    guidance: bool = True
    bridge: bool = True

    def draw(self, sampler: BackoffSampler, rng, pair, tree, target, pool):
        if self.blocked_uniform and tree.target_failures:
            drawn = sampler.sample(rng, pair, target, uniform=True, bridge=self._pool(tree, pool))
        else:
            drawn = sampler.sample(rng, pair, target)
        if not drawn.is_target:
            return drawn, None
        # The node nearest to the target: a target sample that stands steers from it.
        nearest = tree.nearest(target)
        if not self._gives_way(rng, tree, nearest):
            return drawn, nearest
        return sampler.free_sample(rng, pair, self.uniform, self._pool(tree, pool)), None

    def _gives_way(self, rng: np.random.Generator, tree: Tree, nearest: int) -> bool:
        """Should the drawn target give way to a free random point? ``nearest``: the tree's
        node nearest to the target."""
        if nearest in tree.blocked_toward_target:
            return True
        failures = tree.target_failures
        return failures > 0 and rng.random() >= 0.5**failures

    def _pool(self, tree: Tree, pool: list[Sample]) -> list[Sample] | None:
        """The bridge-test points for a blocked ``tree``'s free samples, or None."""
        if self.bridge and tree.size >= BRIDGE_MIN_NODES and tree.target_failures:
            return pool
        return None

    def guides(self, tree: Tree) -> bool:
        return not (self.guidance and tree.target_failures)

    def step_done(self, tree: Tree, added: bool) -> None:
        tree.target_failures = 0 if added else tree.target_failures + 1


class GrowthOrder(Protocol):
    """Which tree of a pair grows on a turn, while the search has no path yet."""

    def side(self, sizes: tuple[int, int], side: int, run_of: tuple[int, int]) -> int:
        """The side to grow on ``side``'s turn, with the pair's trees of ``sizes`` nodes;
        ``run_of``: the last grown side and its turns in a row."""
        ...


@dataclass(frozen=True)
class Alternate:
    """The two trees of a pair strictly alternate (the paper)."""

    def side(self, sizes: tuple[int, int], side: int, run_of: tuple[int, int]) -> int:
        return side


@dataclass(frozen=True)
class Balanced:
    """A tree more than ``ratio`` times the other's size gives the other its turn, as balanced
    bidirectional RRTs extend the smaller tree: a tree that is boxed in (its steps fail, so it
    stays small) gets more of the samples instead of the open tree growing on alone. Not while
    the other has had ``BALANCE_RUN`` turns in a row, so a tree that cannot grow never starves
    the other (in a steady state the smaller tree takes three turns of every four)."""

    ratio: float

    def side(self, sizes: tuple[int, int], side: int, run_of: tuple[int, int]) -> int:
        other = 1 - side
        if sizes[side] > self.ratio * sizes[other] and not (
            run_of[0] == other and run_of[1] >= BALANCE_RUN
        ):
            return other
        return side


@dataclass(frozen=True)
class Joiner:
    """How the four-tree search's halves (T_s-T_m1, T_m2-T_g) make a path, beyond the paper's
    chain through the middle point (deviations measured in docs/baifr.md; none act on one pair):

    - ``straight_halves``: a half whose roots see each other is one straight link, before any
      sample;
    - ``release_middle``: after the first path, T_s and T_g optimise as one start-goal pair,
      without the middle point;
    - ``cross_links``: a link between any start-side and goal-side tree is a path.
    """

    straight_halves: bool = False
    release_middle: bool = False
    cross_links: bool = False


@dataclass(frozen=True)
class Refiner:
    """The trees' new best paths pruned by the triangle inequality (section 4.5) into the
    incumbent, and optionally:

    - ``dense_spacing``: pruned again with the legs cut to this (corners cut part-way);
    - ``taut_sweeps``: after the first path, each path offered pulled taut by this many sweeps
      a round, its legs cut to ``taut_spacing`` first and pruned after, for up to
      ``taut_rounds`` rounds (``refine.Incumbent._taut``).

    Spacings are in steps (the ``step`` parameter) until ``resolved`` gives the step's length.
    """

    dense_spacing: float | None = None
    taut_sweeps: int = 0
    taut_spacing: float = 0.5
    taut_rounds: int = 1
    step: float | None = None  # metres per step; None: not resolved yet

    def resolved(self, step: float) -> Refiner:
        return dataclasses.replace(self, step=step)

    @property
    def dense_m(self) -> float | None:
        return None if self.dense_spacing is None else self.dense_spacing * self._step

    @property
    def taut_m(self) -> float:
        return self.taut_spacing * self._step

    @property
    def _step(self) -> float:
        if self.step is None:
            raise ValueError("the refiner's spacings need the step: call resolved(step)")
        return self.step

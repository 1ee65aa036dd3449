"""baifr's own mechanisms (its deviations from baifr-paper) by property over seeds and kinds:
the middle point in sight (else two trees), target and guidance backoff, long links, pruning
with the legs cut, and baifr-cross's links between any start-side and goal-side tree."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest
from support import dense_path_clearance, random_world

from uavplan.geometry import segment_free, signed_distance
from uavplan.kinematics import KinematicLimits, pitch_angles, turn_angles
from uavplan.planning.middle import choose_middle_in_sight, choose_middle_point
from uavplan.planning.pair import SearchPair
from uavplan.planning.parts import BALANCE_RUN, BRIDGE_MIN_NODES, EagerTarget, TargetBackoff
from uavplan.planning.planner import Setup, plan
from uavplan.planning.presets import PRESETS, PlannerParameters, Preset, build_strategy, get_preset
from uavplan.planning.problem import Budget
from uavplan.planning.samplers import PartitionSampler
from uavplan.planning.search import Search
from uavplan.world import world_from_data
from uavplan.worldgen import generate_world

SETUP = Setup.for_preset(get_preset("baifr"))
CROSS = get_preset("baifr-cross")
FIRST = Budget(4000, 20.0, first_solution=True)


def check_path(world, path):
    assert np.array_equal(path[0], world.start) and np.array_equal(path[-1], world.goal)
    assert dense_path_clearance(world, path) >= -1e-9


def four_tree_search(world, params, seed, middle):
    """A baifr-cross Search over the two halves through ``middle``, not yet run."""
    strategy = build_strategy(CROSS, params, world, SETUP.fuzzy_table)
    pairs = [
        SearchPair(world, world.start, middle, ("T_s", "T_m1")),
        SearchPair(world, middle, world.goal, ("T_m2", "T_g")),
    ]
    return Search(world, strategy, pairs, np.random.default_rng(seed))


def wall_world(seed: int):
    """A 0.4 m wall across the 10 m cube with one 1 m window off the start-goal line."""
    rng = np.random.default_rng(seed)
    y, z = rng.uniform(6.5, 8.5), rng.uniform(6.5, 8.5)
    x0, x1 = 4.8, 5.2
    walls = [
        ([x0, 0, 0], [x1, y - 0.5, 10]),
        ([x0, y + 0.5, 0], [x1, 10, 10]),
        ([x0, y - 0.5, 0], [x1, y + 0.5, z - 0.5]),
        ([x0, y - 0.5, z + 0.5], [x1, y + 0.5, 10]),
    ]
    return world_from_data(
        {
            "bounds": {"min": [0, 0, 0], "max": [10, 10, 10]},
            "start": [0, 0, 2],
            "goal": [10, 10, 5],
            "obstacles": [{"box": {"min": low, "max": high}} for low, high in walls],
        }
    )


@pytest.mark.parametrize("kind", ["paper", "clutter", "overhang", "wall"])
def test_cross_links_give_dense_checked_paths(kind):
    # Wall worlds: 8, for at least one path over a cross pair (1 of 8 joins there, measured).
    seeds = range(8 if kind == "wall" else 4)
    worlds = [wall_world(s) if kind == "wall" else generate_world(kind, s).world for s in seeds]
    solved, crossed = _cross_link_paths(worlds)
    assert solved >= 3
    if kind == "wall":
        assert crossed >= 1  # the cross pairs do make paths (not only the paper's two halves)


def _cross_link_paths(worlds) -> tuple[int, int]:
    # Whichever pair of trees joined, the path is collision-free by the independent dense
    # check, runs exactly from start to goal, and keeps the limits on every tree edge and link.
    params = PlannerParameters(max_yaw_deg=75.0, max_climb_deg=40.0, max_descent_deg=40.0)
    solved = crossed = 0
    for seed, world in enumerate(worlds):
        middle, _ = choose_middle_point(world, 0.02 * world.scale)
        if middle is None:
            continue
        search = four_tree_search(world, params, seed, middle)
        search.run(FIRST, time.perf_counter())
        if not search.solved:
            continue  # (a hard passage under tight limits may need more than the budget)
        solved += 1
        path = search.join.tree_path()
        check_path(world, path)
        pitch = pitch_angles(path[:-1], path[1:])
        assert np.abs(pitch).max() <= 40.0 + 1e-6
        # Every turn, the join at the middle point included.
        assert turn_angles(path[:-2], path[1:-1], path[2:]).max(initial=0.0) <= 75.0 + 1e-6
        join = search.join
        direct = join.direct.link_cost < join.chained_cost
        chain = join.chain()[1]
        crossed += direct or any(pair is not leg[0] for (pair, _), leg in zip(chain, join.legs))
    return solved, crossed


def test_cross_halves_need_equal_climb_and_descent_limits():
    # A middle tree flown the other way turns its climbs into descents: with unequal limits only
    # T_s-T_g is added, and the pitch limits still hold on the path.
    params = PlannerParameters(max_climb_deg=35.0, max_descent_deg=20.0)
    world = random_world(np.random.default_rng(5), margin=0.1)
    middle, _ = choose_middle_point(world, 0.2)
    search = four_tree_search(world, params, 0, middle)
    assert [len(leg) for leg in search.join.legs] == [1, 1] and search.join.direct is not None
    for seed in range(6):
        result, _ = plan(world, CROSS, params, FIRST, seed, SETUP)
        if not result.solved:
            continue
        pitch = pitch_angles(result.path[:-1], result.path[1:])
        assert pitch.max() <= 35.0 + 1e-6 and -pitch.min() <= 20.0 + 1e-6
        check_path(world, result.path)


@pytest.mark.parametrize("kind", ["paper", "clutter", "passage", "city", "forest", "overhang"])
def test_middle_in_sight_keeps_clearance_and_sees_what_it_says(kind):
    limits = KinematicLimits()
    for seed in range(3):
        world = generate_world(kind, seed).world
        clearance = 0.02 * world.scale
        middle, note = choose_middle_in_sight(world, clearance, limits)
        if middle is None:
            continue
        assert world.contains(middle[None])[0]
        assert (
            signed_distance(world, middle[None])[0] >= world.margin + clearance - 1e-6 * world.scale
        )
        # Within the bisecting plane of start-goal.
        axis = world.goal - world.start
        assert abs(np.dot(middle - 0.5 * (world.start + world.goal), axis)) <= 1e-6 * axis @ axis
        if "the start and the goal" in note:
            assert segment_free(world, world.start, middle)
            assert segment_free(world, middle, world.goal)


def test_a_middle_point_in_sight_of_both_ends_is_a_path_with_no_sample():
    solved_at_once = 0
    for seed in range(6):
        world = generate_world("paper", seed).world
        result, _ = plan(world, get_preset("baifr"), PlannerParameters(), FIRST, seed, SETUP)
        check_path(world, result.path)
        if result.first_solution.samples == 0:
            solved_at_once += 1
            assert len(result.path) <= 3
    assert solved_at_once >= 1


def test_free_sample_is_never_the_target():
    world = generate_world("paper", 0).world
    pair = SearchPair(world, world.start, world.goal, ("a", "b"))
    sampler = PartitionSampler(0.7, 0.0, r1=2.0, radius_coefficient=0.5)  # P2 = 0: all targets
    rng = np.random.default_rng(0)
    assert all(sampler.sample(rng, pair, pair.root_b).is_target for _ in range(50))
    for _ in range(200):
        point, is_target, _ = sampler.free_sample(rng, pair)
        assert not is_target and world.contains(point[None])[0]


def test_target_backoff_gives_way_while_steps_toward_the_target_fail():
    # A wall across the line: every step from the root toward the target is blocked, so after
    # the first failure the target gives way to free samples (the tree grows instead of idling:
    # over 6 seeds T_s holds 86 nodes after 200 samples with the backoff, 50 without, measured).
    world = generate_world("passage", 1).world
    middle, _ = choose_middle_point(world, 0.02 * world.scale)
    grown = {}
    for backoff in (True, False):
        sizes = []
        for seed in range(6):
            search = four_tree_search(world, PlannerParameters(), seed, middle)
            # Without bridge points (drawn toward the window, which this tree may not reach).
            targets = TargetBackoff(bridge=False) if backoff else EagerTarget()
            search.strategy = dataclasses.replace(search.strategy, targets=targets)
            search.run(Budget(200, 20.0), time.perf_counter())
            sizes.append(search.pairs[0].trees[0].size)
        grown[backoff] = sum(sizes)
    assert grown[True] >= 70 and grown[True] > 1.3 * grown[False]
    # The known-blocked nearest node always gives way.
    tree = search.pairs[0].trees[0]
    nearest = tree.nearest(search.pairs[0].root_b)
    tree.blocked_toward_target.add(nearest)
    assert TargetBackoff()._gives_way(search.rng, tree, nearest)


@pytest.mark.parametrize("kind", ["paper", "forest", "overhang"])
def test_pruning_with_the_legs_cut_is_never_longer_and_stays_clear(kind):
    # Pruning draws no random number: to the first path both grow the same trees, and cutting
    # the legs before pruning only ever shortens it, over segments the dense check accepts.
    plain = get_preset("baifr-no-dense-prune")
    shorter = 0
    for seed in range(4):
        world = generate_world(kind, seed).world
        cut, _ = plan(world, get_preset("baifr"), PlannerParameters(), FIRST, seed, SETUP)
        whole, _ = plan(world, plain, PlannerParameters(), FIRST, seed, SETUP)
        assert cut.samples == whole.samples
        assert cut.length_m <= whole.length_m + 1e-9
        shorter += cut.length_m < whole.length_m - 1e-6
        check_path(world, cut.path)
    assert shorter >= 1


def test_baifr_plans_with_two_trees_when_no_candidate_sees_an_end():
    dropped = 0
    for seed in range(3):
        world = generate_world("forest", seed).world
        result, _ = plan(world, get_preset("baifr"), PlannerParameters(), FIRST, seed, SETUP)
        check_path(world, result.path)
        if result.middle is None:
            dropped += 1
            assert any("two trees" in note for note in result.notes)
            assert {name for name, _ in result.trees} == {"T_s", "T_g"}
    assert dropped >= 1


def _links(pair):
    """(L, 2, 3) every link of ``pair`` as (end in tree a, end in tree b)."""
    count = pair.link_count
    tree_a, tree_b = pair.trees
    return np.stack(
        [tree_a.positions[pair._link_a[:count]], tree_b.positions[pair._link_b[:count]]], axis=1
    )


@pytest.mark.parametrize("kind", ["city", "forest", "passage", "overhang"])
def test_long_links_are_free_by_the_dense_check_and_reach_past_the_step(kind):
    # Links to the opposite tree's nearest nodes at any range: each one the engine kept is
    # collision-free by the independent dense check, and some are longer than the connect
    # distance (so the mechanism, not the short links, made them).
    params = PlannerParameters()
    preset = get_preset("baifr")
    long_seen = 0
    for seed in range(3):
        world = generate_world(kind, 20 + seed).world
        strategy = build_strategy(preset, params, world, SETUP.fuzzy_table)
        pair = SearchPair(world, world.start, world.goal, ("T_s", "T_g"))
        search = Search(world, strategy, [pair], np.random.default_rng(seed))
        search.run(Budget(300, 20.0), time.perf_counter())
        links = _links(pair)
        lengths = np.linalg.norm(links[:, 1] - links[:, 0], axis=1)
        # Every long link and up to 20 others, sampled at 2e-4 of the world's scale.
        beyond = lengths > search.connect_distance + 1e-9
        others = np.random.default_rng(seed).permutation(np.flatnonzero(~beyond))[:20]
        for a, b in links[np.concatenate([np.flatnonzero(beyond), others])]:
            spacing = 2e-4 * world.scale
            assert dense_path_clearance(world, np.vstack([a, b]), spacing) >= -1e-9
        long_seen += int((lengths > search.connect_distance + 1e-9).sum())
        if search.solved:
            check_path(world, search.best_path())
    assert long_seen >= 1


def test_no_long_links_without_the_mechanism():
    world = generate_world("city", 20).world
    strategy = build_strategy(
        get_preset("baifr-no-long"), PlannerParameters(), world, SETUP.fuzzy_table
    )
    pair = SearchPair(world, world.start, world.goal, ("T_s", "T_g"))
    search = Search(world, strategy, [pair], np.random.default_rng(0))
    search.run(Budget(300, 20.0), time.perf_counter())
    lengths = np.linalg.norm(np.diff(_links(pair), axis=1)[:, 0], axis=1)
    assert (lengths <= search.connect_distance + 1e-9).all()


class _CountingGuidance:
    """APF guidance that counts its calls."""

    def __init__(self, inner):
        self.inner, self.calls = inner, 0

    def guide(self, world, point, target, distances=None):
        self.calls += 1
        return self.inner.guide(world, point, target, distances)


def _pair_search(world, preset: str, seed: int, part: str | None = None, wrapper=None):
    """A two-tree Search (T_s, T_g) of ``preset`` over ``world``, not yet run, and its pair;
    with ``part``, the strategy's part of that name is ``wrapper(part)`` (to count or record
    it), returned third."""
    strategy = build_strategy(get_preset(preset), PlannerParameters(), world, SETUP.fuzzy_table)
    wrapped = None
    if part is not None:
        wrapped = wrapper(getattr(strategy, part))
        strategy = dataclasses.replace(strategy, **{part: wrapped})
    pair = SearchPair(world, world.start, world.goal, ("T_s", "T_g"))
    return Search(world, strategy, [pair], np.random.default_rng(seed)), pair, wrapped


@pytest.mark.parametrize("backoff", [True, False])
def test_guidance_backs_off_while_steps_toward_the_target_fail(backoff):
    # Through a wall (every target step fails at first), APF guidance is applied only while
    # the growing tree's last target step succeeded; without the backoff it is applied anyway.
    preset = "baifr" if backoff else "baifr-no-guidance-backoff"
    search, pair, counting = _pair_search(wall_world(3), preset, 1, "guidance", _CountingGuidance)
    grown = []
    for _ in range(300):
        failed = pair.trees[len(grown) % 2].target_failures > 0
        before = counting.calls
        search.grow(pair, len(grown) % 2)
        grown.append((failed, counting.calls > before))
    guided_while_failing = sum(1 for failed, guided in grown if failed and guided)
    failing = sum(1 for failed, _ in grown if failed)
    assert failing >= 20  # the wall makes target steps fail
    if backoff:
        assert guided_while_failing == 0
        assert any(guided for _, guided in grown)  # guidance still acts when the way is open
    else:
        assert guided_while_failing >= 5


@pytest.mark.parametrize("kind", ["city", "forest", "overhang"])
def test_refined_paths_pulled_taut_stay_clear_and_flyable_and_leave_the_first_path(kind):
    # Pulling taut acts only once the first path is found: to it both runs are the same; the
    # final path is collision-free by the dense check and within the kinematic limits.
    params = PlannerParameters(max_yaw_deg=60.0, max_climb_deg=45.0, max_descent_deg=45.0)
    plain = get_preset("baifr-no-taut")
    budget = Budget(400, 20.0)
    solved = 0
    for seed in range(3):
        world = generate_world(kind, 30 + seed).world
        taut, _ = plan(world, get_preset("baifr"), params, budget, seed, SETUP)
        loose, _ = plan(world, plain, params, budget, seed, SETUP)
        first, other = taut.first_solution, loose.first_solution
        if first is None:  # tight limits: 400 samples may not do (then neither run solves)
            assert other is None
            continue
        solved += 1
        assert (first.samples, first.length_m) == (other.samples, other.length_m)
        check_path(world, taut.path)
        assert np.abs(pitch_angles(taut.path[:-1], taut.path[1:])).max() <= 45.0 + 1e-6
        assert turn_angles(taut.path[:-2], taut.path[1:-1], taut.path[2:]).max(initial=0.0) <= (
            60.0 + 1e-6
        )
    assert solved >= 2


class _RecordingSampler:
    """The real sampler, recording which draws were a target and which free samples uniform."""

    def __init__(self, inner):
        self.inner = inner
        self.draws: list[str] = []
        self.bridge_offered: list[bool] = []  # per free sample: was the bridge pool offered?

    def sample(self, rng, pair, target, uniform=False, bridge=None):
        if uniform:
            drawn = self.inner.sample(rng, pair, target, uniform=True, bridge=bridge)
        else:
            drawn = self.inner.sample(rng, pair, target)
        self.draws.append("target" if drawn.is_target else ("uniform" if uniform else "region"))
        self.bridge_offered.append(bridge is not None)
        return drawn

    def free_sample(self, rng, pair, uniform=False, bridge=None):
        self.draws.append("uniform" if uniform else "region-free")
        self.bridge_offered.append(bridge is not None)
        return self.inner.free_sample(rng, pair, uniform, bridge)


@pytest.mark.parametrize("blocked_uniform", [True, False])
def test_random_points_are_uniform_while_steps_toward_the_target_fail(blocked_uniform):
    # Through a wall: a random point drawn while the tree's last target step failed is uniform
    # (not from eq. 7's regions), and only then.
    preset = "baifr" if blocked_uniform else "baifr-no-blocked-uniform"
    search, pair, recording = _pair_search(wall_world(4), preset, 2, "sampler", _RecordingSampler)
    replaced = kept = open_kept = 0
    for step in range(300):
        failed = pair.trees[step % 2].target_failures > 0
        before = len(recording.draws)
        search.grow(pair, step % 2)
        drawn = recording.draws[before]  # eq. 7's draw (a backed-off target draws again)
        if drawn == "target":
            continue
        if failed:
            replaced += drawn == "uniform"
            kept += drawn == "region"
        else:
            open_kept += drawn == "region"
            assert drawn == "region"
    if blocked_uniform:
        assert replaced >= 10 and kept == 0
    else:
        assert replaced == 0 and kept >= 10
    assert open_kept >= 1  # with the way open, eq. 7's regions stand


@pytest.mark.parametrize("preset", ["baifr", "baifr-no-bridge"])
def test_bridge_points_are_offered_only_to_blocked_trees_that_have_grown(preset):
    # Through a wall: the bridge pool is offered to a free sample only while the tree's target
    # step has failed and the tree holds BRIDGE_MIN_NODES nodes; never without the deviation.
    search, pair, recording = _pair_search(wall_world(5), preset, 3, "sampler", _RecordingSampler)
    offered_grown = offered_small = withheld_grown = 0
    for step in range(600):
        tree = pair.trees[step % 2]
        blocked, grown = tree.target_failures > 0, tree.size >= BRIDGE_MIN_NODES
        before = len(recording.bridge_offered)
        search.grow(pair, step % 2)
        for offered in recording.bridge_offered[before:]:
            offered_grown += offered and blocked and grown
            offered_small += offered and not (blocked and grown)
            withheld_grown += not offered and blocked and grown
    assert offered_small == 0
    if preset == "baifr":
        assert offered_grown >= 10 and withheld_grown == 0
    else:
        assert offered_grown == 0 and withheld_grown >= 10


def _grown_sides(world, preset: str, seed: int, samples: int) -> list[tuple[int, int, int]]:
    """(side grown, its tree's size, the other's size) at every turn of a two-tree ``preset``
    Search (T_s, T_g) over ``world`` until its first path or ``samples``."""
    search, _, _ = _pair_search(world, preset, seed)
    turns = []
    grow = search.grow

    def recording(grown_pair, side):
        trees = grown_pair.trees
        turns.append((side, trees[side].size, trees[1 - side].size))
        grow(grown_pair, side)

    search.grow = recording
    search.run(Budget(samples, 20.0, first_solution=True), time.perf_counter())
    return turns


def _runs(sides: list[int]) -> list[tuple[int, int]]:
    """(side, length) of each run of equal consecutive sides."""
    runs: list[tuple[int, int]] = []
    for side in sides:
        if runs and runs[-1][0] == side:
            runs[-1] = (side, runs[-1][1] + 1)
        else:
            runs.append((side, 1))
    return runs


@pytest.mark.parametrize("kind", ["passage", "forest", "overhang"])
def test_balanced_growth_gives_the_smaller_tree_its_turns_without_starving_the_larger(kind):
    # With balanced growth, a tree more than 1.5 times the other's size grows only after the
    # other has had BALANCE_RUN turns in a row, and no tree grows more than BALANCE_RUN + 1
    # turns in a row: so where one tree is that much larger, the smaller takes most turns (3
    # of 4 in a steady state). Without it the two trees strictly alternate.
    balanced_smaller = balanced_differ = 0
    for seed in range(8):
        world = generate_world(kind, 40 + seed).world
        turns = _grown_sides(world, "baifr", seed, 400)
        sides = [side for side, _, _ in turns]
        for index, (side, size, other) in enumerate(turns):
            if size > 1.5 * other:
                before = sides[max(0, index - BALANCE_RUN) : index]
                assert before == [1 - side] * BALANCE_RUN, (seed, index)
            if max(size, other) > 1.5 * min(size, other):
                balanced_differ += 1
                balanced_smaller += size < other
        assert max(length for _, length in _runs(sides)) <= BALANCE_RUN + 1
        plain = [side for side, _, _ in _grown_sides(world, "baifr-no-balance", seed, 400)]
        assert plain == [index % 2 for index in range(len(plain))]
    assert balanced_differ >= 10
    assert balanced_smaller >= 0.7 * balanced_differ


def test_each_ablation_swaps_one_part_of_baifr():
    # An ablation is baifr with one part swapped (or the middle-point rule, or no long links):
    # every other field of the preset is baifr's own.
    baifr = PRESETS["baifr"]
    fields = [f.name for f in dataclasses.fields(Preset) if f.name not in ("name", "summary")]
    ablations = [p for name, p in PRESETS.items() if name.startswith("baifr-no-")]
    assert len(ablations) >= 10
    for preset in [*ablations, PRESETS["baifr-cross"]]:
        changed = [name for name in fields if getattr(preset, name) != getattr(baifr, name)]
        assert len(changed) == 1, (preset.name, changed)

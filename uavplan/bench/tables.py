"""Benchmark statistics and the paper's table formats (section 5, Tables 2-4).

* Table 2 (first path, ``--first-solution``): path length (m), running time (ms) and sampling
  points, each as max / average / min over the successful runs, plus the success rate, then each
  planner's change of the averages relative to a reference planner (``--against``).
* Tables 3-4 (fixed budgets, ``--iterations`` or ``--time``): per budget and planner the
  average path length, running time, samples drawn and tree nodes, each with its change
  relative to the reference planner, plus the success rate.

A failed run (no path within its budget) is counted in the success rate and left out of every
other statistic. Relative change is ``(planner − reference) / reference`` of the averages,
printed like the paper's percentages: "−11.4%" means 11.4% less than the reference.

Which quantities: with a first-solution budget, length, time and samples are those of the first
path; with a fixed budget, the final path's length and the whole run's time and samples (with an
iteration budget every run draws that many samples, so ``nodes`` — the samples that became tree
nodes — is the column that tells planners apart, like the paper's "sampling points").
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from uavplan.bench.runner import RunRecord

MINUS = "\u2212"


@dataclass(frozen=True)
class Stat:
    """Max, average, min and median of a quantity over ``count`` successful runs."""

    maximum: float
    average: float
    minimum: float
    count: int
    median: float = math.nan

    @classmethod
    def of(cls, values: Iterable[float | int | None]) -> Stat | None:
        kept = [float(v) for v in values if v is not None and math.isfinite(float(v))]
        if not kept:
            return None
        low, high = min(kept), max(kept)
        # The mean of equal values can round below their minimum (14.577 m × 10 on envs/B did);
        # it lies within [min, max], so hold it there.
        average = min(max(math.fsum(kept) / len(kept), low), high)
        return cls(high, average, low, len(kept), statistics.median(kept))

    def to_dict(self) -> dict[str, float | int]:
        return {
            "max": self.maximum,
            "average": self.average,
            "min": self.minimum,
            "count": self.count,
        }


@dataclass(frozen=True)
class PlannerStats:
    """One planner on one world under one budget."""

    world: str
    world_name: str
    budget: str
    first_solution: bool
    planner: str
    runs: int
    successes: int
    seeds: tuple[int, ...]
    length_m: Stat | None
    time_ms: Stat | None
    samples: Stat | None
    nodes: Stat | None
    # Run time over samples, per run that drew any (of the first path with a first-solution
    # budget): the cost of one sample, in microseconds.
    sample_us: Stat | None = None

    @property
    def success_rate(self) -> float:
        return self.successes / self.runs if self.runs else 0.0

    def to_dict(self) -> dict[str, Any]:
        def stat(value: Stat | None) -> dict[str, float | int] | None:
            return None if value is None else value.to_dict()

        return {
            "world": self.world,
            "world_name": self.world_name,
            "budget": self.budget,
            "first_solution": self.first_solution,
            "planner": self.planner,
            "runs": self.runs,
            "successes": self.successes,
            "success_rate": self.success_rate,
            "length_m": stat(self.length_m),
            "time_ms": stat(self.time_ms),
            "samples": stat(self.samples),
            "nodes": stat(self.nodes),
            "sample_us": stat(self.sample_us),
        }


@dataclass(frozen=True)
class BenchSummary:
    """Statistics of every (world, budget, planner), in the order the benchmark ran them."""

    rows: tuple[PlannerStats, ...]
    worlds: tuple[str, ...]
    budgets: tuple[str, ...]
    planners: tuple[str, ...]

    def row(self, world: str, budget: str, planner: str) -> PlannerStats:
        for row in self.rows:
            if (row.world, row.budget, row.planner) == (world, budget, planner):
                return row
        raise KeyError((world, budget, planner))

    def rows_for(self, world: str, budget: str) -> list[PlannerStats]:
        return [r for r in self.rows if r.world == world and r.budget == budget]

    def to_dict(self) -> list[dict[str, Any]]:
        return [row.to_dict() for row in self.rows]


def summarize(records: Sequence[RunRecord]) -> BenchSummary:
    """Group run records by (world, budget, planner) and compute their statistics."""
    groups: dict[tuple[str, str, str], list[RunRecord]] = {}
    for record in records:
        groups.setdefault((record.world, record.budget, record.planner), []).append(record)
    rows = []
    for (world, budget, planner), runs in groups.items():
        ok = [r for r in runs if r.success]
        first_solution = runs[0].budget_first_solution
        if first_solution:
            lengths = [r.first_length_m for r in ok]
            times = [None if r.first_time_s is None else 1e3 * r.first_time_s for r in ok]
            samples = [r.first_samples for r in ok]
        else:
            lengths = [r.length_m for r in ok]
            times = [1e3 * r.time_s for r in ok]
            samples = [r.samples for r in ok]
        rows.append(
            PlannerStats(
                world=world,
                world_name=runs[0].world_name,
                budget=budget,
                first_solution=first_solution,
                planner=planner,
                runs=len(runs),
                successes=len(ok),
                seeds=tuple(r.seed for r in runs),
                length_m=Stat.of(lengths),
                time_ms=Stat.of(times),
                samples=Stat.of(samples),
                nodes=Stat.of(r.nodes for r in ok),
                sample_us=Stat.of(
                    1e3 * t / n for t, n in zip(times, samples) if t is not None and n
                ),
            )
        )
    return BenchSummary(
        rows=tuple(rows),
        worlds=tuple(dict.fromkeys(r.world for r in records)),
        budgets=tuple(dict.fromkeys(r.budget for r in records)),
        planners=tuple(dict.fromkeys(r.planner for r in records)),
    )


def relative_change(value: float | None, reference: float | None) -> float | None:
    """(value − reference) / reference, or None when either is missing or the reference is 0."""
    if value is None or reference is None or reference == 0:
        return None
    return (value - reference) / reference


def format_percent(change: float | None) -> str:
    """−11.4% / +3.0% / 0.0% (a true minus sign, like the paper); "n/a" when unknown."""
    if change is None:
        return "n/a"
    percent = 100.0 * change
    text = f"{abs(percent):.1f}%"
    if text == "0.0%":
        return text
    return (MINUS if percent < 0 else "+") + text


def format_tables(summary: BenchSummary, against: str | None) -> str:
    """Every world's tables: Table 2 for each first-solution budget, one Table 3/4 for the rest.

    ``against`` is the reference planner for the relative changes (None: no changes shown).
    """
    blocks = []
    for world in summary.worlds:
        budgets = [b for b in summary.budgets if summary.rows_for(world, b)]
        first_budgets = [b for b in budgets if _is_first(summary, world, b)]
        fixed_budgets = [b for b in budgets if b not in first_budgets]
        for budget in first_budgets:
            blocks.append(format_first_path_table(summary, world, budget, against))
        if fixed_budgets:
            blocks.append(format_budget_table(summary, world, fixed_budgets, against))
    return "\n\n".join(blocks)


def format_first_path_table(
    summary: BenchSummary, world: str, budget: str, against: str | None
) -> str:
    """Table 2: first-path length, running time and samples (max / average / min), success."""
    rows = summary.rows_for(world, budget)
    reference = _reference(rows, against)
    title = _title(rows, "first path", against if reference is not None else None)
    header_groups = ["", "Path length (m)", "", "", "Running time (ms)", "", "", "Sampling points"]
    header_groups += ["", "", "Per sample (µs)", "Success"]
    header = ["Algorithm"] + ["Max", "Average", "Min"] * 3 + ["Average", "rate"]
    body = []
    for row in rows:
        body.append(
            [row.planner]
            + _max_avg_min(row.length_m, "{:.3f}", "{:.3f}")
            + _max_avg_min(row.time_ms, "{:.1f}", "{:.1f}")
            + _max_avg_min(row.samples, "{:.0f}", "{:.1f}")
            + [_average_cell(row.sample_us, None, "{:.0f}")]
            + [_success(row)]
        )
    text = [title, _render([header_groups, header], body)]
    if reference is not None:
        change_header = ["Algorithm", "Path length", "Running time", "Sampling points"]
        change_body = []
        for row in rows:
            if row.planner == reference.planner:
                continue
            change_body.append(
                [
                    row.planner,
                    format_percent(relative_change(_avg(row.length_m), _avg(reference.length_m))),
                    format_percent(relative_change(_avg(row.time_ms), _avg(reference.time_ms))),
                    format_percent(relative_change(_avg(row.samples), _avg(reference.samples))),
                ]
            )
        if change_body:
            text.append(f"Change of the averages relative to {reference.planner}:")
            text.append(_render([change_header], change_body))
    return "\n".join(text)


def format_budget_table(
    summary: BenchSummary, world: str, budgets: Sequence[str], against: str | None
) -> str:
    """Tables 3-4: per budget, average length, time, samples and nodes (with relative change)."""
    all_rows = [row for budget in budgets for row in summary.rows_for(world, budget)]
    has_reference = any(_reference(summary.rows_for(world, b), against) for b in budgets)
    title = _title(all_rows, "fixed budgets", against if has_reference else None)
    header = [
        "Budget",
        "Algorithm",
        "Avg length (m)",
        "Avg time (ms)",
        "Avg samples",
        "Avg nodes",
        "µs/sample",
        "Success",
    ]
    body = []
    for budget in budgets:
        rows = summary.rows_for(world, budget)
        reference = _reference(rows, against)
        for index, row in enumerate(rows):
            compare = reference if reference is not None and reference is not row else None
            body.append(
                [
                    budget if index == 0 else "",
                    row.planner,
                    *(
                        _average_cell(getattr(row, name), compare and getattr(compare, name), fmt)
                        for name, fmt in _BUDGET_COLUMNS
                    ),
                    _success(row),
                ]
            )
    return "\n".join([title, _render([header], body, left_columns=2)])


# ----------------------------------------------------------------------------------------------
# Per kind of world (generated corpora): how a planner fares against the reference world by world


@dataclass(frozen=True)
class KindRatio:
    """The median over a kind's worlds of a planner's per-world ratio to the reference, and
    the world where the ratio is highest (worst for the planner), and how many worlds have a
    ratio above 1 (the planner higher than the reference there). A world where the planner
    never succeeded counts as an infinite ratio; one where the reference never did is left out.
    ``None`` when no world had a ratio."""

    median: float | None
    worst: float | None
    worst_world: str | None
    worlds: int  # worlds with a ratio
    above: int = 0  # worlds whose ratio is above 1

    @classmethod
    def of(cls, ratios: Sequence[tuple[str, float]]) -> KindRatio:
        if not ratios:
            return cls(None, None, None, 0)
        world, worst = max(ratios, key=lambda item: item[1])
        above = sum(r > 1.0 for _, r in ratios)
        return cls(statistics.median(r for _, r in ratios), worst, world, len(ratios), above)


@dataclass(frozen=True)
class KindRow:
    """One planner over the worlds of one kind under one budget: its successes, and its
    per-world ratios to the reference in median time, median samples and mean length."""

    kind: str
    budget: str
    planner: str
    worlds: int
    runs: int
    successes: int
    time: KindRatio
    samples: KindRatio
    length: KindRatio
    per_sample: KindRatio = KindRatio(None, None, None, 0)


# Which statistic of a world stands for the planner there: the targets are stated in
# median time and samples and in mean length (a few slow runs should not decide a world).
_KIND_QUANTITIES = (
    ("time", "time_ms", "median"),
    ("samples", "samples", "median"),
    ("length", "length_m", "average"),
    ("per_sample", "sample_us", "median"),
)


def kind_rows(summary: BenchSummary, kinds: Mapping[str, str], against: str) -> list[KindRow]:
    """Every (kind, budget, planner) over the worlds that ``kinds`` maps (world key → kind),
    in the order the kinds first appear; worlds ``kinds`` does not name are left out."""
    rows = []
    for kind in dict.fromkeys(kinds[w] for w in summary.worlds if w in kinds):
        worlds = [w for w in summary.worlds if kinds.get(w) == kind]
        for budget in summary.budgets:
            for planner in summary.planners:
                rows.append(_kind_row(summary, kind, worlds, budget, planner, against))
    return [row for row in rows if row.runs]


def _kind_row(summary, kind, worlds, budget, planner, against) -> KindRow:
    ratios: dict[str, list[tuple[str, float]]] = {name: [] for name, _, _ in _KIND_QUANTITIES}
    runs = successes = 0
    present = 0
    for world in worlds:
        cells = {r.planner: r for r in summary.rows_for(world, budget)}
        row, reference = cells.get(planner), cells.get(against)
        if row is None:
            continue
        present += 1
        runs += row.runs
        successes += row.successes
        if reference is None or planner == against:
            continue
        for name, field, statistic in _KIND_QUANTITIES:
            mine, theirs = getattr(row, field), getattr(reference, field)
            if theirs is None or getattr(theirs, statistic) <= 0:
                continue
            ratio = (
                math.inf if mine is None else getattr(mine, statistic) / getattr(theirs, statistic)
            )
            ratios[name].append((row.world_name, ratio))
    return KindRow(
        kind,
        budget,
        planner,
        present,
        runs,
        successes,
        *(KindRatio.of(ratios[name]) for name, _, _ in _KIND_QUANTITIES),
    )


def format_kind_summaries(summary: BenchSummary, kinds: Mapping[str, str], against: str) -> str:
    """One table per kind and budget: each planner's success over the kind's worlds and, beside
    the reference, the median of its per-world ratios with the worst world, and the worlds on
    which its time is above the reference's."""
    rows = kind_rows(summary, kinds, against)
    blocks = []
    for kind, budget in dict.fromkeys((r.kind, r.budget) for r in rows):
        group = [r for r in rows if (r.kind, r.budget) == (kind, budget)]
        worlds = max(r.worlds for r in group)
        title = (
            f"Kind {kind} — {worlds} world{'s' if worlds != 1 else ''}, {budget}; per-world "
            f"ratios to {against} (median time, median samples, mean length, median time per "
            "sample): median over the "
            "worlds, the worst world, and the worlds where its time is above the reference's"
        )
        header = ["Algorithm", "Solved"]
        for name in ("Time", "Samples", "Length", "Per sample"):
            header += [name, "worst (world)"] + (["slower on"] if name == "Time" else [])
        body = []
        for row in group:
            cells = [
                row.planner,
                f"{row.successes}/{row.runs} ({100.0 * row.successes / row.runs:.0f}%)",
            ]
            for ratio in (row.time, row.samples, row.length, row.per_sample):
                slower = [f"{ratio.above} of {ratio.worlds}"] if ratio is row.time else []
                if row.planner == against:
                    cells += ["1", ""] + [""] * len(slower)
                elif ratio.median is None:
                    cells += ["n/a", ""] + [""] * len(slower)
                else:
                    worst = f"{_ratio(ratio.worst)} ({ratio.worst_world})"
                    cells += [_ratio(ratio.median), worst] + slower
            body.append(cells)
        blocks.append("\n".join([title, _render([header], body)]))
    return "\n\n".join(blocks)


def _ratio(value: float | None) -> str:
    if value is None:
        return "n/a"
    return "never solved" if math.isinf(value) else f"{value:.2f}"


# ----------------------------------------------------------------------------------------------

_BUDGET_COLUMNS = (
    ("length_m", "{:.3f}"),
    ("time_ms", "{:.1f}"),
    ("samples", "{:.1f}"),
    ("nodes", "{:.1f}"),
    ("sample_us", "{:.0f}"),
)


def _average_cell(stat: Stat | None, reference: Stat | None, fmt: str) -> str:
    """The average, and its change relative to the reference's when there is one."""
    if stat is None:
        return "—"
    text = fmt.format(stat.average)
    if reference is None:
        return text
    return f"{text} ({format_percent(relative_change(stat.average, reference.average))})"


def _is_first(summary: BenchSummary, world: str, budget: str) -> bool:
    rows = summary.rows_for(world, budget)
    return bool(rows) and rows[0].first_solution


def _reference(rows: Sequence[PlannerStats], against: str | None) -> PlannerStats | None:
    if against is None:
        return None
    for row in rows:
        if row.planner == against:
            return row
    return None


def _avg(stat: Stat | None) -> float | None:
    return None if stat is None else stat.average


def _title(rows: Sequence[PlannerStats], what: str, against: str | None) -> str:
    if not rows:
        return ""
    first = rows[0]
    seeds = sorted({s for row in rows for s in row.seeds})
    seed_text = f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}–{seeds[-1]}"
    runs = sorted({row.runs for row in rows})
    if len(runs) > 1:
        run_text = f"{runs[0]}–{runs[-1]} runs"
    else:
        run_text = f"{runs[0]} run" + ("" if runs[0] == 1 else "s")
    where = (
        first.world_name
        if first.world_name == first.world
        else f"{first.world_name} ({first.world})"
    )
    label = (
        f" ({first.budget})" if what == "first path" and first.budget != "first solution" else ""
    )
    title = f"Environment {where} — {what}{label}, {run_text} per planner ({seed_text})"
    if against is not None:
        title += f"; changes relative to {against}"
    return title


def _max_avg_min(stat: Stat | None, extreme: str, average: str) -> list[str]:
    if stat is None:
        return ["—", "—", "—"]
    return [
        extreme.format(stat.maximum),
        average.format(stat.average),
        extreme.format(stat.minimum),
    ]


def _success(row: PlannerStats) -> str:
    return f"{row.successes}/{row.runs} ({100.0 * row.success_rate:.0f}%)"


def _render(
    headers: Sequence[Sequence[str]], body: Sequence[Sequence[str]], left_columns: int = 1
) -> str:
    """Columns aligned: the first ``left_columns`` to the left, the rest to the right.

    A header cell may run over the empty header cells to its right (the column groups)."""
    columns = max(len(r) for r in [*headers, *body])
    widths = [0] * columns
    for row in body:
        for i, cell in enumerate(row):
            widths[i] = max(widths[i], len(cell))
    for row in headers[-1:]:
        for i, cell in enumerate(row):
            widths[i] = max(widths[i], len(cell))
    lines = []
    for row in headers[:-1]:
        lines.append(_group_line(row, widths).rstrip())
    for row in [*headers[-1:], *body]:
        cells = []
        for i, cell in enumerate(row):
            cells.append(cell.ljust(widths[i]) if i < left_columns else cell.rjust(widths[i]))
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines)


def _group_line(row: Sequence[str], widths: Sequence[int]) -> str:
    """A group header: each label starts at its column and may span the empty cells after it."""
    starts = []
    position = 0
    for width in widths:
        starts.append(position)
        position += width + 2
    line = ""
    for i, label in enumerate(row):
        if label:
            line = line.ljust(starts[i]) + label
    return line

"""Benchmarks after the paper's section 5: seeded runs over worlds, planners and budgets, the
statistics of Tables 2-4, JSON records and OMPL benchmark logs (Planner Arena).

    from uavplan.bench import BenchConfig, BenchBudget, run_bench, summarize, format_tables
"""

from uavplan.bench.ompl_log import ompl_log_text, write_ompl_logs
from uavplan.bench.runner import (
    BenchBudget,
    BenchConfig,
    BenchResult,
    RunRecord,
    RunTask,
    budget_label,
    run_bench,
)
from uavplan.bench.tables import (
    BenchSummary,
    PlannerStats,
    Stat,
    format_budget_table,
    format_first_path_table,
    format_percent,
    format_tables,
    relative_change,
    summarize,
)

__all__ = [
    "BenchBudget",
    "BenchConfig",
    "BenchResult",
    "BenchSummary",
    "PlannerStats",
    "RunRecord",
    "RunTask",
    "Stat",
    "budget_label",
    "format_budget_table",
    "format_first_path_table",
    "format_percent",
    "format_tables",
    "ompl_log_text",
    "relative_change",
    "run_bench",
    "summarize",
    "write_ompl_logs",
]

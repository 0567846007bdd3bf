"""The one-screen texts moved to :mod:`vacfix.report.summary`; importable from here for older callers."""

from vacfix.report.summary import format_table, plan_summary, sim_markdown, stage_table

__all__ = ["format_table", "plan_summary", "sim_markdown", "stage_table"]

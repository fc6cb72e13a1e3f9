"""Reports of a solved problem: derived numbers and gains (``tables``), figures (``figures``,
matplotlib Agg, imported only when figures are drawn), Markdown (``markdown``) and the headline figures
every kind's report opens with (``headline``)."""

from .markdown import index_markdown, report_markdown, section_summary_entries
from .tables import DerivedNumbers, GainRow, derived_numbers, first_reversal, gain_rows

__all__ = [
    "DerivedNumbers",
    "GainRow",
    "derived_numbers",
    "first_reversal",
    "gain_rows",
    "report_markdown",
    "index_markdown",
    "section_summary_entries",
]

"""Reports of a solved problem: derived numbers and gains (``tables``), figures (``figures``,
matplotlib Agg, imported only when figures are drawn) and Markdown (``markdown``)."""

from .markdown import index_markdown, report_markdown
from .tables import DerivedNumbers, GainRow, derived_numbers, first_reversal, gain_rows

__all__ = [
    "DerivedNumbers",
    "GainRow",
    "derived_numbers",
    "first_reversal",
    "gain_rows",
    "report_markdown",
    "index_markdown",
]

"""Reports of a solved problem: one ``report.md`` generator for every kind (``document``: a kind-independent
``Document`` that the te/le ``section``, ``surfaces`` and ``wing`` adapters fill), the headline
figures every kind's report opens with (``headline``), derived numbers and gains (``tables``), figures
(``figures``: ``figures.section``, ``figures.wing``; matplotlib Agg, imported only when figures are drawn)."""

from .section import index_markdown, report_markdown, section_summary_entries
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

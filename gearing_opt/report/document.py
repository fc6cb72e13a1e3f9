"""The one ``report.md`` generator of every kind (issue 18).

A kind (te/le section, ``[[surface]]`` section, wing) describes its report as a :class:`Document`: the
:class:`~.headline.Headline` (the first screen), at most ~80 words of prose, the validity notes, the problem's
lines and one :class:`SurfaceRow` per control surface (its derivatives, servo and limits: every limit is in the
table where the surface is read), then the sections that kind has (gains, continuity, status ...) and the
figures. :func:`render` writes every kind's report from it in the same order; the table and section helpers
here are the ones every kind's sections are made of. Plain Markdown, no timings (equal results, equal bytes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

from .headline import Axis, Headline, RateCost, fmt, headline_markdown, number, table

__all__ = ["SurfaceRow", "Document", "render", "section", "count", "number", "deg", "newton", "point",
           "surface_table", "gain_table", "GAIN_HEADER", "rate_cost_text", "GAINS_TEXT", "frame_table"]


def count(values: Iterable[str]) -> dict[str, int]:
    """How often each value occurs, in order of first appearance."""
    out: dict[str, int] = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return out


def deg(x: float | None, none: str = "—") -> str:
    """An angle [rad] in degrees for text; ``none`` where there is no limit."""
    return none if x is None else fmt(math.degrees(x))


def newton(x: float) -> str:
    """A force [N] for text: solver-noise magnitudes (below 1e-9 N) print as 0."""
    return fmt(0.0 if abs(x) < 1e-9 else x)


def point(x: float, none: str = "never") -> str:
    """A reversal point or grid lambda: ``none`` where it is nan, infinite or not positive."""
    v = float(x)
    return none if (math.isnan(v) or math.isinf(v) or v <= 0) else fmt(v)


@dataclass(frozen=True)
class SurfaceRow:
    """One control surface as the problem table shows it: ``limits`` are the deflection and command limits
    [rad] and the torque limit [N m] (None: none); ``extra`` the kind's own cells (``Document.surface_extra``)."""

    name: str
    edge: str
    chord_fraction: float
    cl: float
    cm: float
    servo: str
    limits: tuple[float | None, float | None, float | None]
    extra: tuple[Any, ...] = ()


def surface_table(rows: Sequence[SurfaceRow], extra: Sequence[str] = (), torque_note: str = "") -> str:
    """The surfaces and their limits (degrees in text, ``-`` where a limit is not set)."""
    header = ["surface", "edge", "c_s/c", *extra, "cl [1/rad]", "cm [1/rad]", "servo [N m/rad]",
              "deflection limit [deg]", "command limit [deg]", f"torque limit [N m]{torque_note}"]
    return table(header, [(r.name, r.edge, r.chord_fraction, *r.extra, r.cl, r.cm, r.servo, deg(r.limits[0], "-"),
                           deg(r.limits[1], "-"), "-" if r.limits[2] is None else r.limits[2]) for r in rows])


#: the gains table's columns (te/le and ``[[surface]]``): one row per baseline
GAIN_HEADER = ("baseline", "gearing", "lambda_REV", "reverses on grid", "stick reversed from", "mean gain [N]",
               "min gain [N]", "points")


def gain_table(rows: Iterable[tuple[str, Any, float, float, float, float, float, int]]) -> str:
    """The gains over the baselines: (label, gearing, lambda_REV, reverses on grid, stick reversed from, mean
    gain, least gain, points) per baseline."""
    return table(GAIN_HEADER, [(b, g, point(rev), point(grid, "none on grid"), point(stick), newton(mean),
                                newton(least), n) for b, g, rev, grid, stick, mean, least, n in rows])


#: what the gains over the baselines are (te/le and ``[[surface]]``); ``{what}``: what a fixed gearing is
GAINS_TEXT = ("Each fixed gearing ({what}) flies the largest magnitude the schedule's limits allow at each lambda and "
              "may reverse its stick wherever that gives more lift, as the schedule may (`stick` = -1 in "
              "`baselines.csv`: past its reversal a pilot of a fixed-gearing wing would reverse the stick). Lift gain "
              "= L(schedule) - L(baseline) [N] at the grid points where the schedule is optimal (mean and least). "
              "lambda_REV is the gearing's closed-form reversal ('never': infinite, negative or beyond divergence, "
              "i.e. no reversal at q > 0); 'reverses on grid' is where its lift in the rigid sense (limits applied) "
              "first reaches zero; 'stick reversed from' is the first grid lambda flown with the stick reversed.")


def rate_cost_text(rc: RateCost | None, axis: Axis, rate: str) -> str:
    """What the deflection rate (``rate``: the file's key and value) costs against the same schedule without the
    rate rows ("" without a rate); totals and maxima within the solvers' tolerance print as 0."""
    if rc is None:
        return ""
    added = rc.quantity in ("effort_deg", "root_bending_Nm")

    def small(x: float) -> str:
        return "0" if abs(x) <= rc.tolerance else fmt(x)

    at = "" if rc.at is None or abs(rc.maximum) <= rc.tolerance else f" at {axis.at(number(rc.at))}"
    return (f"With the deflection rate limited ({rate}) the schedule {'adds' if added else 'gives up'} "
            f"{small(rc.total)} {rc.unit} of {rc.quantity.rsplit('_', 1)[0].replace('_', ' ')} in total against the "
            f"same schedule without the rate rows (the sum over the grid points), at most {small(rc.maximum)} "
            f"{rc.unit}{at}; per point: `pointwise_{rc.quantity}` in schedule.csv.")


def frame_table(frame: Any, columns: Mapping[str, str], rows: Sequence[int] | None = None, digits: int = 4) -> str:
    """The ``columns`` of a table (a ``pandas.DataFrame`` or a :class:`~gearing_opt.table.Table`) under their
    headers (column -> header; absent columns left out), at the row positions ``rows`` (every row by default)."""
    from ..table import column

    cols = {c: h for c, h in columns.items() if c in frame.columns}
    values = [column(frame, c) for c in cols]
    picked = zip(*values) if rows is None else (tuple(v[i] for v in values) for i in rows)
    return table(list(cols.values()), picked, digits)


def section(heading: str, *blocks: str) -> tuple[str, tuple[str, ...]]:
    """A report section: its heading and its paragraphs/tables (empty ones dropped); no blocks, no section."""
    return heading, tuple(b for b in blocks if b)


@dataclass(frozen=True)
class Document:
    """A kind-independent report (module docstring). ``sections`` come after the problem and before the
    figures, ``after`` after them; a section without blocks is left out."""

    title: str
    headline: Headline
    prose: str
    validity: str
    problem: tuple[str, ...]
    surfaces: tuple[SurfaceRow, ...]
    sections: tuple[tuple[str, tuple[str, ...]], ...]
    figures: tuple[tuple[str, str], ...] = ()
    after: tuple[tuple[str, tuple[str, ...]], ...] = ()
    surface_extra: tuple[str, ...] = ()
    torque_note: str = ""


def render(doc: Document) -> str:
    """The text of ``report.md``: title, headline table, prose, then Validity, the problem (with its surface
    table), the kind's sections, the figures (inline, captioned) and what comes after them."""
    figures = tuple(f"![{c}](figures/{n})\n\n*{c}*" for n, c in doc.figures)
    problem = (*doc.problem, surface_table(doc.surfaces, doc.surface_extra, doc.torque_note) if doc.surfaces else "")
    parts = [f"# {doc.title}", headline_markdown(doc.headline)[0], doc.prose]
    for heading, blocks in (section("Validity", doc.validity), section("The problem", *problem), *doc.sections,
                            section("Figures", *figures), *doc.after):
        if blocks:
            parts += [f"## {heading}", *blocks]
    return "\n\n".join(p.strip("\n") for p in parts if p) + "\n"

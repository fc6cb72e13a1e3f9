"""Fixed-gearing baselines: at each lambda, the largest TE deflection the limits allow at a fixed
actual gearing r = gamma/beta, under the same limits as the schedule: at the grid point, at the
``[limits] q_margin`` samples lambda (1 + s q_margin) (``<limit>@q_margin``) and, with
``[schedule] between_points``, between grid points for the baseline's own interpolated commands
(``<limit>@between``; the sample sets are :mod:`gearing_opt.optimise.pair_rows`'s).

Under the linear lift model the baselines are those of any system
(:mod:`gearing_opt.optimise.fixed_gearing`) on the problem's two-surface system
(:func:`gearing_opt.system.shorthand.system_from_problem`, the schedule's): the direction ``(te, le) = (1, r)`` of
the actual deflections, the commands ``M_delta(q)^-1 (1, r)`` (pre-compensation), every output ``b`` times its
value at ``b = 1``, so the largest TE magnitude is ``min over limits of bound / |output at b = 1|`` (one ratio
test at every point at once), capped at ``[schedule] te_deflection_deg`` where given (``schedule_te_deflection``);
an LP only where the between-point rows cut the pointwise magnitudes. The limit names map back to the te/le
ones (:func:`~gearing_opt.optimise.section.shorthand.limit_name`), listed in ``LIMIT_NAMES`` order, the ``@q_margin`` ones
after them, then the cap, then the ``@between`` ones (after the pointwise names they cut). The baseline may reverse its stick (both
deflections change sign) wherever that gives more lift, as the schedule may: ``beta = stick * b`` with
``stick`` (+1 TE down, -1 reversed) in the ``stick`` column, so past its reversal a fixed gearing flies
with the TE up and positive lift (a pilot of the TE-only wing would reverse the stick), while its
``L_eff`` and ``L_beta_N_per_deg`` stay the paper's ratios (negative past reversal) and
``control_power_N_per_deg = lift / full-stick TE travel`` (:func:`~gearing_opt.optimise.ratios.full_stick_travel`,
the same for the schedule) compares it like with like with the schedule. Under a
nonlinear lift model the same definition is evaluated by :mod:`gearing_opt.optimise.section.baselines_nonlinear`
(both directions scanned); the shared pieces are in :mod:`gearing_opt.optimise.section.baseline_common`.

Gearings: ``0``, ``reversal-free`` (-C_m_beta/C_m_gamma), ``rigid`` (Eq. 21) from the derivative
set used, then the ``[compare]`` entries; duplicates (by name) dropped. For robust-max-lift the
derivative set is the first scenario's; for ``scenarios = "box"`` it is the box's centre, Table 2's
paper-experimental column (with the problem's hinge coefficients), which is not itself a vertex.

References
----------
Platanitis & Strganac, Eqs. (5), (7), (15), (21).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ...aero.derivatives import Derivatives
from ...model.closed_forms import gearing_reversal_free, gearing_rigid, reversal_pressure
from ...model.conversions import dynamic_pressure_from_lambda
from ...model.response import lambda_divergence_effective
from ...table import Table
from ...system.shorthand import SHORTHAND_OUTPUTS, limits_from_problem, system_from_problem
from .baseline_common import CAP_NAME, STICK_COLUMN, baseline_columns
from .baselines_nonlinear import nonlinear_baseline
from ..pair_rows import interior_samples, pairs_of
from ..margin import exclusion_status, flutter_limit
from ..ratios import full_stick_travel
from ..result import BASELINE_COLUMNS
from ..fixed_gearing import BaselineGrid, baseline_grid, fixed_gearing_baseline
from .shorthand import limit_name

if TYPE_CHECKING:
    import pandas as pd

    from ...files.spec import Problem
    from ...system.linear import LinearAeroelasticSystem, OutputMaps

__all__ = ["baseline_gearings", "baseline_frame", "baseline_table", "baseline_reversal", "gearing_name", "CAP_NAME",
           "EXTRA_BASELINE_COLUMNS"]

#: columns after the contract's :data:`~gearing_opt.optimise.result.BASELINE_COLUMNS`, in order
EXTRA_BASELINE_COLUMNS: tuple[str, ...] = (STICK_COLUMN, "control_power_N_per_deg")


def gearing_name(g: float | str) -> str:
    """The baseline's name: ``"reversal-free"``, ``"rigid"`` or the number (``"0"``, ``"-2.5"``)."""
    return g if isinstance(g, str) else f"{float(g) + 0.0:g}"


def _named_value(name: str, d: Derivatives, e_over_c: float) -> float:
    try:
        return gearing_reversal_free(d) if name == "reversal-free" else gearing_rigid(d, e_over_c)
    except ValueError:  # no finite gearing of that kind for these derivatives
        return math.nan


def baseline_gearings(problem: "Problem", d: Derivatives | None = None) -> list[tuple[str, float]]:
    """``(name, r)`` of every baseline, defaults first, deduplicated by name (r NaN if undefined)."""
    d = d or problem.derivatives
    out: dict[str, float] = {}
    for g in (0.0, "reversal-free", "rigid", *problem.compare.gearing):
        name = gearing_name(g)
        if name not in out:
            out[name] = _named_value(g, d, problem.section.e_over_c) if isinstance(g, str) else float(g)
    return list(out.items())


def baseline_reversal(problem: "Problem", d: Derivatives | None = None) -> dict[str, float]:
    """The reversal pressure lambda_REV (Eq. 7, rigid actuators) of each baseline gearing [-]: inf where
    the lift never reverses at q > 0 (Eq. 7 infinite or negative), NaN where the gearing is undefined."""
    d = d or problem.derivatives
    e_over_c = problem.section.e_over_c
    return {name: (reversal_pressure(d, r, e_over_c) if np.isfinite(r) else math.nan)
            for name, r in baseline_gearings(problem, d)}


#: te/le limit names in the order baselines.csv lists them (the rows' order: LIMIT_NAMES)
_ORDER = {name: k for k, name in enumerate(SHORTHAND_OUTPUTS)}


def _grid(problem: "Problem", lam: np.ndarray, idx: np.ndarray,
          linear: "tuple[LinearAeroelasticSystem, OutputMaps | None] | None" = None) -> BaselineGrid:
    """The maps every linear baseline shares, on the problem's two-surface system (:mod:`gearing_opt.system.shorthand`):
    its limits (in te/le row order), the ``q_margin`` samples and, with ``[schedule] between_points``, the
    schedule's interior samples of each interval of consecutive included points ``idx``; ``linear``: that system
    and its maps (used where they are at ``q[idx]``) as the schedule solved them."""
    system = system_from_problem(problem) if linear is None else linear[0]
    limits = sorted(limits_from_problem(problem), key=lambda lim: _ORDER[limit_name(lim.output)])
    samples = interior_samples(lam[idx], pairs_of(idx)) if problem.schedule.between_points else 0
    inc = np.zeros(lam.shape, dtype=bool)
    inc[idx] = True
    q = dynamic_pressure_from_lambda(problem.section, lam)
    maps = None if linear is None or linear[1] is None or not np.array_equal(linear[1].q, q[idx]) else linear[1]
    return baseline_grid(system, q, limits, inc, q_margin=problem.limits.q_margin, between_samples=samples,
                         maps=maps)


@functools.cache
def _te_le_binding(names: tuple[str, ...]) -> str:
    """The system's binding names as te/le ``limiting_constraint``: the grid-point limits, ``<limit>@q_margin``,
    the cap, then ``<limit>@between``, each group in te/le row order."""
    def key(name: str) -> tuple[int, int]:
        base, _, where = name.partition("@")
        group = {"": 0, "q_margin": 1, "between": 3}.get(where, 2) if name != CAP_NAME else 2
        return group, _ORDER.get(base, len(_ORDER))

    te_le = [limit_name(n.partition("@")[0]) + n[len(n.partition("@")[0]):] for n in names]
    return ";".join(sorted(te_le, key=key))


def _one(problem: "Problem", grid: BaselineGrid, lam: np.ndarray, r: float) -> dict[str, np.ndarray | list[str]]:
    """Linear lift: the fixed actual gearing ``(beta, gamma) = (1, r)`` of the two-surface system at its largest
    magnitude (:func:`~gearing_opt.optimise.fixed_gearing.fixed_gearing_baseline`: every limit at the grid
    point, at the ``q_margin`` samples (``<limit>@q_margin``) and between points (``<limit>@between``), the cap
    ``[schedule] te_deflection_deg``), the stick the sign of the unit lift; the columns at the included points
    (``lam``: the full grid of ``grid``)."""
    cap = problem.schedule.te_deflection
    fg = fixed_gearing_baseline(grid, np.array([1.0, r]), objective="lift", kind="actual",
                                cap=None if cap is None else ("te", float(cap)), cap_name=CAP_NAME,
                                keep_pointwise=True, label=gearing_name(r))
    idx = grid.idx
    y = {name: fg.output(name)[idx] for name in ("te", "le", "cl", "lift")}  # the system's own solve (certified)
    out = baseline_columns(problem.derivatives, y["te"], y["le"], y["cl"], y["lift"], fg.stick[idx],
                           full_stick_travel(problem))
    out["limiting_constraint"] = [_te_le_binding(fg.binding[i]) for i in idx]
    return out


def baseline_frame(problem: "Problem", lam: np.ndarray, status: "Sequence[str] | np.ndarray",
                   derivatives: Derivatives | None = None,
                   linear: "tuple[LinearAeroelasticSystem, OutputMaps | None] | None" = None) -> "pd.DataFrame":
    """:func:`baseline_table` as a DataFrame."""
    return baseline_table(problem, lam, status, derivatives, linear).frame()


def baseline_table(problem: "Problem", lam: np.ndarray, status: "Sequence[str] | np.ndarray",
                   derivatives: Derivatives | None = None,
                   linear: "tuple[LinearAeroelasticSystem, OutputMaps | None] | None" = None) -> Table:
    """The baselines table (``baselines.csv``, a :class:`~gearing_opt.table.Table`), long format, one row per
    (gearing, lambda).

    Parameters
    ----------
    problem : Problem
    lam : ndarray (n,)          the schedule [-]
    status : per point          the schedule's statuses: points whose status is one of
                                ``excluded-...`` (:data:`~gearing_opt.optimise.margin.EXCLUDED`) get NaN and that status as
                                ``limiting_constraint`` (the same reason as the schedule's); or a boolean mask of
                                the points solved, the others then labelled by
                                :func:`~gearing_opt.optimise.margin.exclusion_status` (refused where it finds none)
    derivatives : Derivatives, optional  the set to use (default: the problem's)
    linear : (system, maps), optional  the problem's two-surface system and the schedule's output maps (at the
                                solved points), reused (with ``derivatives``, a system of those is built instead)
    """
    p = problem if derivatives is None else dataclasses.replace(problem, derivatives=derivatives)
    n = lam.shape[0]
    reason = _exclusions(problem, lam, status)
    included = np.array([not x for x in reason], dtype=bool)
    idx = np.flatnonzero(included)
    columns = list(BASELINE_COLUMNS) + list(EXTRA_BASELINE_COLUMNS)
    gearings = baseline_gearings(p)
    is_linear = p.aero.lift_model == "linear"
    grid = _grid(p, lam, idx, linear if derivatives is None else None) if is_linear and idx.size else None
    numeric = {key: np.full((len(gearings), n), np.nan) for key in columns[3:] if key != "limiting_constraint"}
    unsolved = [reason[i] or "undefined-gearing" for i in range(n)]
    limiting: list[str] = []
    for g, (_, r) in enumerate(gearings):
        why = list(unsolved)
        if idx.size and np.isfinite(r):  # closed in the magnitude for the linear lift model, scanned otherwise
            vals = _one(p, grid, lam, r) if grid is not None else nonlinear_baseline(p, lam[idx], r)
            for key, arr in numeric.items():
                arr[g, idx] = vals[key]
            for j, i in enumerate(idx.tolist()):
                why[i] = vals["limiting_constraint"][j]
        limiting += why
    cols: dict[str, object] = {"gearing": [name for name, _ in gearings for _ in range(n)],
                               "r": np.repeat([r for _, r in gearings], n), "lambda": np.tile(lam, len(gearings)),
                               "limiting_constraint": limiting, **{k: v.ravel() for k, v in numeric.items()}}
    return Table(cols, columns)


def _exclusions(problem: "Problem", lam: np.ndarray, status: "Sequence[str] | np.ndarray") -> list[str]:
    """Per point the exclusion label ("" where the baselines are solved); see :func:`baseline_table`."""
    arr = np.asarray(status)
    if arr.dtype != bool:
        return [str(x) if str(x).startswith("excluded-") else "" for x in status]
    out = [""] * len(arr)
    if arr.all():
        return out
    lam_f, _ = flutter_limit(problem)
    why = exclusion_status(lam, lambda_divergence_effective(problem), problem.limits.divergence_margin, lam_f,
                           problem.limits.flutter_margin, problem.limits.q_margin)
    for i in np.flatnonzero(~arr):
        if not why[i]:
            raise ValueError(f"{problem.name}: baseline point lambda = {lam[i]:g} is marked excluded but lies inside "
                             "the divergence and flutter margins; pass the schedule's statuses instead")
        out[i] = why[i]
    return out

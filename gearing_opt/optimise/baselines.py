"""Fixed-gearing baselines: at each lambda, the largest TE deflection the limits allow at a fixed
actual gearing r = gamma/beta, under the same limits as the schedule: at the grid point, at the
``[limits] q_margin`` samples lambda (1 + s q_margin) (``<limit>@q_margin``) and, with
``[schedule] between_points``, between grid points for the baseline's own interpolated commands
(``<limit>@between``; the sample sets are :mod:`gearing_opt.optimise.continuity`'s).

With the actual deflections ``beta = b``, ``gamma = r b`` the commands follow by pre-compensation
(:func:`gearing_opt.model.response.commands_for_gearing`) and every output is ``b`` times its value
at ``b = 1``, so the largest TE magnitude is ``min over limits of bound / |output at b = 1|``,
capped at ``[schedule] te_deflection_deg`` where given. The baseline may reverse its stick (both
deflections change sign) wherever that gives more lift, as the schedule may: ``beta = stick * b`` with
``stick`` (+1 TE down, -1 reversed) in the ``stick`` column, so past its reversal a fixed gearing flies
with the TE up and positive lift (a pilot of the TE-only wing would reverse the stick), while its
``L_eff`` and ``L_beta_N_per_deg`` stay the paper's ratios (negative past reversal) and
``control_power_N_per_deg = lift / full-stick TE travel`` (:func:`~gearing_opt.optimise.ratios.full_stick_travel`,
the same for the schedule) compares it like with like with the schedule. Under a
nonlinear lift model the same definition is evaluated by :mod:`gearing_opt.optimise.baselines_nonlinear`
(both directions scanned); the shared pieces are in :mod:`gearing_opt.optimise.baseline_common`.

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
import math
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import pandas as pd

from scipy import sparse

from ..aero.derivatives import Derivatives
from ..model.closed_forms import gearing_reversal_free, gearing_rigid, reversal_pressure
from ..model.equilibrium import SectionModel
from ..model.response import commands_for_gearing, lambda_divergence_effective, static_response
from .baseline_common import CAP_NAME, STICK_COLUMN, baseline_columns, choose_stick
from .baselines_nonlinear import nonlinear_baseline
from .continuity import between_rows, grid_block, interior_samples, pairs_of
from .margin import exclusion_status, flutter_limit
from .ratios import full_stick_travel
from .result import BASELINE_COLUMNS

if TYPE_CHECKING:
    from ..spec import Problem

__all__ = ["baseline_gearings", "baseline_frame", "baseline_reversal", "gearing_name", "CAP_NAME",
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


def _one(problem: "Problem", lam: np.ndarray, r: float,
         gidx: np.ndarray | None = None) -> dict[str, np.ndarray | list[str]]:
    """Linear lift: every output is ``b`` times its value at ``beta = 1, gamma = r`` and every limit is
    symmetric, so the largest magnitude ``b`` is the same for both stick directions and the stick is the
    sign of the unit lift (+1 where it is >= 0).

    The limits are those the schedule obeys (:func:`gearing_opt.optimise.continuity.grid_block`): at each
    point's lambda and, with ``[limits] q_margin = m``, at lambda (1 + s m) for s in
    :data:`~gearing_opt.optimise.continuity.Q_SAMPLES` with the same commands (``<limit>@q_margin``), so
    ``b = min over those rows of bound / |unit output|``. With ``[schedule] between_points`` the baseline is
    flown as a schedule too (its commands interpolated between neighbouring grid points: those whose
    indices ``gidx`` on the full grid are consecutive; default all of ``lam``) and must also hold every limit at the schedule's interior samples
    (:func:`~gearing_opt.optimise.continuity.between_rows`, ``<limit>@between``); where those rows cut the
    pointwise magnitudes, ``b`` is the LP optimum of the total lift (the schedule's objective)."""
    n = lam.shape[0]
    bc1, gc1 = commands_for_gearing(problem, lam, np.ones(n), np.full(n, r))
    unit = static_response(problem, lam, bc1, gc1)
    u1 = np.stack([bc1, gc1], axis=1)
    m = SectionModel.from_problem(problem)
    blk = grid_block(problem, m, lam, problem.limits.q_margin)
    base_m = grid_block(problem, m, lam[:1]).m
    y = np.einsum("nri,ni->nr", blk.G, u1)  # normalised rows: b * y <= 1
    with np.errstate(divide="ignore"):
        per_row = np.where(y > 0, 1.0 / np.where(y > 0, y, 1.0), np.inf)
    row_names = [name if k < base_m else f"{name}@q_margin" for k, name in enumerate(blk.names)]
    cands = [(row_names[k], per_row[:, k]) for k in range(per_row.shape[1])]
    cap = problem.schedule.te_deflection
    if cap is not None:
        cands.append((CAP_NAME, np.full(n, cap)))
    bmax = np.full(n, np.inf)
    for _, v in cands:
        bmax = np.minimum(bmax, v)
    names: list[list[str]] = [[] for _ in range(n)]
    for name, v in cands:
        hit = np.isfinite(v) & (v <= bmax * (1 + 1e-9))
        for i in np.flatnonzero(hit):
            if name not in names[i]:
                names[i].append(name)
    stick = choose_stick(unit.lift, -unit.lift)
    b = np.where(np.isfinite(bmax), bmax, np.nan)
    if problem.schedule.between_points:
        g = np.arange(n) if gidx is None else np.asarray(gidx)
        b = _between_cut(problem, m, lam, g, u1 * stick[:, None], np.abs(unit.lift), b, names)
    sb = stick * b
    resp = static_response(problem, lam, sb * bc1, sb * gc1)
    out = baseline_columns(problem.derivatives, resp, stick, full_stick_travel(problem))
    out["limiting_constraint"] = [";".join(nm) if np.isfinite(b[i]) else "unbounded" for i, nm in enumerate(names)]
    return out


def _between_cut(problem: "Problem", m: SectionModel, lam: np.ndarray, gidx: np.ndarray, u1: np.ndarray,
                 weight: np.ndarray, b: np.ndarray, names: list[list[str]]) -> np.ndarray:
    """The magnitudes ``b`` (n,) [rad] of the commands ``b * u1`` (u1 (n, 2): unit commands with the stick)
    cut so that every limit also holds at the schedule's interior samples of each interval: unchanged when
    the pointwise magnitudes already do, else the LP ``max sum weight_i b_i`` (``weight`` [N/rad]: |unit
    lift|) subject to the interior rows and ``0 <= b_i <= b_pointwise_i``; ``names`` gains
    ``<limit>@between`` where an interior row cuts a point."""
    ok = np.isfinite(b)
    pairs = pairs_of(gidx)
    pairs = pairs[ok[pairs] & ok[pairs + 1]]
    if pairs.size == 0:
        return b
    rows = between_rows(problem, m, lam, pairs, interior_samples(lam, pairs))
    if rows.m == 0:
        return b
    cl = np.einsum("mi,mi->m", rows.left, u1[rows.k])
    cr = np.einsum("mi,mi->m", rows.right, u1[rows.k + 1])
    bz = np.where(ok, b, 0.0)
    slack = rows.rhs - (cl * bz[rows.k] + cr * bz[rows.k + 1])
    if np.all(slack >= -1e-12 * np.maximum(1.0, np.abs(rows.rhs))):
        return b
    n = b.shape[0]
    r_idx = np.arange(rows.m)
    a_ub = sparse.csr_matrix((np.concatenate([cl, cr]), (np.concatenate([r_idx, r_idx]),
                                                         np.concatenate([rows.k, rows.k + 1]))), shape=(rows.m, n))
    w = np.where(ok, weight, 0.0)
    w = w + 1e-9 * max(float(np.max(w)), 1e-300)  # points without lift still take their largest magnitude
    from scipy.optimize import linprog  # only where a baseline's pointwise magnitudes break a limit between points

    sol = linprog(-w, A_ub=a_ub, b_ub=rows.rhs, bounds=list(zip(np.zeros(n), bz)), method="highs")
    if sol.status != 0:
        raise RuntimeError(f"baseline between-point LP failed: {sol.message}")
    cut = np.clip(np.asarray(sol.x, dtype=float), 0.0, bz)
    cut = np.where(cut >= bz * (1 - 1e-9), bz, cut)
    tight = rows.rhs - (cl * cut[rows.k] + cr * cut[rows.k + 1]) <= 1e-9 * np.maximum(1.0, np.abs(rows.rhs))
    for j in np.flatnonzero(tight):
        for i in (int(rows.k[j]), int(rows.k[j]) + 1):
            nm = f"{rows.names[j]}@between"
            if cut[i] < bz[i] and nm not in names[i]:
                names[i].append(nm)
    return np.where(ok, cut, np.nan)


def _values(problem: "Problem", lam: np.ndarray, r: float, gidx: np.ndarray) -> dict[str, Any]:
    """Baseline columns at gearing r: closed in b for the linear lift model, scanned otherwise."""
    if problem.aero.lift_model == "linear":
        return _one(problem, lam, r, gidx)
    return nonlinear_baseline(problem, lam, r)


def baseline_frame(problem: "Problem", lam: np.ndarray, status: "Sequence[str] | np.ndarray",
                   derivatives: Derivatives | None = None) -> pd.DataFrame:
    """The baselines table (``baselines.csv``), long format, one row per (gearing, lambda).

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
    """
    p = problem if derivatives is None else dataclasses.replace(problem, derivatives=derivatives)
    n = lam.shape[0]
    reason = _exclusions(problem, lam, status)
    included = np.array([not x for x in reason], dtype=bool)
    idx = np.flatnonzero(included)
    columns = list(BASELINE_COLUMNS) + list(EXTRA_BASELINE_COLUMNS)
    frames = []
    for name, r in baseline_gearings(p):
        cols: dict[str, object] = {"gearing": [name] * n, "r": np.full(n, r), "lambda": lam}
        vals = _values(p, lam[idx], r, idx) if idx.size and np.isfinite(r) else None
        for key in columns[3:]:
            if key == "limiting_constraint":
                full = [reason[i] or "undefined-gearing" for i in range(n)]
                if vals is not None:
                    for j, i in enumerate(idx):
                        full[i] = vals[key][j]
                cols[key] = full
            else:
                arr = np.full(n, np.nan)
                if vals is not None:
                    arr[idx] = vals[key]
                cols[key] = arr
        frames.append(pd.DataFrame(cols, columns=columns))
    return pd.concat(frames, ignore_index=True)


def _exclusions(problem: "Problem", lam: np.ndarray, status: "Sequence[str] | np.ndarray") -> list[str]:
    """Per point the exclusion label ("" where the baselines are solved); see :func:`baseline_frame`."""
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

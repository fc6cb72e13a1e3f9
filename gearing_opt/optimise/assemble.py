"""From solved responses to the contract's tables and summary (shared by the convex and nonlinear paths).

:func:`schedule_frame` turns a :class:`~gearing_opt.model.response.StaticResponse` (radians, SI)
into ``schedule.csv``'s table (degrees only in ``*_deg`` columns; :func:`schedule_table` a
:class:`~gearing_opt.table.Table`, no pandas); :func:`build_result` adds the baselines and ``summary.json``'s
dictionary and returns the :class:`Result`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..jsonutil import to_python
from ..table import Table

from ..model.closed_forms import gearing_reversal_free, gearing_rigid, lambda_divergence
from ..model.conversions import velocity_from_lambda
from ..model.equilibrium import SectionModel
from ..model.response import StaticResponse, lambda_divergence_effective
from ..options import Status
from .section.baselines import baseline_gearings, baseline_table, baseline_reversal
from .limits import limit_specs
from .ratios import (control_power_per_deg, full_stick_travel, lift_effectiveness_stick, lift_ratios,
                     reference_threshold, snap_deflection, stick_direction)
from .result import SCHEDULE_COLUMNS, Result

if TYPE_CHECKING:
    import pandas as pd

    from ..aero.derivatives import Derivatives
    from ..files.spec import Problem
    from ..system.linear import LinearAeroelasticSystem, OutputMaps

__all__ = ["schedule_frame", "schedule_table", "build_result", "empty_response", "merge_response",
           "shadow_price_summary", "package_versions"]

_FIELDS = tuple(f.name for f in dataclasses.fields(StaticResponse))


def empty_response(m: SectionModel, lam: np.ndarray) -> StaticResponse:
    """A response with lambda and q filled and every other field NaN (points not solved)."""
    lam = np.asarray(lam, dtype=float)
    nan = np.full(lam.shape, np.nan)
    vals = {f: nan.copy() for f in _FIELDS}
    vals["lam"], vals["q"] = lam, m.dynamic_pressure(lam)
    return StaticResponse(**vals)


def merge_response(full: StaticResponse, part: StaticResponse, idx: np.ndarray) -> StaticResponse:
    """``full`` with the points ``idx`` replaced by ``part`` (a new object; neither is changed)."""
    vals = {}
    for f in _FIELDS:
        arr = np.array(getattr(full, f), dtype=float, copy=True)
        arr[idx] = getattr(part, f)
        vals[f] = arr
    return StaticResponse(**vals)


#: |beta| [rad] at or below which the TE counts as at rest: r and L_beta are then undefined (NaN)
BETA_AT_REST = 1e-8
#: deflections at or below ratios.DEFLECTION_NOISE (the one definition) are reported as exactly 0
_snap = snap_deflection


def schedule_frame(problem: "Problem", resp: StaticResponse, status: Sequence[str],
                   active: Sequence[Sequence[str]], derivatives: "Derivatives | None" = None) -> "pd.DataFrame":
    """:func:`schedule_table` as a DataFrame."""
    return schedule_table(problem, resp, status, active, derivatives).frame()


def schedule_table(problem: "Problem", resp: StaticResponse, status: Sequence[str],
                   active: Sequence[Sequence[str]], derivatives: "Derivatives | None" = None) -> Table:
    """``schedule.csv`` as a :class:`~gearing_opt.table.Table` (columns
    :data:`~gearing_opt.optimise.result.SCHEDULE_COLUMNS`).

    ``L_beta_N_per_deg = lift / beta_deg`` is NaN (empty in the CSV) where the TE is at rest,
    ``|beta| <= BETA_AT_REST`` (1e-8 rad, far above the solvers' resolution and far below any physical
    deflection: a ratio over solver noise would be meaningless); ``r = gamma/beta``, ``L_eff = C_L /
    (C_l_beta beta + C_l_gamma gamma)`` (actual deflections, ``derivatives`` or the problem's; also NaN where that
    denominator vanishes to rounding) and ``L_eff_stick`` are NaN where ``|beta| <``
    :func:`~gearing_opt.optimise.ratios.reference_threshold` (1 % of the full-stick TE travel), where the
    schedule is read as its commands per unit stick. After the contract's columns:
    ``stick``, ``control_power_N_per_deg`` and ``L_eff_stick`` (:mod:`gearing_opt.optimise.ratios`).
    """
    d = derivatives or problem.derivatives
    lam = np.asarray(resp.lam, dtype=float)
    beta, gamma = _snap(resp.beta), _snap(resp.gamma)
    # the ratios over the reference deflection: not where it is small against its travel (ratios.py)
    small = ~(np.abs(beta) >= reference_threshold(problem, BETA_AT_REST)) | (np.abs(beta) <= BETA_AT_REST)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(small, np.nan, gamma / beta)
    lbeta, leff = lift_ratios(d, beta, gamma, resp.cl, resp.lift, beta_at_rest=BETA_AT_REST, rigid_rel_tol=1e-12)
    leff = np.where(small, np.nan, leff)
    cols = {
        "lambda": lam,
        "velocity_m_s": velocity_from_lambda(problem.section, lam),
        "dynamic_pressure_Pa": np.asarray(resp.q, dtype=float),
        "r": r,
        "beta_deg": np.degrees(beta),
        "gamma_deg": np.degrees(gamma),
        "beta_cmd_deg": np.degrees(_snap(resp.beta_cmd)),
        "gamma_cmd_deg": np.degrees(_snap(resp.gamma_cmd)),
        "alpha_deg": np.degrees(resp.alpha),
        "cl": resp.cl,
        "lift_N": resp.lift,
        "L_beta_N_per_deg": lbeta,
        "L_eff": leff,
        "plunge_m": resp.plunge,
        "te_hinge_moment_Nm": resp.te_hinge_moment,
        "le_hinge_moment_Nm": resp.le_hinge_moment,
        "status": list(status),
        "active_constraints": [";".join(a) for a in active],
        # after the contract's columns (ratios.py): +1/-1 rigid-lift sense, lift / full-stick TE travel, stick * L_eff
        "stick": stick_direction(d, beta, gamma),
        "control_power_N_per_deg": control_power_per_deg(resp.lift, full_stick_travel(problem)),
        "L_eff_stick": np.where(small, np.nan, lift_effectiveness_stick(d, beta, gamma, resp.cl)),
    }
    return Table(cols, [*SCHEDULE_COLUMNS, "stick", "control_power_N_per_deg", "L_eff_stick"])


def package_versions() -> dict[str, str]:
    """Versions of gearing_opt and the numerical packages it used (a copy of the cached look-up)."""
    return dict(_package_versions())


@functools.cache
def _package_versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    from .. import __version__

    out = {"gearing_opt": __version__}
    for pkg in ("numpy", "scipy", "pandas", "cvxpy", "clarabel", "casadi"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def shadow_price_summary(problem: "Problem", prices: Mapping[str, np.ndarray], active: Sequence[Sequence[str]],
                         objective_unit: str = "N") -> dict[str, Any]:
    """Shadow prices per limit: objective gained per degree (angle limits), per N m (torque) or per
    unit (cl_max), at the points where the limit binds (None elsewhere).

    ``prices`` are in objective units per SI unit of the limit [N/rad, N/(N m), N]; an
    ``objective_unit`` of ``"deg"`` means the objective was an angle in [rad] (min-effort's |gamma|).
    """
    units = {s.name: s.unit for s in limit_specs(problem)}
    out: dict[str, Any] = {}
    for name, v in prices.items():
        unit = units.get(name)
        if unit is None:
            continue
        bind = np.array([name in a for a in active], dtype=bool)
        if not bind.any():
            continue
        vals = np.where(bind, np.asarray(v, dtype=float), np.nan)
        if unit == "rad":
            vals = vals * (math.pi / 180.0)
        if objective_unit == "deg":
            vals = vals * (180.0 / math.pi)
        per = {"rad": "deg", "-": "unit of C_L", "N m": "N m"}[unit]
        out[name] = {"unit": f"{objective_unit} per {per}", "values": vals}
    return out


def _safe(fn: Callable[..., Any], *args: Any) -> float:
    try:
        return float(fn(*args))
    except ValueError:  # the closed form has no finite value for these derivatives
        return math.nan


def build_result(problem: "Problem", lam: np.ndarray, resp: StaticResponse, status: Sequence[str],
                 active: Sequence[Sequence[str]], solver_name: str, solver_status: str, solve_time: float,
                 extra_summary: Mapping[str, Any] | None = None, *,
                 lambda_divergence_effective: float | None = None,
                 scenarios: "Table | pd.DataFrame | None" = None,
                 baseline_derivatives: "Derivatives | None" = None,
                 shadow_objective_unit: str = "N",
                 schedule: "Table | pd.DataFrame | None" = None,
                 price_binding: Sequence[Sequence[str]] | None = None,
                 linear: "tuple[LinearAeroelasticSystem, OutputMaps | None] | None" = None) -> Result:
    """Assemble the :class:`Result`: schedule, baselines, summary.

    Parameters
    ----------
    problem : Problem
    lam : ndarray (n,)              the schedule [-]
    resp : StaticResponse           the reported response at every point (NaN where not solved)
    status, active : per point      status string, binding/conflicting limit names
    solver_name, solver_status : str
    solve_time : float              [s] (goes under ``summary["timing"]``)
    extra_summary : mapping         more summary keys; ``"shadow_prices"`` (limit -> per-point
                                    array, SI) is converted by :func:`shadow_price_summary`
    lambda_divergence_effective : float, optional   computed from the problem when omitted
    scenarios : DataFrame, optional  robust-max-lift's scenarios table
    baseline_derivatives : Derivatives, optional    derivative set of the baselines
    shadow_objective_unit : "N" (lift objectives) or "deg" (min-effort's |gamma|)
    schedule : DataFrame, optional  a prebuilt schedule table (robust: the worst scenario's rows)
    price_binding : per point limit names used to select shadow prices (default ``active``)
    linear : (system, maps), optional  the schedule's two-surface system and its output maps at the points it
                                    solved, reused by the linear baselines (:func:`~.baselines.baseline_table`)
    """
    lde = lambda_divergence_effective if lambda_divergence_effective is not None else _lde(problem)
    d = baseline_derivatives or problem.derivatives
    margin = problem.limits.divergence_margin
    if schedule is None:
        schedule = schedule_table(problem, resp, status, active, derivatives=d)
    baselines = baseline_table(problem, np.asarray(lam, float), status, derivatives=baseline_derivatives,
                               linear=linear)
    extra = dict(extra_summary or {})
    prices = extra.pop("shadow_prices", {})
    # every status the te/le optimisers write (no unbounded point)
    counts = {s.value: int(sum(1 for x in status if x == s)) for s in Status if s is not Status.UNBOUNDED}
    summary: dict[str, Any] = {
        "name": problem.name,
        "description": problem.description,
        "objective": problem.schedule.objective,
        "derivatives": problem.derivatives.as_dict(),
        "derivatives_source": problem.derivatives.source,
        "hinge_source": problem.derivatives.hinge_source,
        "baseline_derivatives_source": d.source,
        "lambda_divergence": lambda_divergence(problem.derivatives, problem.section.e_over_c),
        "lambda_divergence_effective": lde,
        "divergence_margin": margin,
        "lambda_limit": (1.0 - margin) * lde,
        "gearing_reversal_free": _safe(gearing_reversal_free, d),
        "gearing_rigid": _safe(gearing_rigid, d, problem.section.e_over_c),
        "baselines": {name: {"r": r} for name, r in baseline_gearings(problem, d)},
        "lambda_reversal": baseline_reversal(problem, d),
        "solver": {"name": solver_name, "status": solver_status},
        "status_counts": counts,
        "shadow_prices": shadow_price_summary(problem, prices, active if price_binding is None else price_binding,
                                              shadow_objective_unit),
        "versions": package_versions(),
    }
    summary.update(extra)
    summary["timing"] = {"solve_s": float(solve_time), **extra.get("timing", {})}
    return Result(problem=problem, schedule=schedule, baselines=baselines,  # type: ignore[arg-type]  # Tables, read
                  scenarios=scenarios, summary=to_python(summary))  # type: ignore[arg-type]  # as DataFrames


def _lde(problem: "Problem") -> float:
    return lambda_divergence_effective(problem)

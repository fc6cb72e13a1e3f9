"""``schedule.csv`` columns by surface name (issue 10).

Per surface ``s`` (in the problem's order): ``<s>_deg`` (actual deflection), ``<s>_cmd_deg`` (command),
``<s>_hinge_moment_Nm`` (empty where its hinge slopes are unknown) and ``<s>_gearing`` = delta_s /
delta_reference (actual deflections; empty where the reference is at rest, ``|delta_ref| <=``
:data:`~gearing_opt.optimise.assemble.BETA_AT_REST`, and where the point is not solved).

- n-surface problems: :func:`surfaces_schedule_frame` -- ``lambda, velocity_m_s, dynamic_pressure_Pa,
  lift_N, cl, alpha_deg, status, active_constraints``, then the per-surface columns, then ``plunge_m``
  (finite ``k_h``), ``lift_target_N`` (min-effort) and ``pointwise_lift_N`` (with ``deflection_rate_deg``: the
  lift of the same schedule without the rate rows, as the te/le files'); robust-max-lift: the nominal
  scenario's columns, then ``worst_lift_N`` (the smallest scenario lift) and ``worst_scenario`` (the scenario
  that has it).
- robust-max-lift's ``scenarios.csv``: :func:`surfaces_scenarios_frame` -- ``scenario``, then the columns of
  ``schedule.csv`` for that scenario's response (``active_constraints``: its own binding limits), scenario by
  scenario (long format; the te/le ``scenarios.csv`` likewise).
- n-surface baselines: :func:`surfaces_baselines_frame` (``baselines.csv``, long format) -- ``baseline, lambda,
  dynamic_pressure_Pa, stick, lift_N``, ``<s>_deg`` per surface (actual deflections), ``binding`` (the limits
  fixing the baseline's magnitude, ``;``-joined; ``excluded-divergence`` / ``excluded-flutter`` where the point is
  not solved, ``unbounded`` where no limit sees the gearing), ``control_power_N_per_deg`` = lift over the
  reference's full travel in degrees (:func:`reference_travel`).
- the te/le shorthand: :func:`with_shorthand_surface_columns` appends ``te_deg, te_cmd_deg, te_gearing,
  le_deg, le_cmd_deg, le_gearing`` after every existing column (``le_gearing`` is ``r``; the hinge-moment columns
  ``te_hinge_moment_Nm``, ``le_hinge_moment_Nm`` exist already); nothing else changes.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from ..optimise.assemble import BETA_AT_REST
from ..optimise.ratios import control_power_per_deg, snap_deflection
from ..table import Table, numbers

if TYPE_CHECKING:
    import pandas as pd

    from ..optimise.surfaces.schedule import SurfacesResult
    from ..files.surfaces import SurfacesProblem

__all__ = ["SURFACES_FIRST_COLUMNS", "SURFACE_COLUMN_SUFFIXES", "surface_columns", "surfaces_schedule_frame",
           "with_shorthand_surface_columns", "gearing", "BASELINES_FIRST_COLUMNS", "BASELINES_LAST_COLUMNS",
           "surfaces_baselines_frame", "reference_travel", "surfaces_scenarios_frame"]

#: the leading columns of an n-surface ``schedule.csv``
SURFACES_FIRST_COLUMNS: tuple[str, ...] = ("lambda", "velocity_m_s", "dynamic_pressure_Pa", "lift_N", "cl",
                                           "alpha_deg", "status", "active_constraints")
#: the leading columns of an n-surface ``baselines.csv`` (then ``<s>_deg`` per surface, then the last ones)
BASELINES_FIRST_COLUMNS: tuple[str, ...] = ("baseline", "lambda", "dynamic_pressure_Pa", "stick", "lift_N")
BASELINES_LAST_COLUMNS: tuple[str, ...] = ("binding", "control_power_N_per_deg")
#: the per-surface columns, ``<name><suffix>``, in this order
SURFACE_COLUMN_SUFFIXES: tuple[str, ...] = ("_deg", "_cmd_deg", "_hinge_moment_Nm", "_gearing")


def surface_columns(names: tuple[str, ...]) -> tuple[str, ...]:
    """Every per-surface column name of ``names``, surface by surface."""
    return tuple(f"{n}{suffix}" for n in names for suffix in SURFACE_COLUMN_SUFFIXES)


def gearing(delta: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """delta / reference [-], NaN where ``|reference| <= BETA_AT_REST`` [rad] or either is NaN."""
    d, ref = np.asarray(delta, float), np.asarray(reference, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(ref) > BETA_AT_REST, d / ref, np.nan)


def surfaces_schedule_frame(res: "SurfacesResult") -> "pd.DataFrame":
    """``schedule.csv`` of an n-surface result (module docstring)."""
    import pandas as pd

    p, sysm = res.problem, res.system
    cols: dict[str, object] = {
        "lambda": p.lambdas, "velocity_m_s": p.velocity, "dynamic_pressure_Pa": p.q,
        "lift_N": res.output("lift"), "cl": res.output("cl"), "alpha_deg": np.degrees(res.output("alpha")),
        "status": list(res.status), "active_constraints": [";".join(a) for a in res.active],
    }
    ref = res.output(p.reference)
    nan = np.full(p.lambdas.shape, np.nan)
    for s in p.surfaces:
        delta = res.output(s.name)
        cols[f"{s.name}_deg"] = np.degrees(delta)
        cols[f"{s.name}_cmd_deg"] = np.degrees(res.output(f"{s.name}_cmd"))
        hinge = f"{s.name}_hinge_moment"
        cols[f"{s.name}_hinge_moment_Nm"] = res.output(hinge) if hinge in sysm.outputs else nan
        cols[f"{s.name}_gearing"] = gearing(delta, ref)
    if "plunge" in sysm.outputs:
        cols["plunge_m"] = res.output("plunge")
    if res.target is not None:
        cols["lift_target_N"] = res.target
    if res.pointwise_lift is not None:
        cols["pointwise_lift_N"] = res.pointwise_lift
    if res.scenarios:
        cols["worst_lift_N"] = res.worst_lift
        cols["worst_scenario"] = ["" if w is None else w for w in res.worst_scenario]
    return pd.DataFrame(cols)


def surfaces_scenarios_frame(res: "SurfacesResult") -> "pd.DataFrame":
    """robust-max-lift's ``scenarios.csv`` (module docstring); an empty frame for the other objectives."""
    import pandas as pd

    frames = []
    for sc in res.scenarios:
        one = dataclasses.replace(res, system=sc.system, values=sc.values, active=sc.active, scenarios=())
        f = surfaces_schedule_frame(one)
        f.insert(0, "scenario", sc.name)
        frames.append(f)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame({"scenario": []})


_Frame = TypeVar("_Frame", "pd.DataFrame", Table)


def with_shorthand_surface_columns(schedule: _Frame) -> _Frame:
    """A te/le schedule (a DataFrame or a :class:`~gearing_opt.table.Table`, returned as the same) with the
    per-surface columns appended (module docstring); the others untouched."""
    if "beta_deg" not in schedule.columns:
        return schedule
    out = schedule.select(schedule.columns) if isinstance(schedule, Table) else schedule.copy()
    r = numbers(out, "r")  # gamma / beta, NaN where the TE is at rest
    for name, deg, cmd, g in (("te", "beta_deg", "beta_cmd_deg", np.where(np.isfinite(r), 1.0, np.nan)),
                              ("le", "gamma_deg", "gamma_cmd_deg", r)):
        out[f"{name}_deg"] = out[deg]
        out[f"{name}_cmd_deg"] = out[cmd]
        out[f"{name}_gearing"] = g
    return out


def reference_travel(problem: "SurfacesProblem") -> float:
    """The reference's full travel T [rad] every control power divides by (te/le's full-stick travel): ``held``
    for the held objectives, else the reference's deflection limit, else its command limit; NaN if none."""
    if problem.holds_reference and problem.held:
        return abs(float(problem.held))
    bounds = {lim.output: lim.bound for lim in problem.limits}
    for name in (problem.reference, f"{problem.reference}_cmd"):
        if name in bounds:
            return float(bounds[name])
    return float("nan")


def surfaces_baselines_frame(res: "SurfacesResult") -> "pd.DataFrame":
    """``baselines.csv`` of an n-surface result (module docstring), one row per (baseline, grid point)."""
    import pandas as pd

    p = res.problem
    n = p.lambdas.shape[0]
    travel = reference_travel(p)
    excluded = [st if st.startswith("excluded") else "" for st in res.status]
    frames = []
    for b in res.baselines:
        fin = np.isfinite(b.magnitude)
        cols: dict[str, object] = {"baseline": [b.label] * n, "lambda": p.lambdas, "dynamic_pressure_Pa": p.q,
                                   "stick": b.stick, "lift_N": b.output("lift")}
        for s in p.surfaces:
            cols[f"{s.name}_deg"] = np.degrees(snap_deflection(b.output(s.name)))
        cols["binding"] = [excluded[i] or ";".join(b.binding[i]) for i in range(n)]
        cols["control_power_N_per_deg"] = np.where(fin, control_power_per_deg(b.output("lift"), travel), np.nan)
        frames.append(pd.DataFrame(cols))
    columns = [*BASELINES_FIRST_COLUMNS, *(f"{s.name}_deg" for s in p.surfaces), *BASELINES_LAST_COLUMNS]
    if not frames:
        return pd.DataFrame({c: [] for c in columns})
    return pd.concat(frames, ignore_index=True)[columns]

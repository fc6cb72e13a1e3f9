"""What a te/le schedule relies on near its limits: the response of the commands it flies under an error in
the dynamic pressure and under the paper's other derivative set.

A controller that reads the airspeed wrong flies the commands of the point it believes it is at: at a grid
point lambda the true pressure is lambda (1 + e) for a relative error e in q (an airspeed error of about e / 2,
since q ~ U^2). The schedule's servo commands are held and the static equilibrium is solved again at
lambda (1 - e) and lambda (1 + e), and with the other column of the paper's Table 2 (``paper-numerical`` <->
``paper-experimental``; the problem's hinge-moment coefficients kept, as robust scenarios keep them).

``e`` is the problem's ``[limits] q_margin`` where it states one (the schedule is then certified to meet
every limit over that error, so the table shows how close it comes), else :data:`REPORTED_Q_ERROR` (2 % in
q, about 1 % in airspeed), named as such wherever it is reported.

Only the linear lift model of a te/le section is evaluated (:func:`reliance` returns None otherwise); the
other derivative set exists only for the paper's two sets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..aero.paper import paper_derivatives
from ..table import column
from .equilibrium import SectionModel
from .response import StaticResponse, response_from_model

if TYPE_CHECKING:
    import pandas as pd

    from ..files.spec import Problem
    from ..table import Table

__all__ = ["REPORTED_Q_ERROR", "OTHER_SET", "Reliance", "reliance"]

#: relative error in q reported where the file states no ``q_margin``: 2 % (about 1 % in airspeed)
REPORTED_Q_ERROR = 0.02

#: the paper's other derivative column
OTHER_SET = {"paper-numerical": "paper-experimental", "paper-experimental": "paper-numerical"}

#: (quantity, column, its limit's attribute of ``problem.limits`` [rad, or - for cl_max] or ``problem.actuators``
#: [N m], in degrees?); the actual deflections only with compliant servos (rigid ones fly their commands)
QUANTITIES: tuple[tuple[str, str, str, bool], ...] = (
    ("alpha", "alpha_deg", "alpha", True),
    ("le_incidence", "le_incidence_deg", "le_incidence", True),
    ("te_deflection", "beta_deg", "te_deflection", True),
    ("le_deflection", "gamma_deg", "le_deflection", True),
    ("cl", "cl", "cl_max", False),
    ("te_hinge_moment", "te_hinge_moment_Nm", "te_torque_limit", False),
    ("le_hinge_moment", "le_hinge_moment_Nm", "le_torque_limit", False),
)


@dataclass(frozen=True)
class Reliance:
    """The response of a schedule's commands at every optimal point (one row per point).

    ``table`` columns: ``lambda``, ``active_constraints``, then per quantity ``<q>`` (nominal), ``<q>_q_error``
    (the larger magnitude of the two signed values at lambda (1 -/+ e)) and ``<q>_other_set``, in degrees
    (``..._deg``), N m (``..._Nm``) or - (``cl``), and ``lift_N``, ``lift_N_q_error`` (the smaller of the two),
    ``lift_N_other_set``. ``limits`` gives each quantity's limit (deg, N m or -; None where not enforced). The
    actual deflections (``beta_deg``, ``gamma_deg``) are columns with compliant servos only, ``cl`` where
    ``cl_max`` is enforced."""

    q_error: float
    q_error_stated: bool
    other_set: str | None
    limits: dict[str, float | None]
    columns: dict[str, np.ndarray]  # the table's columns, in order

    @property
    def table(self) -> "pd.DataFrame":
        import pandas as pd

        return pd.DataFrame(self.columns)

    def worst(self) -> dict[str, Any]:
        """summary.json's ``reliance``: per quantity the largest magnitude under each perturbation, where, and
        how many points then exceed the limit; the smallest lift ratio under each."""
        t, lam = self.columns, self.columns["lambda"]
        out: dict[str, Any] = {"q_error": self.q_error, "q_error_stated": self.q_error_stated,
                               "airspeed_error": math.sqrt(1.0 + self.q_error) - 1.0,
                               "other_set": self.other_set, "points": int(lam.size), "quantities": {}}
        if not lam.size:
            return out
        for name, col, _attr, _deg in QUANTITIES:
            if col not in t:
                continue
            lim = self.limits.get(name)
            k = int(np.nanargmax(np.abs(t[col])))
            entry: dict[str, Any] = {"column": col, "limit": lim,
                                     "nominal": {"value": float(t[col][k]), "lambda": float(lam[k])}}
            for tag in ("q_error", "other_set"):
                mag = np.abs(t[f"{col}_{tag}"])
                if np.isnan(mag).all():
                    continue
                k = int(np.nanargmax(mag))
                entry[tag] = {"value": float(t[f"{col}_{tag}"][k]), "lambda": float(lam[k]),
                              "points_over_limit": None if lim is None else int(np.sum(mag > lim * (1 + 1e-9)))}
            out["quantities"][name] = entry
        nominal = t["lift_N"]
        lifting = nominal > 1e-9 * max(float(np.max(np.abs(nominal))), 1e-300)
        for tag in ("q_error", "other_set"):
            ratio = np.where(lifting, t[f"lift_N_{tag}"] / np.where(lifting, nominal, 1.0), np.nan)
            if not np.isnan(ratio).all():
                k = int(np.nanargmin(ratio))
                out[f"lift_ratio_{tag}"] = {"value": float(ratio[k]), "lambda": float(lam[k])}
        return out


def _quantities(problem: "Problem") -> tuple[tuple[str, str, str, bool], ...]:
    """The quantities reported for this problem: the actual deflections with compliant servos, C_L with cl_max."""
    skip = set()
    if math.isinf(problem.actuators.te_stiffness):
        skip.add("te_deflection")
    if math.isinf(problem.actuators.le_stiffness):
        skip.add("le_deflection")
    if problem.limits.cl_max is None:
        skip.add("cl")
    return tuple(q for q in QUANTITIES if q[0] not in skip)


def _limits(problem: "Problem") -> dict[str, float | None]:
    lim = problem.limits
    act = problem.actuators
    out: dict[str, float | None] = {}
    for name, _col, attr, deg in _quantities(problem):
        v = getattr(lim, attr) if hasattr(lim, attr) else getattr(act, attr)
        if v is None or not math.isfinite(float(v)):
            out[name] = None
        else:
            out[name] = math.degrees(float(v)) if deg else float(v)
    if not getattr(lim, "torque", True):
        out["te_hinge_moment"] = out["le_hinge_moment"] = None
    return out


def _values(r: StaticResponse) -> dict[str, np.ndarray]:
    return {"alpha_deg": np.degrees(r.alpha), "le_incidence_deg": np.degrees(r.le_incidence),
            "beta_deg": np.degrees(r.beta), "gamma_deg": np.degrees(r.gamma), "cl": np.asarray(r.cl, dtype=float),
            "te_hinge_moment_Nm": np.asarray(r.te_hinge_moment, dtype=float),
            "le_hinge_moment_Nm": np.asarray(r.le_hinge_moment, dtype=float),
            "lift_N": np.asarray(r.lift, dtype=float)}


def reliance(problem: "Problem", schedule: "pd.DataFrame | Table") -> Reliance | None:
    """The response of ``schedule``'s commands (``beta_cmd_deg``, ``gamma_cmd_deg``) at its optimal points (the
    limits that bind there in ``active_constraints``; a point bound only over its ``q_margin`` is listed too) under
    the q error and the other derivative set; None for a nonlinear lift model, for robust-max-lift (its scenarios
    are its perturbations) or a schedule without commands. The other set replaces every lift and moment derivative
    (``[aero]`` overrides of them too); the hinge coefficients are kept."""
    if (problem.aero.lift_model != "linear" or problem.schedule.objective == "robust-max-lift"
            or "beta_cmd_deg" not in schedule.columns):
        return None
    stated = float(problem.limits.q_margin or 0.0) > 0.0
    e = float(problem.limits.q_margin) if stated else REPORTED_Q_ERROR
    rows = column(schedule, "status") == "optimal"
    lam = column(schedule, "lambda").astype(float)[rows]
    b = np.radians(column(schedule, "beta_cmd_deg").astype(float)[rows])
    g = np.radians(column(schedule, "gamma_cmd_deg").astype(float)[rows])
    n = lam.size
    model = SectionModel.from_problem(problem)  # the three pressures in one solve
    both = _values(response_from_model(model, np.concatenate([lam, lam * (1 - e), lam * (1 + e)]), np.tile(b, 3),
                                       np.tile(g, 3)))
    nominal, low, high = ({k: v[j * n:(j + 1) * n] for k, v in both.items()} for j in range(3))
    other = OTHER_SET.get(problem.aero.source)
    alt: dict[str, np.ndarray] | None = None
    if other is not None:
        d = paper_derivatives(other).with_hinge(problem.derivatives, problem.derivatives.hinge_source)
        alt = _values(response_from_model(SectionModel.from_problem(problem, derivatives=d), lam, b, g))
    active = column(schedule, "active_constraints").astype(object)[rows]
    data: dict[str, Any] = {"lambda": lam, "active_constraints": np.array(["" if a != a or a is None else str(a)
                                                                            for a in active], dtype=object)}
    for col in (*(q[1] for q in _quantities(problem)), "lift_N"):
        data[col] = nominal[col]
        if col == "lift_N":
            data[f"{col}_q_error"] = np.minimum(low[col], high[col])
        else:
            data[f"{col}_q_error"] = np.where(np.abs(high[col]) >= np.abs(low[col]), high[col], low[col])
        data[f"{col}_other_set"] = alt[col] if alt is not None else np.full(lam.shape, np.nan)
    return Reliance(q_error=e, q_error_stated=stated, other_set=other, limits=_limits(problem), columns=data)

"""The friction dead band in the schedule (issue 11 item 4): points whose control power friction could hide.

For a problem with an ``[inertia]`` table, the paper's static lift measurement (the plunge spring's
displacement, Eq. 1a) can hold anywhere inside the band that Coulomb friction on plunge and pitch allows
(:func:`gearing_opt.dynamics.friction_band`). Its half-width ``lift_hidden_N`` does not depend on the
commands. A schedule point flown from rest to full stick changes the measured lift by ``lift_N``; spread
over the full-stick TE travel T (:func:`~gearing_opt.optimise.ratios.full_stick_travel`, the reference of every
control-power curve) that is the point's control power ``lift_N / T_deg`` [N/deg]. The band hides
``lift_hidden_N / T_deg`` per degree of that travel. A point whose control power is below that (equivalently
``|lift_N| < lift_hidden_N``) is ``friction_masked``: one static measurement of it cannot tell its lift from
friction (the paper's low-q measurement problem, its Fig. 3 and Sec. "Results").

Columns added to ``schedule.csv`` (after the schedule's own columns, before the per-surface ``te_*``/``le_*``
columns), empty where the point is excluded:

- ``friction_hidden_lift_N``: the band's half-width in measured lift [N];
- ``friction_hidden_lift_N_per_deg``: that per degree of the full-stick TE travel [N/deg] (empty when the problem
  gives no travel);
- ``friction_masked``: 1 where ``|lift_N| < friction_hidden_lift_N`` (so ``|control_power_N_per_deg| <
  friction_hidden_lift_N_per_deg``), else 0.

``summary["friction_band"]``: ``points_masked``, ``lambda_masked`` (the masked points' lambda range, or
null), ``hidden_lift_N`` (min, max over the points), ``plunge_friction_force_N``,
``pitch_friction_moment_Nm`` (the Coulomb limits used: docs/dynamics.md, "Friction normal loads").
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ...dynamics.model import dynamic_model
from ...dynamics.simulate import friction_band
from ...options import EXCLUDED_STATUSES
from ..ratios import full_stick_travel

if TYPE_CHECKING:
    from ..result import Result

__all__ = ["add_friction_columns", "FRICTION_COLUMNS"]

FRICTION_COLUMNS: tuple[str, ...] = ("friction_hidden_lift_N", "friction_hidden_lift_N_per_deg", "friction_masked")



def add_friction_columns(result: "Result") -> "Result":
    """``result`` with the friction columns and ``summary["friction_band"]``; unchanged without ``[inertia]``."""
    problem = result.problem
    if getattr(problem, "inertia", None) is None:
        return result
    s = result.schedule.copy()
    n = len(s)
    hidden = np.full(n, np.nan)
    per_deg = np.full(n, np.nan)
    masked = np.full(n, np.nan)
    lam = s["lambda"].to_numpy(dtype=float)
    travel_deg = math.degrees(full_stick_travel(problem))
    lift = s["lift_N"].to_numpy(dtype=float)
    bc = np.radians(s["beta_cmd_deg"].to_numpy(dtype=float))
    gc = np.radians(s["gamma_cmd_deg"].to_numpy(dtype=float))
    status = s["status"].astype(str).to_numpy()
    for i in range(n):
        if status[i] in EXCLUDED_STATUSES or not math.isfinite(lift[i]):
            continue
        try:
            band = friction_band(problem, float(lam[i]), (float(bc[i]), float(gc[i])))
        except np.linalg.LinAlgError:  # at a divergence pressure (excluded points never get here)
            continue
        hidden[i] = band.lift_hidden_N
        per_deg[i] = hidden[i] / travel_deg  # NaN when the problem gives no travel
        masked[i] = float(abs(lift[i]) < hidden[i])
    s["friction_hidden_lift_N"] = hidden
    s["friction_hidden_lift_N_per_deg"] = per_deg
    s["friction_masked"] = masked
    m = dynamic_model(problem)
    is_masked = masked == 1.0
    found = hidden[np.isfinite(hidden)]
    summary = dict(result.summary)
    summary["friction_band"] = {
        "points_masked": int(is_masked.sum()),
        "lambda_masked": [float(lam[is_masked].min()), float(lam[is_masked].max())] if is_masked.any() else None,
        "hidden_lift_N": [float(found.min()), float(found.max())] if found.size else None,
        "plunge_friction_force_N": float(m.plunge_friction_force),
        "pitch_friction_moment_Nm": float(m.pitch_friction_moment),
    }
    return replace(result, schedule=s, summary=summary)

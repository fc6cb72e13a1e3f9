"""Fixed-gearing baselines of an n-surface section (``[[surface]]`` files), over its system.

Gearings (actual deflections; ratios to the reference surface, the reference 1 -- or, for a surface alone, that
surface 1 and the others 0), in this order:

1. ``<reference> alone`` (the analogue of the te/le shorthand's r = 0), then ``<s> alone`` for every other surface;
2. the moment-cancelling gearing (more than one surface): the least-squares (minimum-norm) ratios ``g_o`` of the
   other surfaces with ``sum_s cm_s g_s = 0``, ``g_ref = 1`` -- the surfaces then load the section through lift
   at the quarter chord only, as an incidence change does, so its lift cannot reverse (the section analogue of
   the wing's :func:`~gearing_opt.wing.analysis.reversal_free_gearing` and of te/le's -C_m_beta / C_m_gamma).
   Labelled ``reversal-free`` only where :func:`gearing_reversal_lambda` finds no reversal below the system's
   divergence (so a section whose other surfaces carry no moment says ``least-moment (reverses)``);
3. ``compare <k>``: the ``[compare] gearing`` entries.

Reversal of an actual gearing g (any servo: the deflections are prescribed, only the pitch equation responds):
with ``L = sum cl_s g_s``, ``M = sum cm_s g_s`` the lift per unit magnitude is proportional to
``L + lambda (C_l_alpha M - L C_m_alpha)`` over the pitch factor ``1 - lambda (e/c C_l_alpha + C_m_alpha)``,
so it vanishes at ``lambda_REV = -L / (C_l_alpha M - L C_m_alpha)`` -- Eq. 7 of the paper for a single TE
surface -- counted only below both the system's divergence and the pitch factor's pole (with compliant servos
the system may diverge later than the section with prescribed deflections: past that pole no command holds the
gearing); inf otherwise.

Every baseline obeys the schedule's limits (:func:`~gearing_opt.optimise.fixed_gearing.fixed_gearing_baseline`):
at the grid points, at the ``q_margin`` samples and between points when the problem sets them; for the held
objectives (max-control-power, min-effort) the reference's |actual deflection| is also capped at ``held``
(binding ``held_deg``), so the baseline flies the reference at the schedule's held deflection wherever the other
limits allow it -- like with like, as te/le's ``[schedule] te_deflection_deg`` cap. A surface-alone baseline of
another surface is not capped (its reference is at rest). The sign of each baseline is chosen for the larger lift
at each point (the stick may reverse); ``stick`` is relative to the rigid section's lift ``S sum cl_s g_s``.
"""

from __future__ import annotations

import math

import numpy as np

from ...files.surfaces import SurfacesProblem
from ...system.linear import LinearAeroelasticSystem, OutputMaps
from ..pair_rows import interior_samples, pairs_of
from ..fixed_gearing import FixedGearing, baseline_grid, fixed_gearing_baseline

__all__ = ["surfaces_baseline_gearings", "gearing_reversal_lambda", "solve_surfaces_baselines", "HELD_CAP_NAME",
           "REVERSAL_FREE", "LEAST_MOMENT"]

#: binding name of the held-reference cap (held objectives)
HELD_CAP_NAME = "held_deg"
#: labels of the moment-cancelling gearing: no reversal below divergence, or one
REVERSAL_FREE = "reversal-free"
LEAST_MOMENT = "least-moment (reverses)"


def gearing_reversal_lambda(problem: SurfacesProblem, gearing: dict[str, float],
                            lambda_divergence: float = math.inf) -> float:
    """lambda_REV [-] of an actual gearing (module docstring); inf where it does not reverse below
    ``lambda_divergence``."""
    sec = problem.section
    lift = sum(s.cl * gearing.get(s.name, 0.0) for s in problem.surfaces)
    moment = sum(s.cm * gearing.get(s.name, 0.0) for s in problem.surfaces)
    den = sec.cl_alpha * moment - lift * sec.cm_alpha
    lam = -lift / den if den != 0 else math.inf
    pitch = sec.e_over_c * sec.cl_alpha + sec.cm_alpha  # prescribed deflections: the pitch equation's pole
    pole = 1.0 / pitch if pitch > 0 else math.inf
    return lam if 0 < lam < min(lambda_divergence, pole) else math.inf


def _moment_free(problem: SurfacesProblem) -> dict[str, float] | None:
    """The least-squares moment-cancelling gearing, None for one surface or where it is the reference alone."""
    ref = problem.reference
    others = [s for s in problem.surfaces if s.name != ref]
    if not others:
        return None
    cm_ref = problem.surfaces[problem.names.index(ref)].cm
    sol, *_ = np.linalg.lstsq(np.array([[s.cm for s in others]]), np.array([-cm_ref]), rcond=None)
    if not np.any(sol):
        return None
    g = {s.name: 0.0 for s in problem.surfaces}
    g[ref] = 1.0
    g.update({s.name: float(v) for s, v in zip(others, sol)})
    return g


def surfaces_baseline_gearings(problem: SurfacesProblem,
                               lambda_divergence: float = math.inf) -> tuple[tuple[str, dict[str, float]], ...]:
    """(label, gearing by surface name) of every baseline, in the order of the module docstring."""
    names = problem.names
    order = [problem.reference] + [n for n in names if n != problem.reference]
    out: list[tuple[str, dict[str, float]]] = [(f"{n} alone", {m: float(m == n) for m in names}) for n in order]
    free = _moment_free(problem)
    if free is not None:
        rev = gearing_reversal_lambda(problem, free, lambda_divergence)
        out.append((REVERSAL_FREE if math.isinf(rev) else LEAST_MOMENT, free))
    out += [(f"compare {k + 1}", dict(g)) for k, g in enumerate(problem.compare)]
    return tuple(out)


def solve_surfaces_baselines(problem: SurfacesProblem, system: LinearAeroelasticSystem, included: np.ndarray,
                             lambda_divergence: float = math.inf, maps: OutputMaps | None = None
                             ) -> tuple[FixedGearing, ...]:
    """Every baseline of the problem on its grid (``included``: the points the schedule solves; ``maps``: the
    schedule's output maps, reused where they are at those points)."""
    inc = np.asarray(included, dtype=bool)
    idx = np.flatnonzero(inc)
    between = problem.between_points
    samples = interior_samples(problem.lambdas[idx], pairs_of(idx)) if between else 0
    known = maps is not None and np.array_equal(maps.q, problem.q[idx])
    grid = baseline_grid(system, problem.q, problem.limits, inc, q_margin=problem.q_margin,
                         between_samples=samples, maps=maps if known else None)
    held = problem.holds_reference and problem.held is not None
    cap = (problem.reference, abs(float(problem.held))) if held and problem.held else None
    area = problem.section.area
    out = []
    for label, g in surfaces_baseline_gearings(problem, lambda_divergence):
        vec = np.array([g[n] for n in system.inputs])
        rigid = area * sum(s.cl * g[s.name] for s in problem.surfaces)
        out.append(fixed_gearing_baseline(grid, vec, objective="lift", kind="actual", cap=cap,
                                          cap_name=HELD_CAP_NAME, orientation=1.0 if rigid >= 0 else -1.0,
                                          label=label))
    return tuple(out)

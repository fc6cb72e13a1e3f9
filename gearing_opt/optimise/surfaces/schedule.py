"""Schedules of an n-surface section problem (``[[surface]]`` files) through :func:`solve_system_lp` (issue 10).

Objectives of the file -> the system optimiser:

- ``max-lift`` -> ``max-output`` of ``lift``, every command free;
- ``max-control-power`` -> ``max-output-held``: the reference surface's actual deflection held at
  ``held``, lift maximised;
- ``min-effort`` -> ``min-effort``: reference held, the smallest sum of ``|delta_s|`` of the other
  surfaces with ``lift >= target q S cl_ref held`` (the rigid section's lift of the reference alone);
- ``robust-max-lift`` -> ``max-min-output`` over the scenarios stacked as one system
  (:mod:`gearing_opt.optimise.surfaces.robust`): every limit in every scenario, the smallest scenario lift
  maximised; ``system``, ``values`` and ``active`` are then the nominal scenario's (``active`` names
  ``<limit>@<scenario>``), ``scenarios`` holds each scenario's response and ``lambda_divergence`` is the
  smallest scenario's.

Points are excluded as by :mod:`gearing_opt.optimise.margin` for the te/le problems: ``excluded-divergence``
above ``(1 - divergence_margin)`` times the system's divergence lambda, ``excluded-flutter`` above
``(1 - flutter_margin) flutter_lambda`` (both at lambda (1 + q_margin)); the rest are solved in one call and every
solved point is certified by the system's own solve (``solve_system_lp``).

Continuity (docs/schedule.md, as the te/le files): the schedule is piecewise linear in lambda; with
``between_points`` (default) the limits hold at sampled interior points of every interval, with
``deflection_rate_deg`` every surface's actual deflection moves at most that many degrees per unit lambda
(the held reference's rows are void), with ``q_margin`` every limit also holds at lambda (1 +/- q_margin).
Then the points are one LP (:class:`~gearing_opt.optimise.continuity.SystemContinuity`). With a rate
the same schedule is also solved without the rate rows: ``pointwise_lift`` (the lift the rate gives up).

Baselines (``SurfacesResult.baselines``): the fixed gearings of :mod:`gearing_opt.optimise.surfaces.baselines`
(each surface alone, the moment-cancelling gearing, ``[compare]``) on the same included points and limits.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ...options import SYSTEM_LP_OBJECTIVE_OF as OBJECTIVE_MAP
from ...files.surfaces import SurfacesProblem
from ...system.linear import LinearAeroelasticSystem
from ...system.section import section_system
from ..lp import Backend
from ..margin import exclusion_status
from ...system.stack import scenario_output
from .baselines import solve_surfaces_baselines
from .robust import ScenarioResult, scenario_systems, solve_robust_points
from ..fixed_gearing import FixedGearing
from ..continuity import SystemContinuity
from ..pointwise import SystemLPResult, solve_system_lp

__all__ = ["SurfacesResult", "solve_surfaces", "surfaces_system", "surfaces_continuity", "lift_target",
           "OBJECTIVE_MAP"]



@dataclass(frozen=True, eq=False)  # holds arrays
class SurfacesResult:
    """A solved n-surface schedule (SI units, radians).

    Attributes
    ----------
    problem : SurfacesProblem
    system : LinearAeroelasticSystem
    lp : SystemLPResult or None        the solver's result on the points not excluded (None if all are)
    status : tuple[str, ...]           per grid point: the solver's status or ``excluded-divergence`` /
                                       ``excluded-flutter``
    commands : ndarray (n, m)          [rad], NaN where not solved
    values : ndarray (n, p)            every output of ``system`` [its unit], NaN where not solved
    active : tuple[tuple[str, ...], ...]  binding limits per point (output names; ``target`` for min-effort)
    target : ndarray (n,) or None      min-effort's lift target [N]
    lambda_divergence : float          divergence lambda of the system [-] (inf if none); robust-max-lift:
                                       the smallest over the scenarios
    pointwise_lift : ndarray (n,) or None  with ``deflection_rate_deg``: the lift of the same schedule without
                                       the rate rows (the other limits, between points too, kept) [N]
                                       (robust-max-lift: not computed)
    baselines : tuple[FixedGearing, ...]   the fixed-gearing baselines (module docstring; SI, radians)
    scenarios : tuple[ScenarioResult, ...]   robust-max-lift: every scenario's response, nominal first; else ()
    """

    problem: SurfacesProblem
    system: LinearAeroelasticSystem
    lp: SystemLPResult | None
    status: tuple[str, ...]
    commands: np.ndarray
    values: np.ndarray
    active: tuple[tuple[str, ...], ...]
    target: np.ndarray | None
    lambda_divergence: float
    pointwise_lift: np.ndarray | None = None
    baselines: tuple[FixedGearing, ...] = ()
    scenarios: tuple[ScenarioResult, ...] = ()

    def output(self, name: str) -> np.ndarray:
        """Output ``name`` at every grid point [its unit] (NaN where not solved)."""
        return self.values[:, self.system.find_output(name)]

    def _scenario_lifts(self) -> np.ndarray:
        if not self.scenarios:
            raise ValueError(f"worst_lift and worst_scenario are robust-max-lift's; this result is "
                             f"{self.problem.objective}'s (its lift: output('lift'))")
        return np.stack([sc.output("lift") for sc in self.scenarios])

    @property
    def worst_lift(self) -> np.ndarray:
        """robust-max-lift: the smallest scenario lift at each point [N] (NaN where not solved)."""
        lifts = self._scenario_lifts()
        return np.where(np.all(np.isfinite(lifts), axis=0), np.min(np.nan_to_num(lifts, nan=np.inf), axis=0), np.nan)

    @property
    def worst_scenario(self) -> tuple[str | None, ...]:
        """robust-max-lift: the scenario with the smallest lift at each point (the first where tied), None
        where not solved."""
        lifts = self._scenario_lifts()
        w = np.argmin(np.nan_to_num(lifts, nan=np.inf), axis=0)
        return tuple(self.scenarios[k].name if np.isfinite(lift) else None for k, lift in zip(w, self.worst_lift))


def surfaces_system(problem: SurfacesProblem) -> LinearAeroelasticSystem:
    """The problem's section with its surfaces as a linear aeroelastic system."""
    return section_system(problem.section, problem.surfaces)


def lift_target(problem: SurfacesProblem, q: np.ndarray) -> np.ndarray:
    """min-effort's lift floor [N]: target q S cl_ref held (the reference alone on the rigid section)."""
    ref = problem.surfaces[problem.names.index(problem.reference)]
    held = problem.held if problem.held is not None else 0.0
    return problem.target * np.asarray(q, float) * problem.section.area * ref.cl * held


def _lambda_divergence(problem: SurfacesProblem, system: LinearAeroelasticSystem) -> float:
    sec = problem.section
    return system.divergence_pressure() * sec.area * sec.chord / sec.k_alpha


def _exclusions(problem: SurfacesProblem, lam_div: float) -> tuple[list[str], np.ndarray]:
    """Per grid point the exclusion status ("" where solved; :mod:`.margin`) and the indices of those solved."""
    lam_f = problem.flutter_lambda if problem.flutter_lambda is not None else math.inf
    excl = exclusion_status(problem.lambdas, lam_div, problem.divergence_margin, lam_f, problem.flutter_margin,
                            problem.q_margin)
    return list(excl), np.flatnonzero([s == "" for s in excl])


def surfaces_continuity(problem: SurfacesProblem, lam: np.ndarray,
                        scenarios: tuple[str, ...] = ()) -> SystemContinuity:
    """The coupling of the schedule's points ``lam`` (the included grid points): the schedule variable is
    lambda (rates per unit lambda, samples spaced as the te/le files'), every surface's actual deflection
    rated (not the reference's when it is held: it is constant), between points and the q margin as given.
    ``scenarios``: robust-max-lift's scenario names; the rates then apply to every scenario's deflections
    (the stacked outputs ``<scenario>:<surface>``), as the te/le robust path rates every model's."""
    rate = problem.deflection_rate
    held = problem.holds_reference
    names = [s for s in problem.names if not (held and s == problem.reference)]
    rated = [scenario_output(sc, s) for sc in scenarios for s in names] if scenarios else names
    rates = {} if rate is None else {s: rate for s in rated}
    return SystemContinuity(rates=rates, x=lam, between=problem.between_points, q_margin=problem.q_margin,
                            tie_break=problem.tie_break)


def _solve(problem: SurfacesProblem, system: LinearAeroelasticSystem, idx: np.ndarray,
           target: np.ndarray | None, cont: SystemContinuity, backend: Backend, working_set: bool) -> SystemLPResult:
    held = problem.holds_reference
    return solve_system_lp(system, problem.q[idx], problem.limits, OBJECTIVE_MAP[problem.objective],
                           reference=problem.reference if held else None, held=problem.held if held else None,
                           target=None if target is None else target[idx], divergence_margin=0.0,
                           backend=backend, working_set=working_set, continuity=cont)


def _solve_robust(problem: SurfacesProblem, backend: Backend, working_set: bool, baselines: bool) -> SurfacesResult:
    """robust-max-lift (module docstring): every scenario's limits, continuity in every scenario."""
    systems = scenario_systems(problem)
    lam, q = problem.lambdas, problem.q
    divs = [_lambda_divergence(problem, sys) for sys in systems.values()]
    excl, idx = _exclusions(problem, min(divs))
    n = lam.shape[0]
    status, lp = list(excl), None
    values = [np.full((n, len(sys.outputs)), np.nan) for sys in systems.values()]
    active_sc: list[list[tuple[str, ...]]] = [[()] * n for _ in systems]
    u = np.full((n, len(problem.surfaces)), np.nan)
    if idx.size:
        cont = surfaces_continuity(problem, lam[idx], tuple(systems))
        sol = solve_robust_points(systems, problem.limits, q[idx], backend=backend, working_set=working_set,
                                  continuity=cont)
        lp = sol.lp
        u[idx] = lp.commands
        for j, i in enumerate(idx):
            status[i] = lp.status[j]
        for v, a, sv, sa in zip(values, active_sc, sol.values, sol.active):
            v[idx] = sv
            for j, i in enumerate(idx):
                a[i] = sa[j]
    scen = tuple(ScenarioResult(name=name, system=sys, values=v, active=tuple(a), lambda_divergence=d)
                 for (name, sys), v, a, d in zip(systems.items(), values, active_sc, divs))
    active = tuple(tuple(f"{b}@{sc.name}" for sc in scen for b in sc.active[i]) for i in range(n))
    # the baselines fly the nominal section under the nominal limits (te/le robust: the first scenario), which
    # favours them: the gains understate the schedule's
    base = solve_surfaces_baselines(problem, scen[0].system, np.array([s == "" for s in excl]),
                                    _lambda_divergence(problem, scen[0].system)) if baselines else ()
    return SurfacesResult(problem=problem, system=scen[0].system, lp=lp, status=tuple(status), commands=u,
                          values=scen[0].values, active=active, target=None, lambda_divergence=min(divs),
                          baselines=base, scenarios=scen)


def solve_surfaces(problem: SurfacesProblem, *, backend: Backend = "clarabel",
                   working_set: bool = True, baselines: bool = True) -> SurfacesResult:
    """Solve the problem's schedule and (``baselines``) its fixed-gearing baselines (module docstring)."""
    if problem.objective == "robust-max-lift":
        return _solve_robust(problem, backend, working_set, baselines)
    system = surfaces_system(problem)
    lam, q = problem.lambdas, problem.q
    lam_div = _lambda_divergence(problem, system)
    excl, idx = _exclusions(problem, lam_div)
    n, m, p = lam.shape[0], len(system.inputs), len(system.outputs)
    target = lift_target(problem, q) if problem.objective == "min-effort" else None
    status = list(excl)
    active: list[tuple[str, ...]] = [()] * n
    u, y = np.full((n, m), np.nan), np.full((n, p), np.nan)
    lp, pointwise = None, None
    if idx.size:
        cont = surfaces_continuity(problem, lam[idx])
        lp = _solve(problem, system, idx, target, cont, backend, working_set)
        u[idx], y[idx] = lp.commands, lp.values
        for j, i in enumerate(idx):
            status[i], active[i] = lp.status[j], lp.active[j]
        if cont.rates:  # what the rate rows cost: the lift of the same schedule without them (te/le's rule)
            pw = _solve(problem, system, idx, target, dataclasses.replace(cont, rates={}), backend, working_set)
            pointwise = np.full(n, np.nan)
            pointwise[idx] = pw.output("lift")
    base = solve_surfaces_baselines(problem, system, np.array([s == "" for s in excl]), lam_div,
                                    None if lp is None else lp.maps) if baselines else ()
    return SurfacesResult(problem=problem, system=system, lp=lp, status=tuple(status), commands=u, values=y,
                          active=tuple(active), target=target, lambda_divergence=lam_div, pointwise_lift=pointwise,
                          baselines=base)

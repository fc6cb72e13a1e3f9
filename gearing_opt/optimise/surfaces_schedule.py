"""Schedules of an n-surface section problem (``[[surface]]`` files) through :func:`solve_system_lp` (issue 10).

Objectives of the file -> the system optimiser:

- ``max-lift`` -> ``max-output`` of ``lift``, every command free;
- ``max-control-power`` -> ``max-output-held``: the reference surface's actual deflection held at
  ``held``, lift maximised;
- ``min-effort`` -> ``min-effort``: reference held, the smallest sum of ``|delta_s|`` of the other
  surfaces with ``lift >= target q S cl_ref held`` (the rigid section's lift of the reference alone);
- ``robust-max-lift`` -> ``max-min-output`` over the scenarios stacked as one system
  (:mod:`gearing_opt.optimise.surfaces_robust`): every limit in every scenario, the smallest scenario lift
  maximised; ``system``, ``values`` and ``active`` are then the nominal scenario's (``active`` names
  ``<limit>@<scenario>``), ``scenarios`` holds each scenario's response and ``lambda_divergence`` is the
  smallest scenario's.

Points are excluded as by :mod:`gearing_opt.optimise.margin` for the te/le problems: ``excluded-divergence``
above ``(1 - divergence_margin)`` times the system's divergence lambda, ``excluded-flutter`` above
``(1 - flutter_margin) flutter_lambda``; the rest are solved in one call and every solved point is certified
by the system's own solve (``solve_system_lp``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..surfaces_problem import SurfacesProblem
from ..system.linear import LinearAeroelasticSystem
from ..system.section import section_system
from .lp import Backend
from .margin import exclusion_status
from .surfaces_robust import ScenarioResult, scenario_systems, solve_robust_points
from .system_lp import SystemLPResult, SystemObjective, solve_system_lp

__all__ = ["SurfacesResult", "solve_surfaces", "surfaces_system", "lift_target", "OBJECTIVE_MAP"]

#: objective of a ``[[surface]]`` file -> objective of :func:`solve_system_lp`
OBJECTIVE_MAP: dict[str, SystemObjective] = {"max-lift": "max-output", "max-control-power": "max-output-held",
                                             "min-effort": "min-effort", "robust-max-lift": "max-min-output"}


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


def _solve_robust(problem: SurfacesProblem, backend: Backend, working_set: bool) -> SurfacesResult:
    """robust-max-lift (module docstring)."""
    systems = scenario_systems(problem)
    lam, q = problem.lambdas, problem.q
    divs = [_lambda_divergence(problem, sys) for sys in systems.values()]
    lam_f = problem.flutter_lambda if problem.flutter_lambda is not None else math.inf
    excl = exclusion_status(lam, min(divs), problem.divergence_margin, lam_f, problem.flutter_margin)
    idx = np.flatnonzero([s == "" for s in excl])
    n = lam.shape[0]
    status, lp = list(excl), None
    values = [np.full((n, len(sys.outputs)), np.nan) for sys in systems.values()]
    active_sc: list[list[tuple[str, ...]]] = [[()] * n for _ in systems]
    u = np.full((n, len(problem.surfaces)), np.nan)
    if idx.size:
        sol = solve_robust_points(systems, problem.limits, q[idx], backend=backend, working_set=working_set)
        lp = sol.lp
        u[idx] = lp.commands
        for j, i in enumerate(idx):
            status[i] = lp.status[j].value
        for v, a, sv, sa in zip(values, active_sc, sol.values, sol.active):
            v[idx] = sv
            for j, i in enumerate(idx):
                a[i] = sa[j]
    scen = tuple(ScenarioResult(name=name, system=sys, values=v, active=tuple(a), lambda_divergence=d)
                 for (name, sys), v, a, d in zip(systems.items(), values, active_sc, divs))
    active = tuple(tuple(f"{b}@{sc.name}" for sc in scen for b in sc.active[i]) for i in range(n))
    return SurfacesResult(problem=problem, system=scen[0].system, lp=lp, status=tuple(status), commands=u,
                          values=scen[0].values, active=active, target=None, lambda_divergence=min(divs),
                          scenarios=scen)


def solve_surfaces(problem: SurfacesProblem, *, backend: Backend = "clarabel",
                   working_set: bool = True) -> SurfacesResult:
    """Solve the problem's schedule (module docstring)."""
    if problem.objective == "robust-max-lift":
        return _solve_robust(problem, backend, working_set)
    system = surfaces_system(problem)
    lam, q = problem.lambdas, problem.q
    lam_div = _lambda_divergence(problem, system)
    lam_f = problem.flutter_lambda if problem.flutter_lambda is not None else math.inf
    excl = exclusion_status(lam, lam_div, problem.divergence_margin, lam_f, problem.flutter_margin)
    idx = np.flatnonzero([s == "" for s in excl])
    n, m, p = lam.shape[0], len(system.inputs), len(system.outputs)
    target = lift_target(problem, q) if problem.objective == "min-effort" else None
    status = list(excl)
    active: list[tuple[str, ...]] = [()] * n
    u, y = np.full((n, m), np.nan), np.full((n, p), np.nan)
    lp = None
    if idx.size:
        held = problem.objective != "max-lift"
        lp = solve_system_lp(system, q[idx], problem.limits, OBJECTIVE_MAP[problem.objective],
                             reference=problem.reference if held else None, held=problem.held if held else None,
                             target=None if target is None else target[idx],
                             divergence_margin=0.0, backend=backend, working_set=working_set)
        u[idx], y[idx] = lp.commands, lp.values
        for j, i in enumerate(idx):
            status[i], active[i] = lp.status[j].value, lp.active[j]
    return SurfacesResult(problem=problem, system=system, lp=lp, status=tuple(status), commands=u, values=y,
                          active=tuple(active), target=target, lambda_divergence=lam_div)

"""robust-max-lift for ``[[surface]]`` files: one set of commands per point for every scenario (issue 10).

Every scenario of the problem (``SurfacesProblem.scenarios``, ``"nominal"`` first) is its own section system;
:func:`~gearing_opt.system.stack.stack_systems` puts them side by side as ONE system driven by the same
commands, with outputs ``<scenario>:<output>``. Each of the file's limits applies to every scenario's output
(``OutputLimit("<scenario>:alpha", bound)``, ...), and :func:`solve_system_lp`'s ``max-min-output`` maximises
the smallest of the scenarios' lifts ``<scenario>:lift``; where several commands give that optimum, the one
with the smallest sum of the nominal scenario's ``|delta_s|`` (the stack's outputs named by the surfaces are
the nominal's deflections, :func:`~gearing_opt.system.stack.with_aliases`; as the te/le robust path). Its divergence pressure is the smallest scenario's
(the stack's pencil is block diagonal), so the divergence margin applies to the smallest.

Certification (beyond the stack's own, inside ``solve_system_lp``): at the returned commands every scenario's
system is solved separately (:meth:`LinearAeroelasticSystem.response`), every limit checked to 1e-7 relative
in every scenario, and the smallest lift compared with the LP's objective (1e-7 of the lift scale); either
failing raises :class:`~gearing_opt.optimise.certify.CertificationError`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...system.limits import OutputLimit
from ...system.linear import LinearAeroelasticSystem
from ...system.section import section_system
from ...system.stack import scenario_output, stack_systems, with_aliases
from ..certify import CertificationError, certify_outputs
from ..lp import Backend
from ..continuity import SystemContinuity
from ..limits import CHECK_TOL
from ..pointwise import SystemLPResult, binding, solve_system_lp

if TYPE_CHECKING:
    from ...files.surfaces import SurfacesProblem

__all__ = ["ScenarioResult", "RobustSolution", "scenario_systems", "stacked_limits", "solve_robust_points",
           "scenario_binding"]

#: each scenario's binding limits: the LP's own reader (|y| >= bound (1 - 1e-6); () on NaN rows)
scenario_binding = binding


@dataclass(frozen=True, eq=False)  # holds arrays
class ScenarioResult:
    """One scenario's response to the robust commands, on the whole grid (SI units, radians).

    Attributes
    ----------
    name : str
    system : LinearAeroelasticSystem     the scenario's own section system
    values : ndarray (n, p)              its outputs at the commands (its own solve), NaN where not solved
    active : tuple[tuple[str, ...], ...]  its binding limits per point (output names)
    lambda_divergence : float            its divergence lambda [-] (inf if none)
    """

    name: str
    system: LinearAeroelasticSystem
    values: np.ndarray
    active: tuple[tuple[str, ...], ...]
    lambda_divergence: float

    def output(self, name: str) -> np.ndarray:
        """Output ``name`` at every grid point [its unit]."""
        return self.values[:, self.system.find_output(name)]


@dataclass(frozen=True, eq=False)  # holds arrays
class RobustSolution:
    """The stacked solve on the points given: the LP result (over the stack) and each scenario's outputs."""

    stack: LinearAeroelasticSystem
    lp: SystemLPResult
    values: tuple[np.ndarray, ...]
    active: tuple[tuple[tuple[str, ...], ...], ...]


def scenario_systems(problem: "SurfacesProblem") -> dict[str, LinearAeroelasticSystem]:
    """Each scenario's section system, by name, nominal first."""
    return {sc.name: section_system(sc.section, sc.surfaces) for sc in problem.scenarios}


def stacked_limits(names: Sequence[str], limits: Sequence[OutputLimit]) -> tuple[OutputLimit, ...]:
    """Every limit on every scenario's output: ``OutputLimit("<scenario>:<output>", bound)``."""
    return tuple(OutputLimit(scenario_output(n, lim.output), lim.bound) for n in names for lim in limits)


def _certify(systems: Mapping[str, LinearAeroelasticSystem], limits: Sequence[OutputLimit], q: np.ndarray,
             u: np.ndarray, worst: np.ndarray) -> list[np.ndarray]:
    """Each scenario's outputs at ``u`` by its own solve; raises where a limit or the worst lift is off."""
    out = []
    for name, sys in systems.items():
        y = sys.response(q, u)
        certify_outputs(sys, q, y, limits, f"scenario {name!r}: the robust point")
        out.append(y)
    lifts = np.stack([y[:, sys.find_output("lift")] for sys, y in zip(systems.values(), out)])
    scale = np.maximum(np.max(np.abs(lifts), axis=0), 1e-300)
    off = np.abs(np.min(lifts, axis=0) - worst) > CHECK_TOL * scale
    if np.any(off):
        i = int(np.flatnonzero(off)[0])
        raise CertificationError(f"the robust point at q = {q[i]:.6g} Pa: the smallest scenario lift by each "
                                 f"scenario's own solve, {np.min(lifts[:, i]):.9g} N, is not the LP's {worst[i]:.9g} N")
    return out


def solve_robust_points(systems: Mapping[str, LinearAeroelasticSystem], limits: Sequence[OutputLimit],
                        q: np.ndarray, *, backend: Backend = "clarabel", working_set: bool = True,
                        continuity: SystemContinuity | None = None) -> RobustSolution:
    """robust-max-lift at the dynamic pressures ``q`` [Pa] (all inside the divergence margin; module docstring).

    Parameters
    ----------
    systems : mapping str -> LinearAeroelasticSystem   the scenarios (:func:`scenario_systems`)
    limits : sequence of OutputLimit   on each scenario's outputs (plain names: ``"alpha"``, ``"te"`` ...)
    continuity : SystemContinuity, optional   passed to :func:`solve_system_lp` unchanged: its limits between
                                 points and under an airspeed error then hold in every scenario; its ``rates``
                                 name the stack's outputs (``"<scenario>:te"``, or ``"te"``: the nominal's)

    Returns the stacked LP's result and, per scenario, its outputs (n, p) and binding limits at the
    commands (NaN / () where the point is not solved).
    """
    names = tuple(systems)
    stack = stack_systems(systems)  # the tie-break minimises the first (nominal) scenario's sum |delta_s|
    stack = with_aliases(stack, {s: scenario_output(names[0], s) for s in stack.inputs
                                 if scenario_output(names[0], s) in stack.outputs})
    lifts = [scenario_output(n, "lift") for n in names]
    lp = solve_system_lp(stack, q, stacked_limits(names, limits), "max-min-output", output=lifts[0], outputs=lifts,
                         divergence_margin=0.0,
                         backend=backend, working_set=working_set, continuity=continuity)
    solved = np.flatnonzero(np.all(np.isfinite(lp.commands), axis=1))
    values = [np.full((q.shape[0], len(sys.outputs)), np.nan) for sys in systems.values()]
    if solved.size:
        ys = _certify(systems, limits, q[solved], lp.commands[solved], lp.objective[solved])
        for v, y in zip(values, ys):
            v[solved] = y
    active = tuple(scenario_binding(sys, limits, v) for sys, v in zip(systems.values(), values))
    return RobustSolution(stack=stack, lp=lp, values=tuple(values), active=active)

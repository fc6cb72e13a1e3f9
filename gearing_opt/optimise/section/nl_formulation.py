"""The NLP of one schedule point for CasADi + IPOPT, built once per problem and reused at every lambda.

Variables (scaled so that each is O(1-10): angles in **degrees**, lift in C_L units)::

    w = [beta_cmd, gamma_cmd,  (alpha, beta, gamma) for each scenario s,  t,  e_beta, e_gamma]

- the equilibrium of every scenario is an equality constraint, ``residual(m_s, lam, x_s, u, xp=casadi)
  / (pi/180) = 0`` (:func:`gearing_opt.model.equilibrium.residual`, the one definition of the physics,
  evaluated symbolically; the lift model's ``cl``/``cm`` are the same objects the numpy layer uses);
- every enforced limit of :func:`gearing_opt.optimise.limits.limit_specs` is a row ``-1 <= y / bound <= 1``
  in every scenario (the commands once);
- ``t <= C_L,s`` for every scenario (so ``t`` is the worst scenario's C_L; with one scenario, C_L);
- ``e_beta >= |beta_0|``, ``e_gamma >= |gamma_0|`` (epigraphs of the nominal actual deflections);
- a floor row ``t >= floor`` whose lower bound is set per solve (``-inf`` when unused).

The objective is ``-c_t t + c_b e_beta + c_g e_gamma`` with the weights ``c`` parameters, so a single
``nlpsol`` serves every stage: maximise lift (``c = (1, 0, 0)``), minimise |gamma| above a lift floor
(``(0, 0, 1)``, min-effort), and the tie-break ``|beta| + |gamma|`` above the optimum's floor
(``(0, 1, 1)``, contract: "the one with the smallest |beta| + |gamma| is reported"). The parameters
are ``p = [lambda, c_t, c_b, c_g]``. The lift is ``q S t`` and q is fixed at a point, so maximising
``t`` maximises the lift.

A held TE (max-control-power, min-effort) fixes the nominal actual beta by equal bounds. A table
lift model bounds each scenario's (alpha, beta, gamma) to its grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import casadi as ca
import numpy as np

from ...model.equilibrium import SectionModel, residual
from ...model.table_lift import TableLift
from ..limits import LimitSpec

__all__ = ["DEG", "IPOPT_OPTIONS", "Layout", "point_block", "PointNLP", "NLPSolution", "SUCCESS"]

DEG = math.pi / 180.0
#: plain bound on every angle variable [deg] (far outside any physical solution; keeps IPOPT bounded)
ANGLE_BOUND_DEG = 180.0
#: IPOPT options: silent, tight (the certification asks 1e-9 residuals and 1e-7 relative limits)
IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes",
    "ipopt.tol": 1e-11, "ipopt.constr_viol_tol": 1e-11, "ipopt.acceptable_tol": 1e-8,
    "ipopt.max_iter": 500, "ipopt.bound_relax_factor": 1e-12, "ipopt.mu_strategy": "adaptive",
}
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class Layout:
    """Positions in ``w`` for ``ns`` scenarios."""

    ns: int

    @property
    def n(self) -> int:
        return 2 + 3 * self.ns + 3

    def x(self, s: int) -> slice:
        return slice(2 + 3 * s, 5 + 3 * s)

    @property
    def t(self) -> int:
        return 2 + 3 * self.ns

    @property
    def eb(self) -> int:
        return self.t + 1

    @property
    def eg(self) -> int:
        return self.t + 2


def _outputs(m: SectionModel, lam: Any, x: Sequence[Any], u: Sequence[Any]) -> dict[str, Any]:
    """Every limited output of :class:`~gearing_opt.model.response.StaticResponse`, symbolically."""
    a, b, g = x
    return {
        "alpha": a, "beta": b, "gamma": g, "beta_cmd": u[0], "gamma_cmd": u[1], "le_incidence": a - g,
        "cl": m.lift.cl(a, b, g, ca),
        "te_hinge_moment": m.hinge_scale_te(lam) * m.hinge_coefficient_te(a, b, g),
        "le_hinge_moment": m.hinge_scale_le(lam) * m.hinge_coefficient_le(a, b, g),
    }


@dataclass
class Block:
    """The symbolic pieces of one point (see the module docstring)."""

    w: Any
    lbw: np.ndarray
    ubw: np.ndarray
    g: list[Any]
    lbg: list[float]
    ubg: list[float]
    floor_row: int          # index of the ``t >= floor`` row in g
    layout: Layout


def point_block(models: Sequence[SectionModel], specs: Sequence[LimitSpec], lam: Any, w: Any,
                b_held: float | None) -> Block:
    """Constraints and bounds of one point for variables ``w`` (SX, length ``Layout(ns).n``) at ``lam``."""
    lay = Layout(len(models))
    u = (w[0] * DEG, w[1] * DEG)
    g: list[Any] = []
    lbg: list[float] = []
    ubg: list[float] = []
    lbw = np.full(lay.n, -ANGLE_BOUND_DEG)
    ubw = np.full(lay.n, ANGLE_BOUND_DEG)
    lbw[lay.t], ubw[lay.t] = -50.0, 50.0
    lbw[lay.eb], lbw[lay.eg] = 0.0, 0.0
    t = w[lay.t]
    for s, m in enumerate(models):
        xs = w[lay.x(s)]
        x = (xs[0] * DEG, xs[1] * DEG, xs[2] * DEG)
        for r in residual(m, lam, x, u, xp=ca):
            g.append(r / DEG)
            lbg.append(0.0)
            ubg.append(0.0)
        out = _outputs(m, lam, x, u)
        for spec in specs:
            if s > 0 and spec.output in ("beta_cmd", "gamma_cmd"):
                continue
            g.append(out[spec.output] / spec.bound)
            lbg.append(-1.0)
            ubg.append(1.0)
        g.append(out["cl"] - t)
        lbg.append(0.0)
        ubg.append(math.inf)
        if isinstance(m.lift, TableLift):
            dom = np.degrees(m.lift.domain)
            sl = lay.x(s)
            lbw[sl] = np.maximum(lbw[sl], dom[:, 0])
            ubw[sl] = np.minimum(ubw[sl], dom[:, 1])
    x0 = w[lay.x(0)]
    for e, v in ((w[lay.eb], x0[1]), (w[lay.eg], x0[2])):
        g += [e - v, e + v]
        lbg += [0.0, 0.0]
        ubg += [math.inf, math.inf]
    g.append(t)
    lbg.append(-math.inf)
    ubg.append(math.inf)
    if b_held is not None:
        k = lay.x(0).start + 1
        lbw[k] = ubw[k] = math.degrees(b_held)
    return Block(w=w, lbw=lbw, ubw=ubw, g=g, lbg=lbg, ubg=ubg, floor_row=len(g) - 1, layout=lay)


@dataclass(frozen=True)
class NLPSolution:
    """One IPOPT solve.

    Attributes
    ----------
    w : ndarray             the scaled variables (degrees, C_L)
    status : str            IPOPT's return status
    success : bool
    iterations : int
    f : float               objective value (scaled)
    """

    w: np.ndarray
    status: str
    success: bool
    iterations: int
    f: float


class PointNLP:
    """The NLP of one point, built once; :meth:`solve` runs IPOPT at a given lambda and stage.

    Parameters
    ----------
    models : the section model of each scenario (first = nominal)
    specs : the enforced limits
    b_held : held actual TE deflection [rad] or None
    """

    def __init__(self, models: Sequence[SectionModel], specs: Sequence[LimitSpec], b_held: float | None):
        self.layout = Layout(len(models))
        w = ca.SX.sym("w", self.layout.n)
        p = ca.SX.sym("p", 4)
        blk = point_block(models, specs, p[0], w, b_held)
        lay = self.layout
        f = -p[1] * w[lay.t] + 0.1 * (p[2] * w[lay.eb] + p[3] * w[lay.eg])
        self.block = blk
        self._solver = ca.nlpsol("gearing_point", "ipopt", {"x": w, "p": p, "f": f, "g": ca.vertcat(*blk.g)},
                                 dict(IPOPT_OPTIONS))
        self._lbg = np.array(blk.lbg)
        self._ubg = np.array(blk.ubg)

    def solve(self, lam: float, w0: np.ndarray, weights: tuple[float, float, float] = (1.0, 0.0, 0.0),
              floor: float = -math.inf) -> NLPSolution:
        """Solve at ``lam`` from ``w0`` with objective weights ``(c_t, c_b, c_g)`` and ``t >= floor``."""
        lbg = self._lbg.copy()
        lbg[self.block.floor_row] = floor
        w0 = np.clip(np.asarray(w0, dtype=float), self.block.lbw, self.block.ubw)
        sol = self._solver(x0=w0, p=[lam, *weights], lbx=self.block.lbw, ubx=self.block.ubw, lbg=lbg,
                           ubg=self._ubg)
        st = self._solver.stats()
        status = str(st.get("return_status", "unknown"))
        return NLPSolution(w=np.asarray(sol["x"]).ravel(), status=status, success=status in SUCCESS,
                           iterations=int(st.get("iter_count", 0)), f=float(sol["f"]))

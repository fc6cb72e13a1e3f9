"""Analysis of a flexible wing at fixed gearing: divergence, control effectiveness, reversal (SI units).

A *gearing* is a mapping surface name -> ratio of its deflection to the reference surface's
(``{"aileron": 1.0, "le_out": -0.8}``); surfaces not named are held at zero and the reference of a problem
(``WingProblem.reference``), if not named, has ratio 1 (a bare ``WingModel`` has no reference: unnamed is 0). The commands are the gearing vector itself (rigid servos: the actual deflections;
compliant servos: the commands).

- ``divergence_pressure``: the smallest real positive eigenvalue of the pencil (K, A) [Pa], inf if none.
- ``control_effectiveness``: the flexible output over the rigid wing's at the same commands, for the
  output ``"roll"`` (``roll_moment``) or ``"lift"``; both are q times a map, so the ratio is
  ``(C1 x + D1 u) / (D1_rigid u)`` and is defined at q = 0 too (= 1 for rigid servos).
- ``reversal_pressure``: the smallest q > 0 below the first divergence pressure where that output
  vanishes (past divergence the static equilibrium is unstable and a zero there is no reversal). With ``z(q) = C1 x + D1 u`` and
  ``(K - q A) x = (B0 + q B1) u`` the zeros of ``z`` are the finite real eigenvalues of the augmented pencil

      [[K, -B0 u], [C1, D1 u]] v = q [[A, B1 u], [0, 0]] v,

  whose determinant is ``det(K - q A) z(q)`` (Schur complement); eigenvalues that are divergence
  pressures (the output does not see that mode) are dropped. inf if none below divergence.
- ``reversal_free_gearing``: the gearing of the listed surfaces (reference ratio 1) that cancels the
  surfaces' aerodynamic moment about the quarter-chord line in the least-squares sense over the span,
  min int (sum_j g_j chi_j c^2 cm_j)^2 ds. The surfaces then load the wing only through lift at the
  aerodynamic centre, as an incidence change does, which twists a wing with e > 0 nose up and never
  reverses a lift or roll of one sign; where the surfaces share their span it is exact and equals the
  typical section's r_REV->inf = -C_m_beta / C_m_gamma (paper Eq. 15).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Literal, Protocol

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ..system.linear import LinearAeroelasticSystem
from .builder import deflection_maps, rigid_wing_system, wing_beam, wing_system
from .strip import quadrature, section_forms
from .vlm import Symmetry, lattice, vlm_forms
from .geometry import WingModel


__all__ = ["divergence_pressure", "control_effectiveness", "reversal_pressure", "reversal_free_gearing",
           "gearing_vector", "spanwise_distribution", "OUTPUT_NAMES", "EffectivenessOutput"]

EffectivenessOutput = Literal["roll", "lift"]
#: the outputs of the effectiveness and reversal functions -> the system's output names
OUTPUT_NAMES: Mapping[str, str] = {"roll": "roll_moment", "lift": "lift"}


class HasWing(Protocol):
    """A wing problem: its model and its reference surface (``WingProblem``)."""

    @property
    def model(self) -> WingModel: ...

    @property
    def reference(self) -> str: ...


def _model_ref(problem: WingModel | HasWing) -> tuple[WingModel, str | None]:
    """The model and the reference a gearing is relative to: a problem's; none for a bare model (its gearing is
    every command itself, unnamed surfaces 0: a review found ``{"ail_out": 1}`` read as ail_out plus the first
    surface at 1)."""
    if isinstance(problem, WingModel):
        return problem, None
    return problem.model, problem.reference


def _output(output: str) -> str:
    if output not in OUTPUT_NAMES:
        raise ValueError(f"output must be one of {', '.join(OUTPUT_NAMES)}, got {output!r}")
    return OUTPUT_NAMES[output]


def gearing_vector(model: WingModel, gearing: Mapping[str, float], reference: str | None) -> np.ndarray:
    """The commands of a gearing (module docstring), one per surface in order [rad per rad of reference]; with no
    ``reference`` every unnamed surface is 0."""
    names = model.names
    if reference is not None:
        model.surface(reference)
    unknown = sorted(set(gearing) - set(names))
    if unknown:
        raise KeyError(f"gearing names unknown surfaces {', '.join(unknown)}; the surfaces are: {', '.join(names)}")
    u = np.array([float(gearing.get(n, 1.0 if n == reference else 0.0)) for n in names])
    if not np.all(np.isfinite(u)) or not np.any(u):
        raise ValueError(f"a gearing needs finite ratios, not all zero, got {dict(gearing)!r}")
    return u


def divergence_pressure(problem: WingModel | HasWing) -> float:
    """Smallest divergence pressure of the wing [Pa]; inf if none."""
    model, _ = _model_ref(problem)
    return wing_system(model).divergence_pressure()


def _per_q(system: LinearAeroelasticSystem, q: np.ndarray, u: np.ndarray, name: str) -> np.ndarray:
    """``C1 x + D1 u`` of output ``name`` (the output over q) at each q."""
    k = system.find_output(name)
    x = system.solve(q, u)
    return x @ system.C1[k] + system.D1[k] @ u


def control_effectiveness(problem: WingModel | HasWing, q: ArrayLike, gearing: Mapping[str, float],
                          output: EffectivenessOutput = "roll") -> np.ndarray | float:
    """Flexible over rigid ``output`` ("roll" or "lift") at dynamic pressures ``q`` [Pa] for ``gearing``.

    Returns a float for a scalar ``q``, else an array; NaN where the rigid output is 0.
    """
    model, ref = _model_ref(problem)
    name = _output(output)
    u = gearing_vector(model, gearing, ref)
    qv = np.atleast_1d(np.asarray(q, dtype=float))
    rigid = rigid_wing_system(model)
    den = float(rigid.D1[rigid.find_output(name)] @ u)
    num = _per_q(wing_system(model), qv, u, name)
    ratio = num / den if den != 0 else np.full_like(num, math.nan)
    return float(ratio[0]) if np.ndim(q) == 0 else ratio


def reversal_pressure(problem: WingModel | HasWing, gearing: Mapping[str, float],
                      output: EffectivenessOutput = "roll", system: LinearAeroelasticSystem | None = None) -> float:
    """Smallest dynamic pressure > 0, below divergence, where ``output`` of ``gearing`` vanishes [Pa];
    inf if none (module docstring). ``system``: the model's :func:`wing_system` if already built."""
    model, ref = _model_ref(problem)
    name = _output(output)
    u = gearing_vector(model, gearing, ref)
    system = wing_system(model) if system is None else system
    k = system.find_output(name)
    n = len(system.states)
    M0 = np.zeros((n + 1, n + 1))
    M1 = np.zeros((n + 1, n + 1))
    M0[:n, :n], M0[:n, n], M0[n, :n], M0[n, n] = system.K, -system.B0 @ u, system.C1[k], system.D1[k] @ u
    M1[:n, :n], M1[:n, n] = system.A, system.B1 @ u
    scale = max(float(np.max(np.abs(M0))), 1e-300)
    with np.errstate(all="ignore"):
        ev = scipy.linalg.eigvals(M0 / scale, M1 / scale)
    finite = ev[np.isfinite(ev)]
    real = finite[np.abs(finite.imag) <= 1e-9 * np.maximum(np.abs(finite.real), 1e-300)].real
    cand = np.sort(real[real > 0])
    div = system.divergence_pressures()
    q_div = float(div[0]) if div.size else math.inf
    for qr in cand:
        if div.size and np.min(np.abs(div - qr)) <= 1e-8 * qr:
            continue
        return float(qr) if qr < q_div else math.inf
    return math.inf


def reversal_free_gearing(problem: WingModel | HasWing, surfaces: Sequence[str] | None = None) -> dict[str, float]:
    """The gearing that cancels the surfaces' moment about the quarter-chord line (module docstring).

    Parameters
    ----------
    problem : WingProblem or WingModel   (a model's reference is its first surface)
    surfaces : sequence of str           the surfaces geared, the reference among them (added if not);
                                         default every surface

    Returns
    -------
    dict
        surface name -> ratio to the reference (reference 1.0) [-]
    """
    model, ref = _model_ref(problem)
    names = list(model.names if surfaces is None else surfaces)
    for nm in names:
        model.surface(nm)
    ref = model.names[0] if ref is None else ref  # a model's: its first surface
    if ref not in names:
        names.insert(0, ref)
    quad = quadrature(model)
    g = model.geometry
    eta = quad.s / g.length
    cols = []
    for nm in names:
        ws = model.surface(nm)
        chi = (eta >= ws.span[0]) & (eta <= ws.span[1])
        cols.append(chi * g.chord(quad.s) ** 2 * ws.surface.cm * np.sqrt(quad.weight))
    M = np.stack(cols, axis=1)
    i_ref = names.index(ref)
    others = [i for i in range(len(names)) if i != i_ref]
    out = {ref: 1.0}
    if others:
        sol, *_ = np.linalg.lstsq(M[:, others], -M[:, i_ref], rcond=None)
        out.update({names[i]: float(v) for i, v in zip(others, sol)})
    return out


def spanwise_distribution(model: WingModel, q: float, u: ArrayLike
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Twist at the nodes and lift per unit length at the strip centres, at ``q`` [Pa] and commands ``u`` [rad].

    Returns
    -------
    eta_nodes (N+1,) [-], twist (N+1,) [rad], eta_strips (N,) [-], lift per unit length (N,) [N/m]
    """
    system = wing_system(model)
    uv = np.asarray(u, dtype=float)
    x = system.solve(np.array([float(q)]), uv)[0]
    beam = wing_beam(model)
    nb = len(beam.states)
    Dx, Du, _ = deflection_maps(model, nb)
    delta = Dx @ x + Du @ uv
    _, _, th = beam.fields(beam.nodes)
    mid = 0.5 * (beam.nodes[:-1] + beam.nodes[1:])
    eta = mid / beam.length
    if model.aerodynamics == "vlm":  # panel forces summed per lattice strip, over its length along the EA
        sym: Symmetry = "symmetric" if model.symmetry == "symmetric" else "antisymmetric"
        f, _, _ = vlm_forms(model, beam, model.chordwise_panels, sym)
        panel = float(q) * (f.lift_x @ x[:nb] + f.lift_d @ delta)
        lat = lattice(model, model.chordwise_panels, sym)
        width = np.diff(lat.y_edges) / math.cos(model.geometry.sweep)
        lift = np.bincount(lat.strip, weights=panel, minlength=model.stations) / width
        eta = 0.5 * (lat.y_edges[:-1] + lat.y_edges[1:]) / model.geometry.semi_span
    else:
        f = section_forms(model, beam, mid)
        lift = float(q) * (f.lift_x @ x[:nb] + f.lift_d @ delta)
    return beam.nodes / beam.length, th @ x[:nb], eta, lift

"""The compliant-servo (4-dof) section's flutter point against a brute-force p-k search of our own.

A review found the k-method search (``dynamics.flutter``) discarding genuine onsets of compliant-servo sections:
SciPy's ``hybr`` reported "not making good progress" while sitting on the root, and the refinement dropped the
root on that flag; the lowest-over-damping limit survived only where another damping scale caught the onset
(e.g. panel hinge derivatives, servo stiffness 2 / 5 N m/rad: 1.067 at the stated damping against 0.0267).

The independent method: at each lambda of a fine grid, every fixed point ``k = Im p_j(k) b / U`` of every sorted
eigenvalue branch of the p-k state matrix on a dense reduced-frequency grid (no mode tracking, no k-method), the
first lambda with any root's damping ``g = 2 Re p / Im p`` above 1e-4; the onset is the last ``g = 0`` crossing
before it (bisected), as the package defines it (a mode may stay weakly unstable, g < 1e-4, over a long range).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.dynamics.flutter import DAMPING_TOL, flutter
from gearing_opt.dynamics.model import dynamic_model
from gearing_opt.dynamics.pk import PkSystem, pk_system

from ._cli_helpers import ROOT

GRID = np.linspace(0.005, 2.5, 250)


def _roots(ps: PkSystem, lam: float, ks: np.ndarray, aero: np.ndarray) -> np.ndarray:
    """Every p-k root at ``lam``: branch j of the state matrix at each k, where Im p_j b / U - k changes sign."""
    n = ps.mass.shape[0]
    minv = np.linalg.inv(ps.mass)
    q, u = ps.dynamic_pressure(lam), ps.velocity(lam)
    s = np.zeros((ks.size, 2 * n, 2 * n), complex)
    s[:, :n, n:] = np.eye(n)
    s[:, n:, :n] = -(minv @ ps.stiffness)[None] + q * np.einsum("ij,kjl->kil", minv, aero)
    s[:, n:, n:] = -(minv @ ps.damping)[None]
    ev = np.linalg.eigvals(s)
    ev = np.where(ev.imag > 0, ev, np.nan)
    ev = np.take_along_axis(ev, np.argsort(np.where(np.isnan(ev.real), np.inf, ev.imag), axis=1), axis=1)[:, :n]
    h = ev.imag * ps.semichord / u - ks[:, None]
    out = []
    for j in range(n):
        hj = h[:, j]
        for i in np.flatnonzero(np.isfinite(hj[:-1]) & np.isfinite(hj[1:]) & (np.sign(hj[:-1]) != np.sign(hj[1:]))):
            t = hj[i] / (hj[i] - hj[i + 1])
            out.append(ev[i, j] + t * (ev[i + 1, j] - ev[i, j]))
    return np.array(out)


def brute_force_onset(ps: PkSystem) -> float:
    """The onset (module docstring) on :data:`GRID`; inf where no root is unstable on it."""
    w = np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(ps.mass, ps.stiffness))))
    b = ps.semichord
    ks = np.geomspace(0.05 * w.min() * b / ps.velocity(GRID[-1]), 6 * w.max() * b / ps.velocity(GRID[0]), 400)
    aero = np.array([ps.aero(float(k)) for k in ks])

    def gmax(lam: float) -> float:
        r = _roots(ps, lam, ks, aero)
        return float(np.nanmax(2 * r.real / np.abs(r.imag))) if r.size else -np.inf

    g = []
    for lam in GRID:
        g.append(gmax(lam))
        if g[-1] > DAMPING_TOL:  # the first unstable point: its onset is the last g = 0 crossing before it
            stable = [i for i, v in enumerate(g) if v <= 0.0]
            if not stable:
                return float(GRID[0])
            lo, hi = float(GRID[stable[-1]]), float(GRID[stable[-1] + 1])
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if gmax(mid) > 0 else (mid, hi)
            return hi
    return np.inf


@pytest.mark.slow
@pytest.mark.parametrize("hinge,te,le,inertia", [("panel", 2.0, 5.0, 1e-5), ("thin-airfoil", 0.5, 1.2, 3e-4)])
def test_compliant_flutter_points_equal_a_brute_force_pk_search(hinge: str, te: float, le: float,
                                                                inertia: float) -> None:
    """At every damping scale the flutter point is the brute force's onset (to 5e-3 in lambda: the brute force's
    crossing is bisected, but on roots interpolated between its reduced frequencies), and the limit in force is
    the lowest of them."""
    base = go.load_problem(ROOT / "problems" / "flutter-paper-ec-m0.08595.toml")
    p = go.replace_problem(base, aero={"hinge_source": hinge}, actuators={"te_stiffness": te, "le_stiffness": le},
                           inertia={"te_inertia_kg_m2": inertia, "le_inertia_kg_m2": inertia})
    r = flutter(p)
    m = dynamic_model(p)
    brute = []
    for scale, lam in r.by_damping_scale:
        ref = brute_force_onset(pk_system(dataclasses.replace(m, damping=scale * m.damping)))
        assert abs(lam - ref) <= 5e-3, (scale, lam, ref)
        brute.append(ref)
    assert r.limit_lambda == pytest.approx(min(lam for _, lam in r.by_damping_scale))
    assert r.limit_lambda <= min(brute) + 5e-3

"""Hess-Smith panel method: exact conformal-map check, limits, paper Table 2 and bad input.

The Karman-Trefftz reference below is exact potential flow (conformal map of the flow about a
circle): lift from Kutta-Joukowski, force and moment from Blasius' theorem evaluated on a circle
outside the body (where the integrand is analytic, so the trapezoidal rule converges spectrally).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearing_opt.aero.derivatives import DERIVATIVE_FIELDS
from gearing_opt.aero.naca import Naca4, parse_naca4, section_nodes
from gearing_opt.aero.panel import (
    panel_derivatives,
    richardson_extrapolate,
    section_loads,
    solve_panels,
)
from gearing_opt.aero.provider import TABLE2_SETTING, derivatives
from gearing_opt.aero.thin_airfoil import thin_airfoil_derivatives


def lift_kutta_joukowski(sol, alpha: float) -> float:
    """``C_l = 2 Gamma / (V c)`` from the panel solution's circulation (a check on the pressure integral)."""
    return 2.0 * (math.cos(alpha) * sol.circulation_x + math.sin(alpha) * sol.circulation_y)

# ---------------------------------------------------------------- Karman-Trefftz reference


class KarmanTrefftz:
    """Karman-Trefftz section from circle centre ``mu`` (through zeta = 1) and TE angle ``tau``.

    ``z = n [(1 + w) / (1 - w)]`` with ``w = ((zeta - 1)/(zeta + 1))^n``, ``n = 2 - tau/pi``;
    the section is normalised to unit chord along x with the leading edge at the origin.
    """

    def __init__(self, mu: complex, tau_deg: float):
        self.mu, self.n = mu, 2.0 - math.radians(tau_deg) / math.pi
        self.radius = abs(1.0 - mu)
        self.beta0 = -float(np.angle((1.0 - mu) / self.radius))  # circle passes through zeta = 1
        z = self._map(mu + self.radius * np.exp(1j * np.linspace(0.0, 2 * math.pi, 40001)[1:-1]))
        z_te = complex(self.n, 0.0)
        z_le = z[np.argmax(np.abs(z - z_te))]
        self.chord, self.psi, self.z_le = abs(z_te - z_le), float(np.angle(z_te - z_le)), z_le

    def _map(self, zeta):
        w = ((zeta - 1.0) / (zeta + 1.0)) ** self.n
        return self.n * (1.0 + w) / (1.0 - w)

    def _dmap(self, zeta):
        w = ((zeta - 1.0) / (zeta + 1.0)) ** self.n
        dw = w * self.n * (1.0 / (zeta - 1.0) - 1.0 / (zeta + 1.0))
        return 2.0 * self.n * dw / (1.0 - w) ** 2

    def _normalise(self, z):
        return (z - self.z_le) * np.exp(-1j * self.psi) / self.chord

    def nodes(self, panels: int) -> tuple[np.ndarray, np.ndarray]:
        """Nodes at equal circle angles, clockwise from the TE (lower surface first)."""
        phi = -self.beta0 - 2 * math.pi * np.arange(panels + 1) / panels
        z = self._map(self.mu + self.radius * np.exp(1j * phi))
        z[0] = z[-1] = self.n
        zn = self._normalise(z)
        return zn.real, zn.imag

    def coefficients(self, alpha: float, points: int = 4096) -> tuple[float, float, float]:
        """Exact ``(C_l Kutta-Joukowski, C_l Blasius, C_m about c/4)`` at incidence ``alpha`` to the chord."""
        a = alpha + self.psi
        gamma = 4 * math.pi * self.radius * math.sin(a + self.beta0)  # Kutta condition
        phi = np.linspace(0.0, 2 * math.pi, points, endpoint=False)
        zeta = self.mu + 1.6 * self.radius * np.exp(1j * phi)
        dzeta = 1j * (zeta - self.mu) * (2 * math.pi / points)
        dw = (
            np.exp(-1j * a)
            - self.radius**2 * np.exp(1j * a) / (zeta - self.mu) ** 2
            + 1j * gamma / (2 * math.pi * (zeta - self.mu))
        )
        dz = self._dmap(zeta) * np.exp(-1j * self.psi) / self.chord  # d(z normalised)/d zeta
        u = dw / dz  # complex velocity in the normalised plane (free stream speed = chord)
        f = 0.5j * np.sum(u**2 * dz * dzeta)  # Fx - i Fy (rho = 1)
        fx, fy = f.real, -f.imag
        m0 = float((-0.5 * np.sum(self._normalise(self._map(zeta)) * u**2 * dz * dzeta)).real)
        q = 0.5 * self.chord**2
        cl_blasius = (fy * math.cos(alpha) - fx * math.sin(alpha)) / q
        cm = -(m0 - 0.25 * fy) / q  # nose up positive about (0.25, 0)
        return 2 * gamma / self.chord, cl_blasius, cm


KT_CASES = [KarmanTrefftz(-0.10 + 0.0j, 8.0), KarmanTrefftz(-0.08 + 0.06j, 8.0)]


@pytest.mark.parametrize("kt", KT_CASES, ids=["symmetric", "cambered"])
def test_karman_trefftz_reference_is_self_consistent(kt):
    """Blasius lift equals Kutta-Joukowski lift to 1e-10 (guards the reference itself)."""
    cl_kj, cl_b, _ = kt.coefficients(math.radians(5.0))
    assert cl_b == pytest.approx(cl_kj, rel=1e-10)


@pytest.mark.parametrize("kt", KT_CASES, ids=["symmetric", "cambered"])
def test_panel_matches_karman_trefftz(kt):
    """Undeflected C_l and C_m within 0.5 % of the exact solution at high panel count (issue 3).

    The method is first order on a stretched grid, so C_l is checked raw at 800 panels and both C_l
    and C_m after extrapolation in panel count from 400 and 800 (the error must also fall with N).
    """
    alpha = math.radians(5.0)
    cl_ex, _, cm_ex = kt.coefficients(alpha)
    loads = {}
    for n in (400, 800):
        sol = solve_panels(*kt.nodes(n))
        loads[n] = section_loads(sol, alpha)
        assert lift_kutta_joukowski(sol, alpha) == pytest.approx(cl_ex, rel=5e-3)
    assert loads[800]["cl"] == pytest.approx(cl_ex, rel=5e-3)
    assert abs(loads[800]["cl"] - cl_ex) < abs(loads[400]["cl"] - cl_ex)
    assert abs(loads[800]["cm"] - cm_ex) < abs(loads[400]["cm"] - cm_ex)
    for key, exact in (("cl", cl_ex), ("cm", cm_ex)):
        extrapolated = 2 * loads[800][key] - loads[400][key]
        assert extrapolated == pytest.approx(exact, rel=5e-3), key


# ---------------------------------------------------------------- limits and symmetry


@pytest.mark.parametrize("code", ["naca0012", "naca0006", "naca0021"])
def test_symmetric_section_at_zero_incidence_has_no_lift(code):
    """A symmetric section at alpha = 0 carries no lift, moment or hinge moment (to round-off)."""
    nodes = section_nodes(code, 120, le_hinge=0.15, te_hinge=0.8)
    loads = section_loads(solve_panels(nodes.x, nodes.y), 0.0)
    assert abs(loads["cl"]) < 1e-12 and abs(loads["cm"]) < 1e-12


def test_approaches_thin_airfoil_as_thickness_vanishes():
    """Panel -> thin-airfoil as t -> 0: lift slopes, C_m_gamma and all LE hinge terms within 1.5 %
    at t = 1 % (800 panels), each closer than at t = 4 %. Values needing panels much shorter than the
    local thickness near the TE (C_m_beta, C_l_gamma, TE hinge terms) are checked to move towards
    thin-airfoil theory from 400 to 800 panels at t = 1 %."""
    thin = thin_airfoil_derivatives(0.15, 0.20)
    d04 = panel_derivatives(Naca4(0.0, 0.0, 0.04), panels=800)
    d01 = panel_derivatives(Naca4(0.0, 0.0, 0.01), panels=800)
    d01_coarse = panel_derivatives(Naca4(0.0, 0.0, 0.01), panels=400)

    def err(d, name):
        return abs(getattr(d, name) / getattr(thin, name) - 1.0)

    for name in ("cl_alpha", "cl_beta", "cm_gamma", "ch_le_alpha", "ch_le_beta", "ch_le_gamma"):
        assert err(d01, name) < 0.015, name
        assert err(d01, name) < err(d04, name), name
    for name in ("cm_beta", "cl_gamma", "ch_te_alpha", "ch_te_beta", "ch_te_gamma"):
        assert err(d01, name) < err(d01_coarse, name), name


def test_signs_agree_with_thin_airfoil():
    """All twelve panel derivatives (converged model) carry the thin-airfoil sign (physics.md)."""
    thin = thin_airfoil_derivatives(0.15, 0.20)
    panel = panel_derivatives(panels=200)
    for name in DERIVATIVE_FIELDS:
        if name != "cm_alpha":
            assert np.sign(getattr(panel, name)) == np.sign(getattr(thin, name)), name


def test_pressure_lift_consistent_with_circulation():
    """Pressure-integrated C_l and Kutta-Joukowski C_l (two independent routes) agree within 1 % at
    200 panels and closer at 400 (both converge to the same limit; cambered NACA 2412)."""
    alpha = math.radians(4.0)
    gaps = []
    for n in (200, 400):
        nodes = section_nodes("naca2412", n)
        sol = solve_panels(nodes.x, nodes.y)
        cl_kj = lift_kutta_joukowski(sol, alpha)
        gaps.append(abs(section_loads(sol, alpha)["cl"] / cl_kj - 1.0))
    assert gaps[0] < 0.01 and gaps[1] < gaps[0]


def test_richardson_extrapolation_of_linear_error():
    """f(N) = f_inf + k/N is recovered exactly by the extrapolation (ratio 2)."""
    fine = panel_derivatives(panels=40)
    coarse = fine.replace(**{n: getattr(fine, n) + 0.1 for n in DERIVATIVE_FIELDS})
    out = richardson_extrapolate(coarse, fine)
    for n in DERIVATIVE_FIELDS:
        assert getattr(out, n) == pytest.approx(getattr(fine, n) - 0.1)


# ---------------------------------------------------------------- paper Table 2

PAPER_TABLE2_NUMERICAL = {  # Platanitis & Strganac, Table 2, numerical column [1/rad]
    "cl_alpha": 6.757,
    "cl_beta": 3.774,
    "cm_beta": -0.6719,
    "cl_gamma": -0.1566,
    "cm_gamma": -0.1005,
}


def test_reproduces_paper_table2_numerical_column():
    """All five Table 2 numerical values within 3 % at TABLE2_SETTING (shear, open TE, 160 panels).

    The paper's "Smith-Hess" code and its settings are not given; this setting is the one found to
    reproduce it (docs/aero.md shows the scan). Guards that setting against regressions.

    It is an UNCONVERGED setting: with the open (blunt) trailing edge the panel values drift with
    panel count without a limit (C_l_alpha 6.889 at 100 panels, 6.854 at 160, 6.735 at 800, 6.616
    at 3200; test_open_trailing_edge_does_not_converge). The converged closed-TE shear values
    (Richardson from 800/1600 panels) are C_l_alpha 6.919 (+2.4 % vs Table 2), C_l_beta 3.790
    (+0.4 %), C_m_beta -0.6825 (+1.6 %), C_l_gamma -0.1355 (-13.5 % in magnitude), C_m_gamma -0.0968
    (-3.7 %): the match is to a coarse panelling, not to the converged potential-flow answer.
    """
    d = derivatives(**TABLE2_SETTING)  # type: ignore[arg-type]
    for name, value in PAPER_TABLE2_NUMERICAL.items():
        assert getattr(d, name) == pytest.approx(value, rel=0.03), name
    assert d.source == "panel" and d.has_hinge


def test_closed_trailing_edge_at_160_panels_also_reproduces_table2():
    """Shear with a closed TE at 160 panels (a point on a converging curve) is also within 3 %
    (worst: C_m_gamma -2.7 %, C_l_alpha +2.3 %)."""
    d = derivatives(**{**TABLE2_SETTING, "trailing_edge": "closed"})  # type: ignore[arg-type]
    for name, value in PAPER_TABLE2_NUMERICAL.items():
        assert getattr(d, name) == pytest.approx(value, rel=0.03), name


def test_open_trailing_edge_does_not_converge():
    """Pins the documented limitation: open-TE C_l_alpha keeps falling with panel count (by > 1 %
    from 400 to 1600 panels and still by > 0.5 % from 800 to 1600) while the closed TE has
    converged to within 0.05 % over the same range."""
    cla = {(te, n): panel_derivatives(panels=n, trailing_edge=te).cl_alpha
           for te in ("open", "closed") for n in (400, 800, 1600)}
    assert cla["open", 400] > cla["open", 800] > cla["open", 1600]
    assert cla["open", 400] / cla["open", 1600] - 1 > 0.01
    assert cla["open", 800] / cla["open", 1600] - 1 > 0.005
    assert abs(cla["closed", 400] / cla["closed", 1600] - 1) < 5e-4


def test_default_method_is_panel_and_trailing_edge_follows_method():
    """derivatives() defaults to the panel method; trailing_edge=None is closed for the panel method."""
    d = derivatives(panels=60)
    assert d.source == "panel"
    assert d == derivatives(method="panel", panels=60, trailing_edge="closed")
    assert d != derivatives(method="panel", panels=60, trailing_edge="open")
    assert derivatives(method="thin-airfoil", trailing_edge="open") == derivatives(method="thin-airfoil")


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize("code", ["naca00", "naca12345", "clarky", "naca0000", "naca2012x", ""])
def test_unknown_airfoil_is_error(code):
    with pytest.raises(ValueError, match="unknown airfoil"):
        parse_naca4(code)
    with pytest.raises(ValueError, match="unknown airfoil"):
        derivatives(airfoil=code, method="panel")


@pytest.mark.parametrize("kw", [{"le_chord_fraction": 0.0}, {"le_chord_fraction": 0.6},
                                {"te_chord_fraction": -0.2}, {"te_chord_fraction": 0.5}])
def test_fraction_out_of_range_is_error(kw):
    name = next(iter(kw))
    with pytest.raises(ValueError, match=f"{name} must be in \\[0.01, 0.5\\)"):
        derivatives(method="panel", **kw)


@pytest.mark.parametrize("panels", [10, 18, 201, 0, 2.5, True, 2002, 100000])
def test_bad_panel_count_is_error(panels):
    """The problem file's bound, 20 <= panels <= 2000 and even, for every method."""
    with pytest.raises(ValueError, match="panels must be an even integer >= 20 and <= 2000"):
        derivatives(method="panel", panels=panels)
    with pytest.raises(ValueError, match="panels must be an even integer >= 20 and <= 2000"):
        derivatives(method="thin-airfoil", panels=panels)


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"method": "vortex-lattice"}, "method must be one of"),
        ({"method": "panel", "deflection_model": "hinge"}, "deflection_model must be one of"),
        ({"method": "panel", "trailing_edge": "blunt"}, "trailing_edge must be one of"),
        ({"hinge_source": "wind-tunnel"}, "hinge_source must be one of"),
    ],
)
def test_unknown_option_is_error(kw, match):
    with pytest.raises(ValueError, match=match):
        derivatives(**kw)


def test_provider_hinge_sources():
    """hinge_source chooses the hinge coefficients without touching the lift/moment ones."""
    thin = derivatives(method="thin-airfoil")
    mixed = derivatives(method="thin-airfoil", hinge_source="panel", panels=60)
    panel = derivatives(method="panel", panels=60)
    assert mixed.cl_beta == thin.cl_beta and mixed.ch_le_gamma == panel.ch_le_gamma
    assert mixed.hinge_source == "panel" and mixed.source == "thin-airfoil"
    assert not derivatives(method="panel", panels=60, hinge_source="none").has_hinge

"""Bending-torsion flutter of the flexible wing (gearing_opt/wing/flutter.py; issue 19 part 3).

External values:

- Goland's wing (Goland, M., "The flutter of a uniform cantilever wing", J. Appl. Mech. 12 (1945) A197-A208):
  semi-span 6.096 m, chord 1.8288 m, elastic axis 33 %, centre of gravity 43 % of the chord, 35.71 kg/m,
  8.64 kg m about the elastic axis, EI 9.77e6 N m^2, GJ 0.987e6 N m^2. Strip theory (Theodorsen) at sea-level
  density, 1.225 kg/m^3: U_F = 137 m/s, omega_F = 70.7 rad/s (the classic pair: Goland 1945; Patil, Hodges &
  Cesnik, "Nonlinear aeroelasticity and flight dynamics of high-altitude long-endurance aircraft", J. Aircraft 38
  (2001), Table 2: 137.2 m/s, 70.7 rad/s; Patil & Hodges, "On the importance of aerodynamic and structural
  geometrical nonlinearities in aeroelastic behavior of high-aspect-ratio wings", J. Fluids Struct. 19 (2004)).
  At 1.02 kg/m^3 strip theory gives about 147 m/s (the density later papers quote).
- Uniform cantilever closed forms: first bending 1.875^2 sqrt(EI / (m l^4)), first torsion (pi/2) sqrt(GJ / (I l^2))
  (e.g. Hodges & Pierce, *Introduction to Structural Dynamics and Aeroelasticity*, Ch. 3).

Independent method: a k-method determinant on assumed modes (Rayleigh-Ritz: polynomial bending and sine torsion
shapes, Theodorsen's classical lift and moment written out here), not calling the package's flutter code.
"""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq
from scipy.special import hankel2

import gearing_opt as go
from gearing_opt.optimise.wing.schedule import solve_wing
from gearing_opt.files.schema import ProblemError
from gearing_opt.wing.builder import wing_system
from gearing_opt.wing.flutter import natural_modes, wing_flutter
from gearing_opt.files.wing import wing_problem_from_dict

ROOT = Path(__file__).resolve().parents[1]
GOLAND = ROOT / "problems" / "wing-goland.toml"


def _goland_dict() -> dict:
    return tomllib.loads(GOLAND.read_text())


def _wing(d: dict):
    return wing_problem_from_dict(d, file="t.toml")


def test_goland_sea_level_within_2_percent_and_converged_in_modes() -> None:
    p = go.load(GOLAND)
    res = {n: go.flutter(p, modes=n) for n in (4, 6, 8)}
    r = res[6]
    assert r.found and r.velocity_m_s == pytest.approx(137.0, rel=0.02)
    assert r.frequency_rad_s == pytest.approx(70.7, rel=0.02)
    assert r.dynamic_pressure_Pa == pytest.approx(0.5 * 1.225 * r.velocity_m_s**2, rel=1e-12)
    for n in (4, 8):  # converged in the number of modes
        assert res[n].velocity_m_s == pytest.approx(r.velocity_m_s, rel=1e-3)
        assert res[n].frequency_rad_s == pytest.approx(r.frequency_rad_s, rel=1e-3)
    assert set(r.mode) == {"bending-1", "torsion-1", "torsion-2", "bending-2", "torsion-3", "torsion-4"}
    assert abs(r.mode["torsion-1"]) > 0.1  # bending-torsion flutter: both first modes take part
    assert not r.vg.empty and set(r.vg["mode"]) == set(range(6))


def test_goland_at_1_02_kg_m3_about_147_m_s() -> None:
    d = _goland_dict()
    d["wing"]["air_density"] = 1.02
    r = wing_flutter(_wing(d))
    assert r.velocity_m_s == pytest.approx(147.0, rel=0.02)


def test_goland_frequencies_against_the_closed_forms() -> None:
    """Uncoupled (cg on the elastic axis): the closed forms to 0.1 % (20 elements); coupled: they differ."""
    d = _goland_dict()
    l, m, i_a, ei, gj = 6.096, 35.71, 8.64, 9.77e6, 0.987e6
    bend, tors = 1.875**2 * math.sqrt(ei / (m * l**4)), 0.5 * math.pi * math.sqrt(gj / (i_a * l**2))
    assert bend == pytest.approx(49.5, rel=0.01) and tors == pytest.approx(87.0, rel=0.01)
    d["wing"]["cg_axis"] = d["wing"]["elastic_axis"]
    p = _wing(d)
    assert p.inertia is not None
    nm = natural_modes(p.model, p.inertia)
    assert nm.names[:2] == ("bending-1", "torsion-1")
    assert nm.frequencies[0] == pytest.approx(bend, rel=1e-3)
    assert nm.frequencies[1] == pytest.approx(tors, rel=1e-3)
    pc = go.load(GOLAND)
    coupled = natural_modes(pc.model, pc.inertia).frequencies
    assert abs(coupled[0] / bend - 1) > 0.02 and abs(coupled[1] / tors - 1) > 0.05


def test_all_modes_zero_frequency_root_is_the_static_divergence() -> None:
    """With every mode kept the flutter system's zero-frequency root is the static wing's divergence pressure."""
    d = _goland_dict()
    d["wing"]["stations"] = 8
    p = _wing(d)
    r = wing_flutter(p, modes=1000, points=20)
    assert r.divergence_lambda == pytest.approx(wing_system(p.model).divergence_pressure(), rel=1e-9)


# --- the independent k-method on assumed modes ---------------------------------------------------------------

def _theodorsen(k: float) -> complex:
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return complex(h1 / (h1 + 1j * h0))


def _k_method(semi_span: float, chord: float, ea: float, cg: float, m: float, i_a: float, ei: float, gj: float,
              rho: float, nb: int = 5, nt: int = 5) -> tuple[float, float]:
    """(U_F, omega_F) of a uniform cantilever: bending w = sum (s/l)^(i+1) (i = 1..nb), torsion theta = sum
    sin((2j - 1) pi s / (2 l)); Theodorsen per unit span (h down = -w, alpha = theta nose up); k-method
    K (1 + i g) x = omega^2 (M + A(k)) x, flutter where g = 0."""
    l, b = semi_span, 0.5 * chord
    a = 2.0 * ea - 1.0
    xt = (cg - ea) * chord
    xg, wg = np.polynomial.legendre.leggauss(40)
    s, w = 0.5 * l * (xg + 1.0), 0.5 * l * wg
    eta = s / l
    n = nb + nt
    W, Wpp, T, Tp = (np.zeros((s.size, n)) for _ in range(4))
    for i in range(nb):
        p = i + 2
        W[:, i], Wpp[:, i] = eta**p, p * (p - 1) * eta ** (p - 2) / l**2
    for j in range(nt):
        c = (2 * j + 1) * math.pi / (2 * l)
        T[:, nb + j], Tp[:, nb + j] = np.sin(c * s), c * np.cos(c * s)
    K = ei * Wpp.T @ (w[:, None] * Wpp) + gj * Tp.T @ (w[:, None] * Tp)
    M = m * W.T @ (w[:, None] * W) + i_a * T.T @ (w[:, None] * T) - m * xt * (W.T @ (w[:, None] * T) + T.T @ (w[:, None] * W))

    def aero(k: float) -> np.ndarray:
        """A(k): the generalised aerodynamic force is omega^2 A(k) x at U = omega b / k (Theodorsen; harmonic
        e^(i omega t), h = -w, u = U / omega): per omega^2, lift (up) and moment (nose up) per unit (w, theta)."""
        ck, u = _theodorsen(k), b / k
        circ = [-1j * u, u * u + 1j * u * b * (0.5 - a)]  # (h' + U alpha + b (1/2 - a) alpha') U / omega^2
        lift = [math.pi * rho * b**2 + 2 * math.pi * rho * b * ck * circ[0],
                math.pi * rho * b**2 * (1j * u + b * a) + 2 * math.pi * rho * b * ck * circ[1]]
        mom = [math.pi * rho * b**3 * a + 2 * math.pi * rho * b**2 * (a + 0.5) * ck * circ[0],
               math.pi * rho * b**2 * (-1j * u * b * (0.5 - a) + b**2 * (0.125 + a * a))
               + 2 * math.pi * rho * b**2 * (a + 0.5) * ck * circ[1]]
        return (W.T @ (w[:, None] * (lift[0] * W + lift[1] * T))
                + T.T @ (w[:, None] * (mom[0] * W + mom[1] * T))).astype(complex)

    def roots(k: float) -> np.ndarray:
        return np.asarray(scipy.linalg.eigvals(np.linalg.solve(K, M + aero(k))))

    ks = np.geomspace(3.0, 0.03, 300)
    best: tuple[float, float] | None = None
    tracks = [roots(ks[0])]
    for k in ks[1:]:
        cur = roots(k)
        order = [int(np.argmin(np.abs(cur - p))) for p in tracks[-1]]
        tracks.append(cur[order])
    tr = np.array(tracks)
    g = tr.imag / tr.real
    for j in range(n):
        for i in range(ks.size - 1):
            if g[i, j] < 0 <= g[i + 1, j] and tr[i, j].real > 0:
                def gk(k: float, j: int = j, ref: complex = tr[i, j]) -> float:
                    lam = roots(k)
                    x = lam[int(np.argmin(np.abs(lam - ref)))]
                    return float(x.imag / x.real)
                kf = brentq(gk, ks[i + 1], ks[i], xtol=1e-12)
                lam = roots(kf)
                x = lam[int(np.argmin(np.abs(lam - tr[i, j])))]
                om = 1.0 / math.sqrt(x.real)
                u = om * b / kf
                if best is None or u < best[0]:
                    best = (u, om)
                break
    assert best is not None
    return best


def test_k_method_reproduces_goland() -> None:
    """The independent method itself lands on the published pair (a check of the check)."""
    u, om = _k_method(6.096, 1.8288, 0.33, 0.43, 35.71, 8.64, 9.77e6, 0.987e6, 1.225)
    assert u == pytest.approx(137.0, rel=0.02) and om == pytest.approx(70.7, rel=0.02)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_random_uniform_wings_match_the_assumed_mode_k_method(seed: int) -> None:
    """Random uniform wings: the package (40 elements, 10 natural modes, p-k refined to the exact point) and the
    assumed-mode k-method (5 + 5 shapes) agree on U_F and omega_F within 0.1 % (measured: 9e-5 and 4e-5)."""
    rng = np.random.default_rng(seed)
    span, chord = rng.uniform(4.0, 10.0), rng.uniform(0.8, 2.0)
    ea, cg = rng.uniform(0.28, 0.40), 0.0
    cg = ea + rng.uniform(0.05, 0.15)
    m = rng.uniform(15.0, 60.0)
    x = (cg - ea) * chord
    i_a = m * x * x + m * (rng.uniform(0.2, 0.3) * chord) ** 2
    ei, gj = rng.uniform(3e6, 2e7), rng.uniform(4e5, 2e6)
    rho = rng.uniform(0.8, 1.3)
    u_k, om_k = _k_method(span, chord, ea, cg, m, i_a, ei, gj, rho)
    d = _goland_dict()
    d["wing"].update(semi_span=span, chord=chord, elastic_axis=ea, cg_axis=cg, mass_kg_per_m=m, pitch_inertia_kg_m=i_a,
                     ei=ei, gj=gj, air_density=rho, stations=40)
    q_k = 0.5 * rho * u_k**2
    r = wing_flutter(_wing(d), q_range=(0.05 * q_k, 2.0 * q_k), points=200, modes=10)
    assert r.found
    assert r.velocity_m_s == pytest.approx(u_k, rel=1e-3)
    assert r.frequency_rad_s == pytest.approx(om_k, rel=1e-3)


# --- the schedule's limit ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("margin", [0.15, 0.3])
def test_schedule_points_above_the_flutter_margin_are_excluded_flutter(margin: float) -> None:
    d = _goland_dict()
    d["limits"]["flutter_margin"] = margin
    p = _wing(d)
    res = solve_wing(p)
    q_f = go.flutter(p).dynamic_pressure_Pa
    assert q_f < res.divergence_pressure  # flutter below divergence
    status = [str(s) for s in res.schedule.status_values()]
    for q, s in zip(p.q, status):
        assert s == ("excluded-flutter" if q > (1 - margin) * q_f else "optimal"), (q, s)
    assert any(s == "excluded-flutter" for s in status)
    excl = np.array([s == "excluded-flutter" for s in status])
    assert np.all(np.isnan(res.schedule.output("roll_moment")[excl]))
    assert all(np.all(np.isnan(b.scale[excl])) for b in res.baselines)


def test_without_inertia_no_flutter_limit() -> None:
    d = _goland_dict()
    for k in ("mass_kg_per_m", "cg_axis", "pitch_inertia_kg_m"):
        del d["wing"][k]
    p = _wing(d)
    assert p.inertia is None
    res = solve_wing(p)
    assert res.flutter is None and all(str(s) == "optimal" for s in res.schedule.status_values())


# --- the keys ----------------------------------------------------------------------------------------------------

def _error(d: dict) -> str:
    with pytest.raises(ProblemError) as err:
        _wing(d)
    return str(err.value)


def test_inertia_keys_all_or_none_and_physical() -> None:
    d = _goland_dict()
    del d["wing"]["cg_axis"]
    assert "missing 'cg_axis'" in _error(d)
    d = _goland_dict()
    d["wing"]["pitch_inertia_kg_m"] = 1.0  # < m x_theta^2 = 35.71 (0.1 x 1.8288)^2 = 1.19
    assert "pitch_inertia_kg_m = 1 must exceed" in _error(d)
    d = _goland_dict()
    d["wing"]["sweep_deg"] = 10.0
    assert "unswept" in _error(d)


def test_inertia_from_the_stiffness_csv(tmp_path: Path) -> None:
    """The CSV's optional inertia columns, interpolated to the element middles as gj and ei: uniform columns give
    Goland's flutter point."""
    csv = tmp_path / "s.csv"
    csv.write_text("y_over_semi_span,gj,ei,mass_kg_per_m,cg_axis,pitch_inertia_kg_m\n"
                   "0,0.987e6,9.77e6,35.71,0.43,8.64\n1,0.987e6,9.77e6,35.71,0.43,8.64\n")
    d = _goland_dict()
    for k in ("gj", "ei", "mass_kg_per_m", "cg_axis", "pitch_inertia_kg_m"):
        del d["wing"][k]
    d["wing"]["stiffness_csv"] = str(csv)
    r = wing_flutter(wing_problem_from_dict(d, file="t.toml", path=tmp_path / "t.toml"))
    assert r.velocity_m_s == pytest.approx(go.flutter(go.load(GOLAND)).velocity_m_s, rel=1e-9)
    d2 = copy.deepcopy(d)
    d2["wing"]["mass_kg_per_m"] = 30.0
    assert "also a column of stiffness_csv" in _error(d2)


def test_flutter_command_takes_wing_files(tmp_path: Path) -> None:
    import json

    from gearing_opt.shell.flutter import run_flutter_command

    assert run_flutter_command(GOLAND, tmp_path) == 0
    out = json.loads((tmp_path / "wing-goland" / "flutter" / "flutter.json").read_text())
    assert out["velocity_m_s"] == pytest.approx(137.0, rel=0.02)
    # a wing's point is a dynamic pressure: its keys say q [Pa], none says lambda
    assert out["q_flutter_Pa"] == pytest.approx(out["dynamic_pressure_Pa"], rel=1e-12)
    assert not [k for k in out if k.startswith("lambda")]
    assert (tmp_path / "wing-goland" / "flutter" / "vg.png").is_file()

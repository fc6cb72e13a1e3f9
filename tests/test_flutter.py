"""Flutter and divergence from the dynamic model (gearing_opt.dynamics.flutter).

Guards against: a p-k sweep that misses or misplaces the flutter point, aerodynamics that do not reduce to the
static model at zero frequency, and surface degrees of freedom that are wired with the wrong sign.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq
from scipy.special import hankel2

import gearing_opt as go
from gearing_opt.dynamics import computed_flutter_lambda, dynamic_divergence_lambda, dynamic_model, flutter
from gearing_opt.dynamics.flutter import flutter_of_model, flutter_of_models
from gearing_opt.aero.thin_airfoil import thin_airfoil_derivatives
from gearing_opt.dynamics.model import DynamicModel, static_aero_matrix
from gearing_opt.dynamics.theodorsen import unsteady_thin_airfoil
from gearing_opt.model.response import lambda_divergence_effective

ROOT = Path(__file__).resolve().parents[1]
PROBLEM = ROOT / "problems" / "flutter-paper-ec-m0.08595.toml"


def nondimensional_model(mu: float, a: float, x_alpha: float, r2: float, sigma: float,
                         n_terms: int = 2000) -> DynamicModel:
    """Pitch-plunge section in Hodges & Pierce's parameters (b = 1 m, rho = 1 kg/m^3, omega_alpha = 1 rad/s, s = 1 m).

    Thin-airfoil aerodynamics (C_l_alpha = 2 pi), rigid surfaces, no damping; velocities come out as
    ``U / (b omega_alpha)``.

    Parameters
    ----------
    mu : float       mass ratio m / (pi rho b^2) [-]
    a : float        elastic axis [semichords aft of mid-chord]
    x_alpha : float  c.g. aft of the elastic axis [semichords]
    r2 : float       r_alpha^2 = I_alpha / (m b^2) [-]
    sigma : float    omega_h / omega_alpha [-]

    References
    ----------
    Hodges & Pierce, Sec. 5.5 (the case mu = 20, a = -0.2, x_theta = 0.1, r^2 = 0.24, sigma = 0.4).
    """
    b, rho = 1.0, 1.0
    m = mu * math.pi * rho * b * b
    i_a = m * r2 * b * b
    mass = np.zeros((4, 4))
    mass[0, 0], mass[0, 1], mass[1, 0], mass[1, 1] = m, -m * x_alpha * b, -m * x_alpha * b, i_a
    d = thin_airfoil_derivatives(0.15, 0.20)
    e_over_c = 0.5 * (a + 0.5)
    plate = unsteady_thin_airfoil(a, 0.6, -0.7, n_terms)
    r_p = plate.r.copy()
    q_p = np.array([0.0, 1.0, d.cl_beta / d.cl_alpha, d.cl_gamma / d.cl_alpha])
    kstat = static_aero_matrix(d, e_over_c, 0.2, 0.15)
    return DynamicModel(mass=mass, damping=np.zeros((4, 4)), stiffness=np.diag([m * sigma**2, i_a, 0.0, 0.0]),
                        chord=2 * b, span=1.0, air_density=rho, k_alpha=i_a, free=(0, 1), r_p=r_p, q_p=q_p,
                        q1=plate.q1.copy(), residual=kstat - np.outer(r_p, q_p), b1=plate.b1.copy(),
                        b2=plate.b2.copy(), plate=plate)


def _k_method_flutter_speed(mu: float, a: float, xa: float, r2: float, sigma: float) -> tuple[float, float]:
    """Independent k-method (Hodges & Pierce Sec. 5.5.2), written from the textbook's pitch-plunge formulas.

    Nondimensional, b = omega_theta = 1, h positive DOWN as in the textbook. For each reduced frequency k the
    flutter equation is an eigenproblem for Z = (omega_theta / omega)^2 (1 + i g); flutter speeds are the zeros of
    g(k). Returns the lowest (U_F / (b omega_theta), omega_F / omega_theta).
    """
    def lift_moment(k: float) -> np.ndarray:
        ck = hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))
        # Theodorsen: forces per pi rho b^3 omega^2 (h/b, theta), Bisplinghoff's l_h, l_a, m_h, m_a
        lh = 1 - 2j * ck / k
        la = -a - 1j / k - 2 * ck / k**2 - 2j * ck * (0.5 - a) / k
        mh = -a + 2j * ck * (a + 0.5) / k
        ma = 1 / 8 + a * a - 1j * (0.5 - a) / k + 2 * ck * (a + 0.5) / k**2 + 2j * ck * (a + 0.5) * (0.5 - a) / k
        return np.array([[lh, la], [mh, ma]])

    def eig(k: float) -> np.ndarray:
        mass = mu * np.array([[1.0, xa], [xa, r2]])
        stiff = mu * np.array([[sigma**2, 0.0], [0.0, r2]])
        z = np.linalg.eigvals(np.linalg.solve(stiff, mass + lift_moment(k)))
        return z[np.argsort(z.real)]

    ks = np.geomspace(3.0, 0.02, 800)
    zs = np.array([eig(k) for k in ks])
    best = (math.inf, math.nan)
    for j in range(2):
        g = zs[:, j].imag / zs[:, j].real
        for i in range(len(ks) - 1):
            if g[i] * g[i + 1] < 0 and zs[i, j].real > 0:
                kf = brentq(lambda k: (lambda z: z.imag / z.real)(eig(k)[j]), ks[i + 1], ks[i], xtol=1e-14)
                z = eig(kf)[j]
                om = 1 / math.sqrt(z.real)
                u = om / kf
                if u < best[0]:
                    best = (u, om)
    return best


def _sample(rng: np.random.Generator) -> tuple[float, float, float, float, float]:
    while True:
        mu, a, xa = rng.uniform(5, 100), rng.uniform(-0.6, 0.2), rng.uniform(0.0, 0.4)
        r2, sigma = rng.uniform(0.1, 0.5), rng.uniform(0.2, 1.2)
        if r2 > xa * xa + 0.02:
            return mu, a, xa, r2, sigma


@pytest.mark.parametrize("seed", range(8))
def test_pk_flutter_matches_independent_k_method(seed: int) -> None:
    """Random pitch-plunge sets (mu 5-100, a -0.6..0.2, x_theta 0-0.4, r^2 0.1-0.5, sigma 0.2-1.2): p-k + exact
    refinement vs the k-method's g = 0 crossing: flutter speed and frequency within 0.1 %."""
    mu, a, xa, r2, sigma = _sample(np.random.default_rng(seed))
    u_k, om_k = _k_method_flutter_speed(mu, a, xa, r2, sigma)
    m = nondimensional_model(mu, a, xa, r2, sigma)
    u_max = 1.3 * u_k if math.isfinite(u_k) else 30.0
    res = flutter_of_model(m, np.linspace(m.lam_from_velocity(0.02), m.lam_from_velocity(u_max), 400))
    if not math.isfinite(u_k):
        assert not res.found
        return
    assert res.found
    assert res.velocity_m_s == pytest.approx(u_k, rel=1e-3)
    assert res.frequency_rad_s == pytest.approx(om_k, rel=1e-3)


def test_textbook_case() -> None:
    """Hodges & Pierce's case mu = 20, a = -0.2, x_theta = 0.1, r^2 = 0.24, sigma = 0.4: U_F / (b omega_theta)
    near 2.18 with Theodorsen (2.165 quoted for Peters' finite-state model). We get 2.184, omega_F = 0.649."""
    m = nondimensional_model(20.0, -0.2, 0.1, 0.24, 0.4)
    res = flutter_of_model(m, np.linspace(m.lam_from_velocity(0.05), m.lam_from_velocity(4.0), 200))
    assert res.found
    assert res.velocity_m_s == pytest.approx(2.18, abs=0.01)
    assert res.frequency_rad_s == pytest.approx(_k_method_flutter_speed(20.0, -0.2, 0.1, 0.24, 0.4)[1], rel=1e-3)


def test_batched_sweep_equals_one_model_at_a_time() -> None:
    """Invariant of the batched p-k (flutter_of_models): models swept together (different damping, one stack of
    eigenproblems per iteration) give each the V-g data and flutter point it gets alone, to the last bit; the
    flutter points come without the p-k sweep, which runs (once, for all models) when a V-g table is asked for."""
    m = dynamic_model(go.load_problem(PROBLEM))
    models = [dataclasses.replace(m, damping=s * m.damping) for s in (0.0, 0.6, 1.0)]
    grid = np.linspace(0.01, 3.0, 120)
    together = flutter_of_models(models, grid)
    assert all(r.found for r in together) and "roots" not in together[0].sweep.__dict__
    assert together[0].vg is not None and all("roots" in r.sweep.__dict__ for r in together)
    for mod, res in zip(models, together):
        alone = flutter_of_model(mod, grid)
        assert res.lambda_ == alone.lambda_ and res.frequency_rad_s == alone.frequency_rad_s
        pd.testing.assert_frame_equal(res.vg, alone.vg, check_exact=True)
    assert len({r.lambda_ for r in together}) == 3  # the damping moves the onset: three different searches


def _with_inertia(path: Path, **actuators: float) -> go.Problem:
    p = go.load_problem(path)
    inertia = go.load_problem(PROBLEM).inertia
    assert inertia is not None
    inertia = dataclasses.replace(inertia, te_inertia=2e-4, le_inertia=1e-4, te_static_moment=1e-3,
                                  le_static_moment=-5e-4)
    act = dataclasses.replace(p.actuators, **actuators) if actuators else p.actuators
    return dataclasses.replace(p, inertia=inertia, actuators=act)


@pytest.mark.parametrize("name, actuators", [
    ("paper-ec-0.06365.toml", {}),
    ("paper-ec-0.06365.toml", {"te_stiffness": 0.5, "le_stiffness": 1.2}),
    ("paper-ec-m0.08595-compliant.toml", {}),
    ("paper-ec-0.toml", {"te_stiffness": 0.8}),
    ("compliance-soft-servos.toml", {}),
])
def test_dynamic_divergence_equals_static(name: str, actuators: dict[str, float]) -> None:
    """The zero-frequency root of the dynamic model is the static model's divergence (rigid and compliant), 1e-6."""
    p = _with_inertia(ROOT / "problems" / name, **actuators)
    static = lambda_divergence_effective(p)
    dyn = dynamic_divergence_lambda(dynamic_model(p))
    if math.isinf(static):
        assert math.isinf(dyn)
    else:
        assert dyn == pytest.approx(static, rel=1e-6)


def test_rigid_divergence_is_paper_value() -> None:
    """e/c = 0.06365, rigid servos: the dynamic model diverges at the paper's lambda_DIV = 2.325 (Eq. 9)."""
    p = _with_inertia(ROOT / "problems" / "paper-ec-0.06365.toml", te_stiffness=math.inf, le_stiffness=math.inf)
    assert dynamic_divergence_lambda(dynamic_model(p)) == pytest.approx(2.325, rel=1e-3)


def test_le_overbalance_is_a_static_surface_divergence() -> None:
    """Compliant LE (C_h_gamma > 0, overbalanced) at e < 0: the dynamic model has a zero-frequency root where the
    compliant static model diverges (lambda 1.85), and its mode is dominated by the LE surface."""
    p = _with_inertia(ROOT / "problems" / "paper-ec-m0.08595-compliant.toml")
    m = dynamic_model(p)
    lam_d = dynamic_divergence_lambda(m)
    assert lam_d == pytest.approx(lambda_divergence_effective(p), rel=1e-6)
    assert lam_d == pytest.approx(1.85, abs=0.01)
    f = list(m.free)
    q = m.dynamic_pressure(lam_d)
    kk = m.stiffness[np.ix_(f, f)] - q * (m.aero_scale() * m.steady_aero())[np.ix_(f, f)]
    _, sv, vh = np.linalg.svd(kk)
    assert sv[-1] < 1e-9 * sv[0]
    vec = np.abs(vh[-1])
    names = m.dof_names
    assert vec[names.index("gamma")] > 2 * max(vec[names.index("alpha")], vec[names.index("beta")])
    # and with the LE servo stiffened the surface divergence moves away (no divergence below 3)
    stiff = dataclasses.replace(p, actuators=dataclasses.replace(p.actuators, le_stiffness=50.0))
    assert dynamic_divergence_lambda(dynamic_model(stiff)) > 3.0


def test_soft_te_servo_surface_flutter_disappears_when_stiffened() -> None:
    """A soft TE servo (k_te = 0.049 N m/rad, surface mass-overbalanced: c.g. 2.2 cm ahead of the hinge) gives a
    surface-dominated flutter at low lambda; with the servo stiffened the lowest flutter is the wing's own
    bending-torsion flutter at the rigid-servo lambda_F (within 2 %) with a small surface amplitude."""
    base = go.load_problem(PROBLEM)
    assert base.inertia is not None
    rigid = flutter(base, (0.01, 3.0))

    def with_te(k_te: float) -> go.Problem:
        assert base.inertia is not None
        return dataclasses.replace(base, actuators=dataclasses.replace(base.actuators, te_stiffness=k_te),
                                   inertia=dataclasses.replace(base.inertia, te_inertia=2.5e-4,
                                                               te_static_moment=-5.5e-3))

    soft = flutter(with_te(0.049), (0.01, 3.0))
    assert soft.found and soft.lambda_ < 0.5 * rigid.lambda_
    assert abs(soft.mode["beta"]) > 3 * abs(soft.mode["alpha"])
    for k_te in (50.0, 500.0):
        stiff = flutter(with_te(k_te), (0.01, 3.0))
        assert stiff.found
        assert stiff.lambda_ == pytest.approx(rigid.lambda_, rel=0.02)
        assert abs(stiff.mode["beta"]) < 0.2 * abs(stiff.mode["alpha"])


def test_shipped_problem_reproduces_paper_flutter_points() -> None:
    """flutter-paper-ec-m0.08595: lambda_F = 1.145 (U = 12.7 m/s), paper p. 5; the same wing moved to e/c = 0
    (S_alpha, I_alpha by the parallel-axis theorem) gives 1.275 (13.4 m/s), both with Table 1's damping (opted in
    here: the shipped file takes the conservative undamped point). Tolerance 0.5 % (inputs rounded)."""
    p = go.replace_problem(go.load_problem(PROBLEM), inertia={"flutter_with_damping": True})
    res = flutter(p)
    assert res.found
    assert res.lambda_ == pytest.approx(1.145, rel=5e-3)
    assert res.velocity_m_s == pytest.approx(12.7, rel=5e-3)
    assert computed_flutter_lambda(p) == pytest.approx(res.lambda_, rel=1e-9)
    assert p.inertia is not None
    c = p.section.chord
    m_w = 4.34
    x_cg = p.inertia.static_moment / m_w + 0.16405 * c
    i_cg = p.inertia.pitch_inertia - m_w * (x_cg - 0.16405 * c) ** 2
    arm = x_cg - 0.25 * c
    p0 = dataclasses.replace(p, section=dataclasses.replace(p.section, e_over_c=0.0),
                             inertia=dataclasses.replace(p.inertia, static_moment=m_w * arm,
                                                         pitch_inertia=i_cg + m_w * arm**2))
    res0 = flutter(p0)
    assert res0.lambda_ == pytest.approx(1.275, rel=5e-3)
    assert res0.velocity_m_s == pytest.approx(13.4, rel=5e-3)


def test_flutter_point_is_a_root_and_vg_crosses_zero() -> None:
    """At the returned point the flutter determinant vanishes, and the V-g data change sign there."""
    from gearing_opt.dynamics.flutter import flutter_determinant

    p = go.load_problem(PROBLEM)
    res = flutter(p)
    m = dynamic_model(p)
    assert abs(flutter_determinant(m, res.lambda_, res.frequency_rad_s)) < 1e-8
    vg = res.vg[res.vg["mode"] == res.critical_mode]
    below = vg[vg["lambda"] < 0.98 * res.lambda_]["damping_g"].to_numpy()
    above = vg[vg["lambda"] > 1.02 * res.lambda_]["damping_g"].to_numpy()
    assert below[-1] < 0 < above[0]
    assert set(vg.columns) >= {"lambda", "velocity_m_s", "damping_g", "frequency_rad_s", "frequency_Hz"}


def test_errors() -> None:
    p = go.load_problem(ROOT / "problems" / "paper-ec-m0.08595.toml")
    with pytest.raises(ValueError, match=r"\[inertia\]"):
        computed_flutter_lambda(p)
    q = go.load_problem(ROOT / "problems" / "paper-ec-m0.08595-compliant.toml")
    inertia = go.load_problem(PROBLEM).inertia
    with pytest.raises(ValueError, match="te_inertia_kg_m2"):
        dynamic_model(dataclasses.replace(q, inertia=inertia))
    with pytest.raises(ValueError, match="lam_range"):
        flutter(go.load_problem(PROBLEM), (1.0, 0.5))


def test_flutter_command_writes_table_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`gearing-opt flutter FILE --out DIR`: exit 0 and DIR/<name>/flutter/{vg.csv, flutter.json, vg.png, vf.png};
    a problem without [inertia] and a missing file are one-line errors with exit 1."""
    import json

    import pandas as pd

    from gearing_opt.shell.cli import main

    assert main(["flutter", str(PROBLEM), "--out", str(tmp_path), "--points", "60"]) == 0
    folder = tmp_path / "flutter-paper-ec-m0.08595" / "flutter"
    assert {p.name for p in folder.iterdir()} == {"vg.csv", "flutter.json", "vg.png", "vf.png"}
    point = json.loads((folder / "flutter.json").read_text())
    assert point["found"] and point["lambda_flutter"] == pytest.approx(1.145, rel=5e-3)
    # the undamped point next to it, and the limit the schedule uses (the shipped file takes the conservative one)
    assert point["lambda_flutter_undamped"] == pytest.approx(0.706, rel=5e-3)
    assert point["lambda_flutter_schedule_limit"] == pytest.approx(point["lambda_flutter_undamped"], rel=1e-12)
    out = capsys.readouterr().out
    assert "without viscous damping at lambda = 0.706" in out and "schedule limit lambda_F = 0.706" in out
    table = pd.read_csv(folder / "vg.csv")
    assert len(table) == 60 * 2 and table["velocity_m_s"].is_monotonic_increasing is False
    capsys.readouterr()
    assert main(["flutter", str(ROOT / "problems" / "paper-ec-m0.08595.toml"), "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "[inertia]" in err[0] and "Traceback" not in err[0]
    assert main(["flutter", str(tmp_path / "missing.toml"), "--out", str(tmp_path)]) == 1


def test_third_configuration_diverges_before_it_flutters() -> None:
    """Paper p. 5: at e/c = 0.06365 'divergence is the limiting case' (lambda_DIV = 2.325, U = 18.1 m/s). The
    shipped wing (its c.g. and inertia moved to that axis by the parallel-axis theorem) has no flutter below
    lambda = 2.325 and its dynamic model diverges there (1e-3)."""
    p = go.load_problem(PROBLEM)
    assert p.inertia is not None
    c, m_w = p.section.chord, 4.34
    x_cg = p.inertia.static_moment / m_w + 0.16405 * c
    i_cg = p.inertia.pitch_inertia - m_w * (x_cg - 0.16405 * c) ** 2
    arm = x_cg - (0.25 + 0.06365) * c
    p3 = dataclasses.replace(p, section=dataclasses.replace(p.section, e_over_c=0.06365),
                             inertia=dataclasses.replace(p.inertia, static_moment=m_w * arm,
                                                         pitch_inertia=i_cg + m_w * arm**2))
    res = flutter(p3, (0.01, 2.325))
    assert not res.found
    assert res.divergence_lambda == pytest.approx(2.325, rel=1e-3)
    assert dynamic_model(p3).velocity(res.divergence_lambda) == pytest.approx(18.1, rel=2e-3)


def test_indefinite_mass_matrix_is_refused_at_load() -> None:
    """I_alpha < S_alpha^2 / m (0.001 < 0.2319^2 / 12.387 = 0.00434) is no real body: one line naming the keys."""
    p = go.load_problem(PROBLEM)
    with pytest.raises(go.ProblemError) as err:
        go.replace_problem(p, inertia={"pitch_inertia_kg_m2": 0.001})
    text = str(err.value)
    assert "\n" not in text and "pitch_inertia_kg_m2" in text and "static_moment_kg_m" in text
    # just above the bound loads (the check is the kinetic energy's sign, not a margin)
    go.replace_problem(p, inertia={"pitch_inertia_kg_m2": 1.01 * 0.2318823**2 / 12.387})
    # a TE surface whose static moment is too large for its inertia about the hinge (S^2 / I_s = 10 kg, yet the
    # surface is part of a 12.4 kg wing whose coupling then makes M indefinite)
    with pytest.raises(go.ProblemError, match="te_static_moment_kg_m"):
        go.replace_problem(p, actuators={"te_stiffness": 5.0, "le_stiffness": 10.0},
                           inertia={"te_inertia_kg_m2": 1e-5, "le_inertia_kg_m2": 1e-5, "te_static_moment_kg_m": 0.01})


def _det_full(m: "go.dynamics.DynamicModel", lam: float, om: float) -> np.ndarray:
    """The flutter matrix -omega^2 M + i omega C + K - q A(k) over the free coordinates, written out here."""
    f = list(m.free)
    q = m.dynamic_pressure(lam)
    k = om * m.semichord / m.velocity(lam)
    ck = hankel2(1, k) / (hankel2(1, k) + 1j * hankel2(0, k))
    ik = 1j * k
    g = m.residual + ik * m.b1 + ik**2 * m.b2 + ck * np.outer(m.r_p, m.q_p + ik * m.q1)
    b = m.semichord
    t = np.array([1 / b, 1, 1, 1])
    a = q * 4 * b * b * m.span * np.outer(t, t) * g
    d = -om**2 * m.mass + 1j * om * m.damping + m.stiffness - a
    return d[np.ix_(f, f)]


def _case_a() -> go.Problem:
    p = go.load_problem(PROBLEM)
    return go.replace_problem(p, aero={"hinge_source": "panel"}, actuators={"te_stiffness": 5, "le_stiffness": 10},
                              inertia={"te_inertia_kg_m2": 1e-5, "le_inertia_kg_m2": 1e-5})


def test_tracked_modes_stay_distinct() -> None:
    """Reviewer's case A: two modes had merged onto one root (903.77 rad/s) and reported an all-zero mode shape.
    At every lambda the tracked roots must be distinct, and there are as many as degrees of freedom."""
    res = flutter(_case_a())
    for _, grp in res.vg.groupby("lambda"):
        p = grp["real_part_1_s"].to_numpy() + 1j * grp["frequency_rad_s"].to_numpy()
        p = p[np.isfinite(p)]
        gaps = np.abs(p[:, None] - p[None, :]) + np.eye(p.size) * 1e300
        assert np.all(gaps > 1e-6 * np.abs(p)[:, None])
    assert res.found and max(abs(v) for v in res.mode.values()) > 0.5  # normalised: the reference entry is 1


def test_servo_damping_removes_the_undamped_surface_instability() -> None:
    """Case A's LE surface (no damping, 903 rad/s) is unstable by g <= 2e-3 from lambda 0.30; 1e-5 N m s on the
    hinges (zeta = c / (2 sqrt(k I)) = 0.5 % for the LE surface) removes it, leaving the wing's pitch-plunge
    flutter, which lies near the rigid-servo value and far above 0.30."""
    und = flutter(_case_a())
    damped = flutter(go.replace_problem(_case_a(), inertia={"te_damping_N_m_s": 1e-5, "le_damping_N_m_s": 1e-5}))
    assert und.found and und.frequency_rad_s > 500.0 and und.lambda_ < 0.5
    assert damped.found and damped.frequency_rad_s < 30.0 and damped.lambda_ > 0.9
    p = go.replace_problem(_case_a(), inertia={"le_damping_N_m_s": 1e-3})
    assert dynamic_model(p).damping[3, 3] == 1e-3


@pytest.mark.parametrize("seed", range(6))
def test_reported_flutter_is_a_genuine_root_on_random_compliant_problems(seed: int) -> None:
    """The reported point must (i) make the flutter matrix singular (smallest singular value ~0, checked with the
    matrix written out in this test), (ii) come with a nonzero mode that is that null vector, and (iii) sit where
    the critical mode's damping goes from clearly negative to clearly positive (beyond 1e-4 in g) in the sweep."""
    rng = np.random.default_rng(100 + seed)
    p = go.load_problem(PROBLEM)
    ks = 10 ** rng.uniform(-0.5, 1.5, 2)
    inert = 10 ** rng.uniform(-5, -3, 2)
    q = go.replace_problem(p, aero={"hinge_source": str(rng.choice(["panel", "thin-airfoil"]))},
                           actuators={"te_stiffness": float(ks[0]), "le_stiffness": float(ks[1])},
                           inertia={"te_inertia_kg_m2": float(inert[0]), "le_inertia_kg_m2": float(inert[1]),
                                    "te_damping_N_m_s": float(rng.choice([0.0, 1e-4])),
                                    "le_damping_N_m_s": float(rng.choice([0.0, 1e-4]))})
    res = flutter(q)
    if not res.found:
        g = res.vg["damping_g"].to_numpy()
        assert not np.any(g[np.isfinite(g)] > 1e-3)  # no mode clearly unstable was missed
        return
    m = dynamic_model(q)
    d = _det_full(m, res.lambda_, res.frequency_rad_s)
    t = np.array([1 / m.semichord if i == 0 else 1.0 for i in m.free])
    sv = np.linalg.svd(d / t[:, None] / t[None, :], compute_uv=False)
    assert sv[-1] < 1e-7 * sv[0]
    x = np.array([res.mode[n] for n in m.dof_names])
    assert np.max(np.abs(x * t)) >= 1.0 - 1e-12
    assert np.linalg.norm((d / t[:, None]) @ x) < 1e-6 * sv[0] * np.linalg.norm(x * t)
    grp = res.vg[res.vg["mode"] == res.critical_mode]
    lam, g = grp["lambda"].to_numpy(), grp["damping_g"].to_numpy()
    before, after = g[lam < res.lambda_], g[lam > res.lambda_]
    assert before.size and before[-1] < 0
    assert np.nanmax(after) > 1e-4


def test_undamped_flutter_is_reported_and_the_limit_is_conservative_unless_opted_in() -> None:
    """The shipped masses were fitted with Table 1's viscous damping (paper's 12.7 m/s read as damped); without it
    (c_h = c_alpha = 0, set here through the problem file's keys, an independent route to the undamped model) the
    wing flutters lower. The schedule limit is the smaller value unless [inertia] flutter_with_damping = true."""
    p = go.replace_problem(go.load_problem(PROBLEM), inertia={"flutter_with_damping": True})
    assert p.inertia is not None and p.inertia.flutter_with_damping
    assert go.load_problem(PROBLEM).inertia.flutter_with_damping is False  # the shipped file: conservative
    res = flutter(p)
    bare = flutter(go.replace_problem(p, inertia={"plunge_damping_kg_s": 0.0, "pitch_damping_N_m_s": 0.0}))
    assert res.undamped_lambda == pytest.approx(bare.lambda_, rel=1e-9)
    assert res.undamped_velocity_m_s == pytest.approx(bare.velocity_m_s, rel=1e-9)
    assert bare.undamped_lambda == bare.lambda_  # nothing to remove
    # the paper: damping raises the onset by about 2-3 m/s
    assert 2.0 < res.velocity_m_s - res.undamped_velocity_m_s < 3.0
    assert computed_flutter_lambda(p) == pytest.approx(res.lambda_, rel=1e-12)
    default = go.replace_problem(p, inertia={"flutter_with_damping": None})
    assert computed_flutter_lambda(default) == pytest.approx(min(res.lambda_, bare.lambda_), rel=1e-9)
    from gearing_opt.optimise.margin import flutter_limit

    assert flutter_limit(default)[0] == pytest.approx(bare.lambda_, rel=1e-9)
    assert "flutter_with_damping" in go.problem_to_dict(default)["inertia"]


def test_vg_modes_are_named_by_commensurate_measures_and_json_has_units(tmp_path: Path) -> None:
    """In vacuo, the shipped wing's modes are (h/b, alpha) ~ (0.24, 1) at 2.03 Hz and (0.30, 1) at 2.94 Hz: by
    amplitude both would be 'alpha'. Their kinetic energy M_ii x_i^2 splits 43/57 % and 54/46 % (plunge/pitch),
    so the slow mode is pitch-dominated and the fast one plunge-dominated. Computed here from the 2x2 frequency
    equation det(K - w^2 M) = 0 in closed form."""
    import json

    from gearing_opt.shell.flutter import write_flutter_outputs

    p = go.load_problem(PROBLEM)
    assert p.inertia is not None
    m_, s_, i_ = p.inertia.plunge_mass, p.inertia.static_moment, p.inertia.pitch_inertia
    kh, ka = p.section.k_h, p.section.k_alpha
    # (kh - w2 m) h + w2 S alpha = 0 (M_h,alpha = -S): h / alpha = -w2 S / (kh - w2 m)
    a2, a1, a0 = m_ * i_ - s_**2, -(kh * i_ + ka * m_), kh * ka
    w2s = sorted(np.roots([a2, a1, a0]).real)
    expect = []
    for w2 in w2s:
        h = -w2 * s_ / (kh - w2 * m_)
        expect.append("plunge" if m_ * h * h > i_ else "alpha")
    assert expect == ["alpha", "plunge"]
    res = flutter(p, points=20)
    names = res.vg.groupby("mode")["mode_name"].first().tolist()
    assert names == expect
    labels = res.vg.groupby("mode")["mode_label"].first().tolist()
    assert f"{math.sqrt(w2s[0]) / (2 * math.pi):.3g} Hz" in labels[0] and "h/b" in labels[0]
    write_flutter_outputs(res, tmp_path, "t", 0.5 * p.section.chord)
    point = json.loads((tmp_path / "flutter.json").read_text())
    assert point["mode"]["plunge"]["unit"] == "m" and point["mode"]["alpha"]["unit"] == "rad"
    assert point["mode"]["plunge"]["amplitude_over_semichord"] == pytest.approx(
        point["mode"]["plunge"]["amplitude"] / (0.5 * 0.3810), rel=1e-12)
    assert point["mode"]["alpha"]["amplitude"] == pytest.approx(1.0, rel=1e-12)


def test_check_warns_of_a_rigid_servo_flutter_point_with_compliant_servos() -> None:
    """robust-hinge-stiffness (servos 1.5 / 3.0 N m/rad) and paper-ec-m0.08595-compliant give [limits]
    flutter_lambda with compliant servos and no [inertia]: warned as possibly unconservative; a compliant problem
    with no flutter point at all is warned too; the rigid paper problem and the problem with [inertia] are not."""
    from gearing_opt.files.section import problem_warnings

    def flags(name: str) -> list[str]:
        return [w for w in problem_warnings(go.load_problem(ROOT / "problems" / f"{name}.toml"))
                if "compliant servos" in w]

    (w,) = flags("robust-hinge-stiffness")
    assert "flutter_lambda = 0.98" in w and "unconservative" in w and "\n" not in w
    (w,) = flags("paper-ec-m0.08595-compliant")
    assert "flutter_lambda = 0.66" in w and "unconservative" in w
    p = go.replace_problem(go.load_problem(ROOT / "problems" / "paper-ec-m0.08595-compliant.toml"),
                           limits={"flutter_lambda": None})
    (w,) = [w for w in problem_warnings(p) if "compliant servos" in w]
    assert "no flutter point" in w
    assert flags("paper-ec-m0.08595") == [] and flags("flutter-paper-ec-m0.08595") == []
    p = _with_inertia(ROOT / "problems" / "robust-hinge-stiffness.toml")
    assert [w for w in problem_warnings(p) if "compliant servos" in w] == []

"""Least-squares calibration: recovery of known parameters from synthetic noisy data.

Synthetic measurements are generated from the paper's experimental derivative values (Table 2,
used here only as "true" parameters) and from chosen servo stiffnesses, plus Gaussian noise.
The fits must recover them within their own 3-sigma intervals for several seeds (issue 3), and the
standard errors must be honest (about 68 % of 1-sigma intervals cover the truth over many seeds).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go
from gearing_opt.aero.calibrate import (
    StiffnessCalibration,
    calibrate,
    calibrate_derivatives,
    calibrate_stiffness,
    read_calibration_csv,
    stiffness_inputs,
)
from gearing_opt.aero.thin_airfoil import thin_airfoil_derivatives

TRUE = {"cl_alpha": 6.441, "cl_beta": 3.051, "cm_beta": -0.5133, "cl_gamma": -0.1717,
        "cm_gamma": -0.1126, "cm_alpha": 0.0}


def _sweeps(rng: np.random.Generator, noise: float, with_sweep_column: bool = False) -> pd.DataFrame:
    """Individual alpha, beta and gamma sweeps (the paper's procedure), noisy cl and cm."""
    rows = []
    for angle, grid in (("alpha", np.linspace(-6, 6, 13)), ("beta", np.linspace(-10, 10, 11)),
                        ("gamma", np.linspace(-20, 20, 11))):
        for value in grid:
            a = {"alpha": 0.0, "beta": 0.0, "gamma": 0.0, angle: float(value)}
            r = {k: math.radians(v) for k, v in a.items()}
            cl = TRUE["cl_alpha"] * r["alpha"] + TRUE["cl_beta"] * r["beta"] + TRUE["cl_gamma"] * r["gamma"]
            cm = TRUE["cm_alpha"] * r["alpha"] + TRUE["cm_beta"] * r["beta"] + TRUE["cm_gamma"] * r["gamma"]
            row = {"alpha_deg": a["alpha"], "beta_deg": a["beta"], "gamma_deg": a["gamma"],
                   "cl": cl + 0.01 + rng.normal(0, noise), "cm": cm - 0.002 + rng.normal(0, noise / 5)}
            if with_sweep_column:
                row["sweep"] = angle
            rows.append(row)
    return pd.DataFrame(rows)


@pytest.mark.parametrize("seed", range(6))
def test_derivatives_recovered_within_three_sigma(seed):
    """Every estimate lies within 3 standard errors of the value the data were made from."""
    cal = calibrate_derivatives(_sweeps(np.random.default_rng(seed), noise=0.01))
    for name, value in TRUE.items():
        fit = cal[name]
        assert abs(fit.estimate - value) <= 3 * fit.std_error, (name, fit)
        assert fit.std_error > 0


def test_standard_errors_are_calibrated():
    """Over 300 seeds the 1-sigma intervals cover the truth 60-76 % of the time (68 % expected)."""
    hits, total = 0, 0
    for seed in range(300):
        cal = calibrate_derivatives(_sweeps(np.random.default_rng(1000 + seed), noise=0.01))
        for name, value in TRUE.items():
            hits += abs(cal[name].estimate - value) <= cal[name].std_error
            total += 1
    assert 0.60 < hits / total < 0.76


def test_noise_free_data_fit_exactly():
    """Without noise: estimates exact, R^2 = 1 and standard errors ~ 0."""
    cal = calibrate_derivatives(_sweeps(np.random.default_rng(0), noise=0.0))
    for name, value in TRUE.items():
        assert cal[name].estimate == pytest.approx(value, abs=1e-12)
        assert cal[name].std_error < 1e-10
        if value != 0.0:
            assert cal[name].r_squared == pytest.approx(1.0)
    d = cal.derivatives()
    assert d.cl_beta == pytest.approx(TRUE["cl_beta"]) and d.source == "calibrated"


def test_r_squared_matches_definition_and_falls_with_noise():
    """R^2 = 1 - RSS/TSS (checked against numpy.polyfit) and smaller for noisier data."""
    df = _sweeps(np.random.default_rng(3), noise=0.02)
    cal = calibrate_derivatives(df)
    rows = df["gamma_deg"] != 0
    rows |= (df[["alpha_deg", "beta_deg", "gamma_deg"]] == 0).all(axis=1)
    x, y = np.radians(df.loc[rows, "gamma_deg"]), df.loc[rows, "cm"]
    slope, icpt = np.polyfit(x, y, 1)
    r2 = 1 - np.sum((y - slope * x - icpt) ** 2) / np.sum((y - y.mean()) ** 2)
    assert cal["cm_gamma"].estimate == pytest.approx(slope)
    assert cal["cm_gamma"].r_squared == pytest.approx(r2)
    quiet = calibrate_derivatives(_sweeps(np.random.default_rng(3), noise=0.002))
    assert quiet["cm_gamma"].r_squared > cal["cm_gamma"].r_squared


def test_sweep_column_and_csv_round_trip(tmp_path):
    """A CSV with a 'sweep' column reads back and gives the same fits as the inferred series."""
    df = _sweeps(np.random.default_rng(7), noise=0.01, with_sweep_column=True)
    path = tmp_path / "derivs.csv"
    df.to_csv(path, index=False)
    a = calibrate(path)
    b = calibrate_derivatives(df.drop(columns="sweep"))
    # the origin rows are shared by all series without the column; estimates stay within 1 SE
    for fit in a.fits:
        assert abs(fit.estimate - b[fit.name].estimate) < fit.std_error
    assert list(a.as_frame().columns) == ["derivative", "estimate_per_rad", "std_error_per_rad",
                                         "r_squared", "n_points"]


def test_bad_derivative_data_are_errors(tmp_path):
    df = _sweeps(np.random.default_rng(0), noise=0.01)
    with pytest.raises(ValueError, match="lack column"):
        calibrate_derivatives(df.drop(columns="cm"))
    mixed = df.copy()
    mixed.loc[0, "beta_deg"] = 2.0
    with pytest.raises(ValueError, match="add a 'sweep' column"):
        calibrate_derivatives(mixed)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\n")
    with pytest.raises(ValueError, match="needs columns"):
        read_calibration_csv(bad)


# ---------------------------------------------------------------- stiffness

CHORD, SPAN, E_LE, E_TE = 0.3810, 0.5945, 0.15, 0.20  # paper Table 1
K_TE, K_LE = 1.5, 3.0  # [N m/rad] chosen "true" stiffnesses


def _servo_data(rng: np.random.Generator, noise_deg: float) -> pd.DataFrame:
    """Commanded r = -2 over dynamic pressure; actual deflections from the compliant actuator model."""
    d = thin_airfoil_derivatives(E_LE, E_TE)
    rows = []
    for q in np.linspace(10, 120, 12):
        for beta_cmd in (4.0, 8.0):
            alpha = math.radians(0.02 * q)
            bc, gc = math.radians(beta_cmd), math.radians(-2 * beta_cmd)
            # beta = bc + q s c_te^2 Ch_te . (alpha, beta, gamma) / k, same for gamma: 2x2 solve
            kt = q * SPAN * (E_TE * CHORD) ** 2 / K_TE
            kl = q * SPAN * (E_LE * CHORD) ** 2 / K_LE
            m = np.array([[1 - kt * d.ch_te_beta, -kt * d.ch_te_gamma],
                          [-kl * d.ch_le_beta, 1 - kl * d.ch_le_gamma]])
            rhs = np.array([bc + kt * d.ch_te_alpha * alpha, gc + kl * d.ch_le_alpha * alpha])
            beta, gamma = np.linalg.solve(m, rhs)
            rows.append({"dynamic_pressure_Pa": q, "alpha_deg": math.degrees(alpha),
                         "beta_cmd_deg": beta_cmd, "gamma_cmd_deg": -2 * beta_cmd,
                         "beta_deg": math.degrees(beta) + rng.normal(0, noise_deg),
                         "gamma_deg": math.degrees(gamma) + rng.normal(0, noise_deg)})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("seed", range(5))
def test_stiffness_recovered_within_three_sigma(seed):
    """Fitted k_te, k_le within 3 SE of the values the data were made from (Fig. 8 procedure)."""
    df = _servo_data(np.random.default_rng(seed), noise_deg=0.1)
    cal = calibrate_stiffness(df, thin_airfoil_derivatives(E_LE, E_TE), CHORD, SPAN, E_LE, E_TE)
    for fit, true in ((cal.te, K_TE), (cal.le, K_LE)):
        assert abs(fit.stiffness - true) <= 3 * fit.std_error, fit
        assert 0.5 < fit.r_squared <= 1.0


def test_stiffness_from_measured_hinge_moments(tmp_path):
    """With hinge-moment columns no derivative set is needed; noise-free data give k exactly."""
    d = thin_airfoil_derivatives(E_LE, E_TE)
    df = _servo_data(np.random.default_rng(0), noise_deg=0.0)
    rad = {a: np.radians(df[a + "_deg"]) for a in ("alpha", "beta", "gamma")}
    for s, f in (("te", E_TE), ("le", E_LE)):
        ch = sum(getattr(d, f"ch_{s}_{a}") * rad[a] for a in rad)
        df[f"{s}_hinge_moment_Nm"] = df["dynamic_pressure_Pa"] * SPAN * (f * CHORD) ** 2 * ch
    path = tmp_path / "servo.csv"
    df.to_csv(path, index=False)
    cal = calibrate(path)
    assert cal.te.stiffness == pytest.approx(K_TE, rel=1e-9)
    assert cal.le.stiffness == pytest.approx(K_LE, rel=1e-9)


def test_stiffness_without_hinge_information_is_error():
    df = _servo_data(np.random.default_rng(0), noise_deg=0.1)
    with pytest.raises(ValueError, match="te_hinge_moment_Nm"):
        calibrate_stiffness(df)


# ---------------------------------------------------------------- stiffness from deflections + problem

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "compliance-soft-servos.toml"


def _fig8_csv(path: Path, seed: int, noise_deg: float = 0.05) -> tuple[float, float]:
    """Deflections-only servo data (no hinge-moment columns) from the model layer's compliant static
    response of PROBLEM (its own stiffnesses are the truth); returns (k_te, k_le)."""
    problem = go.load_problem(PROBLEM)
    rng = np.random.default_rng(seed)
    lam = np.repeat(np.linspace(0.02, 0.45, 12), 2)
    beta_cmd = np.radians(np.tile([4.0, 8.0], 12))
    gamma_cmd = -2.0 * beta_cmd
    r = go.static_response(problem, lam, beta_cmd, gamma_cmd)
    s = problem.section
    q = lam * s.k_alpha / (s.chord * s.span * s.chord)
    df = pd.DataFrame({
        "dynamic_pressure_Pa": q,
        "alpha_deg": np.degrees(r.alpha),
        "beta_cmd_deg": np.degrees(beta_cmd),
        "beta_deg": np.degrees(r.beta) + rng.normal(0, noise_deg, lam.size),
        "gamma_cmd_deg": np.degrees(gamma_cmd),
        "gamma_deg": np.degrees(r.gamma) + rng.normal(0, noise_deg, lam.size),
    })
    df.to_csv(path, index=False)
    return problem.actuators.te_stiffness, problem.actuators.le_stiffness


@pytest.mark.parametrize("seed", range(4))
def test_stiffness_from_deflections_and_problem_file(tmp_path, seed):
    """Fig. 8-style data (deflections only) + a problem file: k_te, k_le recovered within 3 SE."""
    path = tmp_path / "fig8.csv"
    k_te, k_le = _fig8_csv(path, seed)
    for cal in (calibrate(path, problem=PROBLEM), go.calibrate(path, problem=go.load_problem(PROBLEM))):
        assert isinstance(cal, StiffnessCalibration)
        for fit, true in ((cal.te, k_te), (cal.le, k_le)):
            assert abs(fit.stiffness - true) <= 3 * fit.std_error, fit
            assert fit.std_error < 0.2 * true and 0.5 < fit.r_squared <= 1.0


def test_stiffness_inputs_from_problem():
    kw = stiffness_inputs(PROBLEM)
    problem = go.load_problem(PROBLEM)
    assert kw["chord"] == problem.section.chord and kw["span"] == problem.section.span
    assert kw["te_chord_fraction"] == problem.section.te_chord_fraction
    assert kw["derivatives"].ch_le_gamma == problem.derivatives.ch_le_gamma  # type: ignore[attr-defined]


# ---------------------------------------------------------------- messages


def test_repeated_angle_message_counts_distinct_angles():
    df = pd.DataFrame({"alpha_deg": [2.0, 2.0, 2.0, 0, 0, 0, 0, 0, 0],
                       "beta_deg": [0, 0, 0, -2.0, 0.0, 2.0, 0, 0, 0],
                       "gamma_deg": [0, 0, 0, 0, 0, 0, -2.0, 0.0, 2.0],
                       "cl": np.arange(9.0), "cm": np.arange(9.0),
                       "sweep": ["alpha"] * 3 + ["beta"] * 3 + ["gamma"] * 3})
    with pytest.raises(ValueError, match=r"cl_alpha: need at least 3 points and at least 2 distinct angles, "
                                         r"got 3 point\(s\) at 1 distinct angle\(s\)"):
        calibrate_derivatives(df)


def test_non_numeric_cell_names_file_line_and_column(tmp_path):
    path = tmp_path / "sweeps.csv"
    path.write_text("alpha_deg,beta_deg,gamma_deg,cl,cm\n0,0,0,0,0\n2,0,0,abc,0\n")
    with pytest.raises(ValueError) as info:
        calibrate(path)
    msg = str(info.value)
    assert str(path) in msg and "line 3" in msg and "'cl'" in msg and "'abc'" in msg
    df = pd.DataFrame({"alpha_deg": ["0", "x"], "beta_deg": [0, 0], "gamma_deg": [0, 0], "cl": [0, 0], "cm": [0, 0]})
    with pytest.raises(ValueError, match="column 'alpha_deg': not a number: 'x'"):
        calibrate_derivatives(df)

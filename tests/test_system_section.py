"""The linear aeroelastic system and its typical-section builder (issue 10, "One core abstraction").

What these tests guard against:

- the builder's two-surface system (te, le) differing from today's engine, ``system_matrices`` and
  ``response_from_model`` / ``static_response`` (rows scaled by k_alpha and the servo stiffnesses,
  q = lambda k_alpha / (S c)), rigid, compliant and mixed servos, random parameters: 1e-12 (the two
  are the same equations; only rounding differs);
- its divergence pressure differing from ``divergence_eigen_lambda`` / ``lambda_divergence_effective``
  and from the paper's Eq. (9) for rigid servos;
- the n-surface builder getting an equation wrong: its solution is checked against the equilibrium
  written out independently here from physics.md (pitch moment balance and each servo spring), and its
  outputs against the definitions (L = q S C_L, H = q s c_s^2 C_h, LE incidence = alpha - delta);
- construction accepting inconsistent shapes, bad or repeated names.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearing_opt.aero.derivatives import Derivatives
from gearing_opt.model.closed_forms import lambda_divergence
from gearing_opt.model.conversions import dynamic_pressure_from_lambda, lambda_from_dynamic_pressure
from gearing_opt.model.equilibrium import SectionModel, divergence_eigen_lambda, system_matrices
from gearing_opt.model.response import lambda_divergence_effective, response_from_model, static_response
from gearing_opt.files.section import Section
from gearing_opt.system import (LinearAeroelasticSystem, OutputLimit, SectionParameters, SingularSystemError, Surface,
                                check_output_limits, limits_from_problem, pressures_from_problem, section_system,
                                system_from_model, system_from_problem, torque_limits)

from .conftest import make_problem

TOL = 1e-12  # the same equations, scaled: only rounding differs


def random_model(rng: np.random.Generator, te_rigid: bool, le_rigid: bool) -> SectionModel:
    d = Derivatives(cl_alpha=rng.uniform(4.5, 7.0), cl_beta=rng.uniform(2.0, 4.0), cm_beta=rng.uniform(-0.8, -0.3),
                    cl_gamma=rng.uniform(-0.3, 0.1), cm_gamma=rng.uniform(-0.2, 0.0), cm_alpha=rng.uniform(-0.1, 0.1),
                    **{k: rng.uniform(-1.0, 1.0) for k in ("ch_te_alpha", "ch_te_beta", "ch_te_gamma", "ch_le_alpha",
                                                           "ch_le_beta", "ch_le_gamma")})
    return SectionModel(d=d, e_over_c=rng.uniform(-0.1, 0.1), chord=rng.uniform(0.2, 0.5), span=rng.uniform(0.3, 1.0),
                        k_alpha=rng.uniform(3.0, 15.0), k_h=rng.uniform(1e3, 5e3),
                        le_chord_fraction=rng.uniform(0.1, 0.3), te_chord_fraction=rng.uniform(0.1, 0.3),
                        te_stiffness=math.inf if te_rigid else rng.uniform(0.5, 5.0),
                        le_stiffness=math.inf if le_rigid else rng.uniform(0.5, 5.0))


def section_of(m: SectionModel) -> Section:
    return Section(chord=m.chord, span=m.span, k_alpha=m.k_alpha, k_h=m.k_h, e_over_c=m.e_over_c)


def safe_lambdas(m: SectionModel, rng: np.random.Generator, n: int = 12) -> np.ndarray:
    lam_div = divergence_eigen_lambda(m)
    hi = min(1.5, 0.8 * lam_div)
    return np.sort(rng.uniform(0.0, hi, n))


SERVOS = [(True, True), (False, False), (True, False), (False, True)]


@pytest.mark.parametrize("te_rigid,le_rigid", SERVOS)
def test_builder_reproduces_system_matrices(te_rigid: bool, le_rigid: bool) -> None:
    """Today's (3x3, 3x2) A(lambda), B(lambda) from the system: a state row r is row r of (K - q A) and
    B(q) divided by its stiffness; a rigid surface's column of A(lambda) is minus its column of B(q)."""
    rng = np.random.default_rng(10 + 2 * te_rigid + le_rigid)
    today_index = {"alpha": 0, "te": 1, "le": 2}
    for _ in range(20):
        m = random_model(rng, te_rigid, le_rigid)
        sys = system_from_model(m)
        lam = safe_lambdas(m, rng)
        q = dynamic_pressure_from_lambda(section_of(m), lam)
        a_old, b_old = system_matrices(m, lam)
        kq, bq, _, _ = sys.matrices(q)
        stiff = {"alpha": m.k_alpha, "te": m.te_stiffness, "le": m.le_stiffness}
        a_new, b_new = np.zeros_like(a_old), np.zeros_like(b_old)
        for r, state in enumerate(sys.states):
            row = today_index[state]
            for c, col_state in enumerate(sys.states):
                a_new[:, row, today_index[col_state]] = kq[:, r, c] / stiff[state]
            for j, surf in enumerate(sys.inputs):
                if surf in sys.states:  # compliant: the command enters through the spring
                    b_new[:, row, j] = bq[:, r, j] / stiff[state]
                else:  # rigid: delta = command, its load moves to the left-hand side
                    a_new[:, row, today_index[surf]] = -bq[:, r, j] / stiff[state]
        for j, surf in enumerate(sys.inputs):
            if surf not in sys.states:
                a_new[:, today_index[surf], today_index[surf]] = 1.0
                b_new[:, today_index[surf], j] = 1.0
        assert sys.states == ("alpha",) + tuple(s for s, rigid in (("te", te_rigid), ("le", le_rigid)) if not rigid)
        np.testing.assert_allclose(a_new, a_old, rtol=0, atol=TOL)
        np.testing.assert_allclose(b_new, b_old, rtol=0, atol=TOL)


OUTPUT_FIELDS = [("alpha", "alpha"), ("te", "beta"), ("le", "gamma"), ("cl", "cl"), ("lift", "lift"),
                 ("plunge", "plunge"), ("te_hinge_moment", "te_hinge_moment"), ("le_hinge_moment", "le_hinge_moment"),
                 ("le_incidence", "le_incidence"), ("te_cmd", "beta_cmd"), ("le_cmd", "gamma_cmd")]


@pytest.mark.parametrize("te_rigid,le_rigid", SERVOS)
def test_builder_reproduces_response_from_model(te_rigid: bool, le_rigid: bool) -> None:
    """Every output of today's StaticResponse at random commands, relative to its largest value: 1e-12."""
    rng = np.random.default_rng(20 + 2 * te_rigid + le_rigid)
    for _ in range(20):
        m = random_model(rng, te_rigid, le_rigid)
        sys = system_from_model(m)
        lam = safe_lambdas(m, rng)
        u = rng.uniform(-0.3, 0.3, size=(lam.size, 2))
        old = response_from_model(m, lam, u[:, 0], u[:, 1])
        y = sys.response(dynamic_pressure_from_lambda(section_of(m), lam), u)
        for out, field in OUTPUT_FIELDS:
            ref = np.asarray(getattr(old, field))
            np.testing.assert_allclose(y[:, sys.find_output(out)], ref, rtol=0,
                                       atol=TOL * max(float(np.max(np.abs(ref))), 1e-300), err_msg=out)


def test_builder_reproduces_static_response_of_a_problem() -> None:
    """The public static_response(problem, ...) of a compliant problem, through system_from_problem."""
    p = make_problem(actuators={"te_stiffness": 1.5, "le_stiffness": 3.0}, schedule={"lambda": [0.05, 1.2],
                                                                                     "points": 9})
    sys = system_from_problem(p)
    lam = p.lambdas()
    rng = np.random.default_rng(3)
    u = rng.uniform(-0.2, 0.2, size=(lam.size, 2))
    old = static_response(p, lam, u[:, 0], u[:, 1])
    y = sys.response(pressures_from_problem(p), u)
    for out, field in OUTPUT_FIELDS:
        ref = np.asarray(getattr(old, field))
        np.testing.assert_allclose(y[:, sys.find_output(out)], ref, rtol=0, atol=TOL * float(np.max(np.abs(ref))))


@pytest.mark.parametrize("te_rigid,le_rigid", SERVOS)
def test_divergence_equals_todays_eigen_lambda(te_rigid: bool, le_rigid: bool) -> None:
    """The pencil (K, A) gives divergence_eigen_lambda (1 / largest positive eigenvalue of M), 1e-12;
    for rigid servos also the paper's Eq. (9), lambda_DIV = (c/e) / C_l_alpha (cm_alpha = 0 there)."""
    rng = np.random.default_rng(30 + 2 * te_rigid + le_rigid)
    for _ in range(30):
        m = random_model(rng, te_rigid, le_rigid)
        q_div = system_from_model(m).divergence_pressure()
        lam_old = divergence_eigen_lambda(m)
        if math.isinf(lam_old):
            assert math.isinf(q_div)
            continue
        lam_new = float(lambda_from_dynamic_pressure(section_of(m), q_div))
        assert lam_new == pytest.approx(lam_old, rel=TOL)
        if te_rigid and le_rigid:
            assert lam_new == pytest.approx(1.0 / (m.e_over_c * m.d.cl_alpha + m.d.cm_alpha), rel=TOL)


def test_divergence_of_problems() -> None:
    """lambda_divergence_effective(problem) (compliant, overbalanced LE) and Eq. (9) (rigid, e > 0)."""
    p = make_problem(actuators={"te_stiffness": 0.5, "le_stiffness": 1.2})
    q = system_from_problem(p).divergence_pressure()
    assert float(lambda_from_dynamic_pressure(p.section, q)) == pytest.approx(lambda_divergence_effective(p), rel=TOL)
    pr = make_problem(section={"e_over_c": 0.06365})
    q = system_from_problem(pr).divergence_pressure()
    assert float(lambda_from_dynamic_pressure(pr.section, q)) == pytest.approx(
        lambda_divergence(pr.derivatives, 0.06365), rel=TOL)
    assert math.isinf(system_from_problem(make_problem(section={"e_over_c": -0.08595})).divergence_pressure())


def test_divergence_pressures_are_where_the_system_is_singular() -> None:
    """Every reported q makes K - q A singular (smallest singular value ~0), and the system solve refuses it;
    the determinant changes sign across each simple one (an independent, brute-force check)."""
    rng = np.random.default_rng(5)
    count = 0
    for _ in range(30):
        sys = system_from_model(random_model(rng, False, False))
        for qd in sys.divergence_pressures():
            kq = sys.K - qd * sys.A
            s = np.linalg.svd(kq / np.abs(kq).max(axis=1, keepdims=True), compute_uv=False)
            assert s[-1] <= 1e-10 * s[0]
            d1, d2 = (np.linalg.det(sys.K - x * sys.A) for x in (qd * (1 - 1e-6), qd * (1 + 1e-6)))
            assert d1 * d2 < 0
            count += 1
        if sys.divergence_pressures().size:
            with pytest.raises(SingularSystemError):
                sys.solve(sys.divergence_pressure(), np.zeros(2))
    assert count > 5


# -- n surfaces, against the equations written out here -----------------------------------------------------

def random_surfaces(rng: np.random.Generator, n: int) -> list[Surface]:
    names = [f"s{k}" for k in range(n)]
    out = []
    for k, name in enumerate(names):
        leading = k % 2 == 1
        out.append(Surface(name=name, edge="leading" if leading else "trailing",
                           chord_fraction=rng.uniform(0.1, 0.3),
                           cl=rng.uniform(-0.3, 0.0) if leading else rng.uniform(1.0, 4.0),
                           cm=rng.uniform(-0.2, 0.0) if leading else rng.uniform(-0.8, -0.2),
                           ch_alpha=rng.uniform(-1, 1), ch_self=rng.uniform(-1, 1),
                           ch_cross={o: rng.uniform(-0.5, 0.5) for o in names if o != name},
                           stiffness=math.inf if rng.uniform() < 0.4 else rng.uniform(0.5, 5.0)))
    return out


def random_section(rng: np.random.Generator) -> SectionParameters:
    return SectionParameters(chord=rng.uniform(0.2, 0.5), span=rng.uniform(0.3, 1.0), k_alpha=rng.uniform(3, 15),
                             e_over_c=rng.uniform(-0.1, 0.1), cl_alpha=rng.uniform(4.5, 7.0),
                             cm_alpha=rng.uniform(-0.1, 0.1), k_h=rng.uniform(1e3, 5e3))


def by_hand(sec: SectionParameters, surfs: list[Surface], q: float, alpha: float, delta: dict[str, float],
            cmd: dict[str, float]) -> tuple[list[float], dict[str, float]]:
    """physics.md written out: the residuals [N m] and the outputs at (alpha, actual deflections, commands)."""
    cl = sec.cl_alpha * alpha + sum(s.cl * delta[s.name] for s in surfs)
    cm = sec.cm_alpha * alpha + sum(s.cm * delta[s.name] for s in surfs)
    area = sec.chord * sec.span
    res = [sec.k_alpha * alpha - q * area * sec.chord * (sec.e_over_c * cl + cm)]
    out = {"lift": q * area * cl, "cl": cl, "alpha": alpha, "plunge": q * area * cl / sec.k_h}
    for s in surfs:
        ch = s.ch_alpha * alpha + s.ch_self * delta[s.name] + sum(v * delta[o] for o, v in s.ch_cross.items())
        h = q * sec.span * (s.chord_fraction * sec.chord) ** 2 * ch
        if s.compliant:
            res.append(s.stiffness * (delta[s.name] - cmd[s.name]) - h)  # delta = cmd + H / k
        out[s.name], out[f"{s.name}_cmd"], out[f"{s.name}_hinge_moment"] = delta[s.name], cmd[s.name], h
        if s.edge == "leading":
            out[f"{s.name}_incidence"] = alpha - delta[s.name]
    return res, out


@pytest.mark.parametrize("n_surfaces", [1, 3, 4, 6])
def test_n_surface_builder_solves_the_written_out_equilibrium(n_surfaces: int) -> None:
    """system.solve satisfies the equations of physics.md (written out independently above) and every output
    matches its definition, 1e-12 relative; rigid surfaces are no states and sit at their commands."""
    rng = np.random.default_rng(40 + n_surfaces)
    for _ in range(10):
        sec, surfs = random_section(rng), random_surfaces(rng, n_surfaces)
        sys = section_system(sec, surfs)
        assert sys.inputs == tuple(s.name for s in surfs)
        assert sys.states == ("alpha",) + tuple(s.name for s in surfs if s.compliant)
        qd = sys.divergence_pressure()
        q = rng.uniform(0, min(3000.0, 0.8 * qd), 5)
        u = rng.uniform(-0.3, 0.3, size=(5, n_surfaces))
        x = sys.solve(q, u)
        y = sys.evaluate(q, x, u)
        for i in range(5):
            cmd = dict(zip(sys.inputs, u[i]))
            delta = {s.name: (x[i, sys.find_state(s.name)] if s.compliant else cmd[s.name]) for s in surfs}
            res, out = by_hand(sec, surfs, q[i], x[i, 0], delta, cmd)
            load = sec.k_alpha * max(abs(x[i, 0]), 0.1)
            assert max(abs(r) for r in res) <= 1e-12 * load
            assert set(out) == set(sys.outputs)
            for name, v in out.items():
                assert y[i, sys.find_output(name)] == pytest.approx(v, rel=1e-12, abs=1e-12 * max(abs(v), 1e-3)), name


def test_output_maps_are_the_response_per_unit_command() -> None:
    """Linearity: maps @ u equals the response at u, and the maps' columns are the responses at unit commands."""
    rng = np.random.default_rng(6)
    sec, surfs = random_section(rng), random_surfaces(rng, 4)
    sys = section_system(sec, surfs)
    q = np.linspace(0.0, 0.7 * min(sys.divergence_pressure(), 4000.0), 7)
    maps = sys.output_maps(q)
    assert maps.matrix.shape == (7, len(sys.outputs), 4)
    u = rng.normal(size=(7, 4))
    np.testing.assert_allclose(np.einsum("npm,nm->np", maps.matrix, u), sys.response(q, u), rtol=1e-12, atol=1e-12)
    for j in range(4):
        unit = np.zeros(4)
        unit[j] = 1.0
        np.testing.assert_allclose(maps.matrix[:, :, j], sys.response(q, unit), rtol=1e-12, atol=1e-14)
    assert maps["lift"].shape == (7, 4)
    np.testing.assert_array_equal(maps["lift"][0], 0.0)  # lift = q S C_L: none at q = 0
    with pytest.raises(KeyError, match="lift"):
        maps["drag"]


def test_hinge_moments_and_lift_are_proportional_to_q_at_fixed_states() -> None:
    """The exact form the section needs: lift and hinge moments are q times a map of (x, u) (C0 = D0 = 0 on
    those rows); deflections, commands, alpha and incidences do not depend on q (C1 = D1 = 0)."""
    rng = np.random.default_rng(7)
    sys = section_system(random_section(rng), random_surfaces(rng, 3))
    for k, name in enumerate(sys.outputs):
        per_q = name in ("lift", "plunge") or name.endswith("_hinge_moment")
        pair = (sys.C0[k], sys.D0[k]) if per_q else (sys.C1[k], sys.D1[k])
        assert not np.any(pair[0]) and not np.any(pair[1]), name


# -- construction checks -----------------------------------------------------------------------------------------

def test_shapes_and_names_are_checked_at_construction() -> None:
    good = dict(K=np.eye(1), A=np.zeros((1, 1)), B0=np.zeros((1, 2)), B1=np.zeros((1, 2)), C0=np.zeros((3, 1)),
                C1=np.zeros((3, 1)), D0=np.zeros((3, 2)), D1=np.zeros((3, 2)), states=("alpha",), inputs=("a", "b"),
                outputs=("y1", "y2", "y3"), output_units=("rad", "rad", "N"))
    sys = LinearAeroelasticSystem(**good)  # type: ignore[arg-type]
    assert sys.shape == (1, 2, 3)
    assert not sys.K.flags.writeable
    with pytest.raises(ValueError, match=r"B1 must have shape \(1, 2\)"):
        LinearAeroelasticSystem(**{**good, "B1": np.zeros((2, 2))})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="output names must be unique, repeated: y1"):
        LinearAeroelasticSystem(**{**good, "outputs": ("y1", "y1", "y3")})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="input name 'B'"):
        LinearAeroelasticSystem(**{**good, "inputs": ("a", "B")})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="output_units"):
        LinearAeroelasticSystem(**{**good, "output_units": ("rad",)})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="finite"):
        LinearAeroelasticSystem(**{**good, "K": np.array([[np.nan]])})  # type: ignore[arg-type]
    with pytest.raises(KeyError, match="the outputs are: y1, y2, y3"):
        sys.find_output("lift")
    with pytest.raises(ValueError, match=r"commands must have shape \(2,\) or \(3, 2\)"):
        sys.solve(np.ones(3), np.zeros(3))
    with pytest.raises(ValueError, match="q must be finite and >= 0"):
        sys.solve(-1.0, np.zeros(2))


def test_surface_checks() -> None:
    with pytest.raises(ValueError, match="needs finite ch_alpha"):
        Surface(name="te", edge="trailing", chord_fraction=0.2, cl=3.0, cm=-0.6, stiffness=1.0)
    with pytest.raises(ValueError, match="edge must be one of trailing, leading"):
        Surface(name="te", edge="middle", chord_fraction=0.2, cl=3.0, cm=-0.6)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="reserved"):
        Surface(name="lift", edge="trailing", chord_fraction=0.2, cl=3.0, cm=-0.6)
    with pytest.raises(ValueError, match="chord_fraction must be in"):
        Surface(name="te", edge="trailing", chord_fraction=1.2, cl=3.0, cm=-0.6)
    sec = SectionParameters(chord=0.3, span=0.5, k_alpha=7.0, e_over_c=0.0, cl_alpha=6.0)
    a = Surface(name="a", edge="trailing", chord_fraction=0.2, cl=3.0, cm=-0.6, ch_alpha=0.1, ch_self=-0.5,
                ch_cross={"zz": 0.1})
    with pytest.raises(ValueError, match="ch_cross names unknown surfaces zz"):
        section_system(sec, [a])
    b = Surface(name="b", edge="leading", chord_fraction=0.15, cl=-0.1, cm=-0.1)
    with pytest.raises(ValueError, match="repeated: b"):
        section_system(sec, [b, b])
    sys = section_system(sec, [b])  # rigid, no hinge data: no hinge-moment output, no state but alpha
    assert sys.states == ("alpha",) and "b_hinge_moment" not in sys.outputs and "b_incidence" in sys.outputs
    assert "plunge" not in sys.outputs  # k_h not given
    t = Surface(name="t", edge="trailing", chord_fraction=0.2, cl=3.0, cm=-0.6, torque_limit=0.654)
    assert torque_limits([b, t]) == (OutputLimit("t_hinge_moment", 0.654),)
    assert len({a, b, t}) == 3  # surfaces are hashable values


def test_limits_from_problem_name_outputs() -> None:
    p = make_problem(limits={"te_deflection_deg": 10.0, "le_incidence_deg": 12.0, "cl_max": 1.0})
    lims = limits_from_problem(p)
    sys = system_from_problem(p)
    assert check_output_limits(sys, lims) == lims
    assert {lim.output: lim.bound for lim in lims} == pytest.approx(
        {"te": math.radians(10.0), "le": math.radians(20.0), "le_incidence": math.radians(12.0), "cl": 1.0,
         "te_hinge_moment": 0.654, "le_hinge_moment": 0.654})
    with pytest.raises(KeyError, match="no output named 'flap'"):
        check_output_limits(sys, [OutputLimit("flap", 0.1)])
    with pytest.raises(ValueError, match="bound must be finite and > 0"):
        OutputLimit("te", 0.0)

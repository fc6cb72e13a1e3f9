"""The unbounded-lift check (recession cone of the per-point LP) against scipy HiGHS on random limit sets.

The check is :func:`gearing_opt.system.bounded.unbounded_lambdas`: the n-dimensional recession test
(:mod:`gearing_opt.system.recession`) on the problem's system. It replaced ``optimise/bounded.py`` (a 2-D
rank test on the te/le maps) after deciding as it did at every point of 400 random problems (4600 points:
202 with no limit row, 793 with rank-1 rows, 215 of them bounded, 3605 with rank 2; docs/system.md).

Guards against: rejecting a problem whose lift is bounded (e.g. only by the servo torques or the
separation limits), or accepting one whose LP is unbounded.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
from scipy.optimize import linprog

from gearing_opt import static_response
from gearing_opt.system.bounded import unbounded_lambdas
from gearing_opt.system.recession import recession
from gearing_opt.files.section import Limits, ProblemError, problem_from_dict

from .conftest import BASE

KEYS = ("te_deflection_deg", "le_deflection_deg", "te_command_deg", "le_command_deg", "alpha_deg",
        "le_incidence_deg", "cl_max")


def _highs_unbounded(p, lam: float) -> bool:
    """Independent: the LP max lift s.t. every limit, rows from static_response at unit commands."""
    e = [static_response(p, lam, 1.0, 0.0), static_response(p, lam, 0.0, 1.0)]
    col = lambda name: np.array([float(getattr(r, name)) for r in e])  # noqa: E731
    lim, act = p.limits, p.actuators
    rows, bounds = [], []
    pairs = [("beta", lim.te_deflection), ("gamma", lim.le_deflection), ("alpha", lim.alpha), ("cl", lim.cl_max)]
    for name, b in pairs:
        if b is not None:
            rows.append(col(name)); bounds.append(b)
    if lim.le_incidence is not None:
        rows.append(col("alpha") - col("gamma")); bounds.append(lim.le_incidence)
    if lim.te_command is not None:
        rows.append(np.array([1.0, 0.0])); bounds.append(lim.te_command)
    if lim.le_command is not None:
        rows.append(np.array([0.0, 1.0])); bounds.append(lim.le_command)
    if lim.torque:
        rows.append(col("te_hinge_moment")); bounds.append(act.te_torque_limit)
        rows.append(col("le_hinge_moment")); bounds.append(act.le_torque_limit)
    a = np.array(rows + [-r for r in rows]).reshape(-1, 2)
    b = np.array(bounds + bounds)
    res = linprog(-col("lift"), A_ub=a if len(rows) else None, b_ub=b if len(rows) else None,
                  bounds=[(None, None)] * 2, method="highs")
    return res.status == 3


def _with_limits(limits: dict, compliant: dict | None) -> tuple[dict, object]:
    """The problem dictionary with these limits, and the Problem (built with bounded limits first, then
    given the random ones, so that an unbounded set can still be evaluated)."""
    data = copy.deepcopy(BASE)
    data["schedule"] = {"lambda": [0.1, 1.2], "points": 4}
    if compliant:
        data["actuators"] = compliant
    data["limits"] = {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0}
    probe = problem_from_dict(data, file="<random>")
    deg = {k: (np.radians(v) if k.endswith("_deg") else v) for k, v in limits.items()}
    lim = Limits(te_deflection=deg.get("te_deflection_deg"), le_deflection=deg.get("le_deflection_deg"),
                 te_command=deg.get("te_command_deg"), le_command=deg.get("le_command_deg"),
                 alpha=deg.get("alpha_deg"), le_incidence=deg.get("le_incidence_deg"), cl_max=deg.get("cl_max"),
                 torque=limits["torque"])
    data["limits"] = limits
    return data, dataclasses.replace(probe, limits=lim)


@pytest.mark.parametrize("seed", range(24))
def test_recession_cone_agrees_with_highs(seed):
    """At every lambda the rank test says unbounded exactly where HiGHS says unbounded; loading the
    problem fails exactly when some lambda is unbounded."""
    rng = np.random.default_rng(seed)
    limits = {k: float(rng.uniform(3, 20)) if k != "cl_max" else float(rng.uniform(0.3, 1.2))
              for k in KEYS if rng.random() < 0.2}
    limits["torque"] = bool(rng.random() < 0.2)
    compliant = ({"te_stiffness": float(rng.uniform(0.5, 3)), "le_stiffness": float(rng.uniform(1, 5))}
                 if rng.random() < 0.5 else None)
    data, p = _with_limits(limits, compliant)
    lam = np.linspace(0.1, 1.2, 4)
    mine = set(unbounded_lambdas(p, lam))
    for x in lam:
        assert (x in mine) == _highs_unbounded(p, x), (x, limits)
    if mine:
        with pytest.raises(ProblemError, match="unbounded"):
            problem_from_dict(data, file="<random>")
    else:
        problem_from_dict(data, file="<random>")


def _per_point_reference(coefs: np.ndarray, lift: np.ndarray) -> np.ndarray:
    """The former per-point loop (one SVD each), kept as the reference of the batched test."""
    out = []
    for rows, li in zip(coefs, lift):
        rows = [r / np.linalg.norm(r) for r in rows if np.linalg.norm(r) > 0]
        if not rows:
            out.append(bool(np.linalg.norm(li) > 0))
            continue
        _, s, vt = np.linalg.svd(np.array(rows))
        if s.shape[0] >= 2 and s[1] > 1e-9 * s[0]:
            out.append(False)
            continue
        v = vt[-1]
        out.append(bool(abs(li @ v) > 1e-9 * max(np.linalg.norm(li), 1e-300)))
    return np.array(out)


@pytest.mark.parametrize("k", [0, 1, 2, 5])
def test_batched_rank_test_equals_per_point_loop(k: int) -> None:
    """issue 13.12/13.14: the boundedness check is one batched SVD; it decides as the per-point loop did,
    on random rows with rank 0, 1 (parallel rows, zero rows) and 2, and lifts along or across the null line."""
    rng = np.random.default_rng(k)
    n = 400
    coefs = rng.normal(size=(n, k, 2))
    if k:
        line = rng.normal(size=(n, 1, 2))
        parallel = rng.random(n) < 0.5  # rank 1: every row a multiple of one
        coefs[parallel] = line[parallel] * rng.normal(size=(int(parallel.sum()), k, 1))
        coefs[rng.random(n) < 0.1] = 0.0  # no limit at all at some points
    lift = rng.normal(size=(n, 2))
    along = rng.random(n) < 0.3  # lift orthogonal to the free direction: bounded although rank 1
    if k:
        lift[along] = coefs[along, 0, :] * 2.0
    got = recession(coefs, lift).unbounded
    assert got.dtype == bool and got.shape == (n,)
    np.testing.assert_array_equal(got, _per_point_reference(coefs, lift))
    if k:
        assert 0 < got.sum() < n  # both answers occur


def test_the_problem_layer_imports_nothing_from_optimise() -> None:
    """The load-time check runs on the system (model level): files/section.py names no optimise module, and loading a
    te/le problem (the boundedness check included) imports none."""
    import ast
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    tree = ast.parse((root / "gearing_opt" / "files" / "section.py").read_text(encoding="utf-8"))
    modules = [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    modules += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    assert not [m for m in modules if "optimise" in m], modules
    code = ("import sys, gearing_opt as go; go.load_problem(%r); "
            "print([m for m in sys.modules if m.startswith('gearing_opt.optimise')])"
            % str(root / "problems" / "paper-ec-m0.08595.toml"))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": str(root)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"

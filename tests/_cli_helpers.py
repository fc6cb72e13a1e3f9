"""Helpers shared by the command-line, batch and report tests (not collected by pytest).

``fake_result`` builds a :class:`FakeResult` with the contract's columns straight from the static
model (fixed gearings, no optimiser), so output and report code can be tested on its own.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent

GOOD_TOML = """\
name = "{name}"
description = "test problem {name}"

[section]
chord = 0.3810
span = 0.5945
k_alpha = 7.445
k_h = 2844.0
e_over_c = {e_over_c}

[aero]
source = "paper-numerical"

[actuators]
te_stiffness = "inf"
le_stiffness = "inf"
te_torque_limit = 0.654
le_torque_limit = 0.654

[limits]
te_deflection_deg = 10.0
le_deflection_deg = 20.0
alpha_deg = 8.0

[schedule]
lambda = [0.1, {lam_hi}]
points = {points}
objective = "max-lift"
"""


def good_toml(name: str, e_over_c: float = -0.08595, lam_hi: float = 1.4, points: int = 9) -> str:
    return GOOD_TOML.format(name=name, e_over_c=e_over_c, lam_hi=lam_hi, points=points)


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))
    return path


def run_cli(*args: str, cwd: Path | None = None, timeout: float | None = None, env: dict[str, str] | None = None,
            fresh: bool = False) -> subprocess.CompletedProcess[str]:
    """``gearing-opt <args>`` as a user would run it; returns its exit status, stdout and stderr.

    By default in this process (``gearing_opt.shell.cli.main`` with the working folder, environment, streams and
    warning filters of a new interpreter, all restored afterwards): a new interpreter costs about a second
    of imports per call, most of the suite's command-line time. ``fresh=True`` (or the environment variable
    ``GEARING_OPT_TEST_SUBPROCESS=1`` for every call) runs ``python -m gearing_opt`` in a new process, for
    what only a new process shows: import cost, signals, closed streams, exit at interpreter shutdown. A new
    process is also used where this one cannot stand in: a ``timeout`` (a call in this process cannot be
    stopped), worker processes (``--jobs`` other than 1: a fork of the test process, which may hold threads) and
    ``--scheduler`` (Dask).
    """
    jobs = args[args.index("--jobs") + 1] if "--jobs" in args[:-1] else "1"
    fresh = fresh or timeout is not None or jobs != "1" or "--scheduler" in args
    if fresh or os.environ.get("GEARING_OPT_TEST_SUBPROCESS") == "1":
        e = dict(os.environ)
        e["PYTHONPATH"] = str(ROOT) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
        e.setdefault("MPLBACKEND", "Agg")
        if env:
            e.update(env)
        return subprocess.run([sys.executable, "-m", "gearing_opt", *args], cwd=cwd or ROOT, env=e,
                              capture_output=True, text=True, timeout=300 if timeout is None else timeout)
    return _run_in_process(list(args), cwd or ROOT, env or {})


def _run_in_process(args: list[str], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    import contextlib
    import io
    import warnings

    from gearing_opt.aero import cache
    from gearing_opt.shell.cli import main

    out, err = io.StringIO(), io.StringIO()
    saved_env, saved_cwd, saved_np = dict(os.environ), os.getcwd(), np.geterr()
    try:
        os.environ.setdefault("MPLBACKEND", "Agg")
        os.environ.update(env)
        os.chdir(cwd)
        cache.clear_derivative_cache(memory_only=True)  # a new process starts without it (reads the folder)
        with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), \
                contextlib.redirect_stderr(err):
            warnings.resetwarnings()  # a new interpreter's filters: shown once per place, deprecations hidden
            warnings.simplefilter("default")
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
                warnings.simplefilter("ignore", category)
            try:
                status = main(args)
            except SystemExit as exc:
                status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        for w in caught:  # what the interpreter would have printed to stderr
            err.write(warnings.formatwarning(w.message, w.category, w.filename, w.lineno, w.line))
    finally:
        os.chdir(saved_cwd)
        os.environ.clear()
        os.environ.update(saved_env)
        np.seterr(**saved_np)
    return subprocess.CompletedProcess([sys.executable, "-m", "gearing_opt", *args], status, out.getvalue(),
                                       err.getvalue())


@dataclass(frozen=True)
class FakeResult:
    problem: Any
    schedule: pd.DataFrame
    baselines: pd.DataFrame
    scenarios: pd.DataFrame | None = None
    summary: dict = field(default_factory=dict)


def _frame(problem: Any, lam: np.ndarray, beta: np.ndarray, r: np.ndarray) -> pd.DataFrame:
    import gearing_opt as go
    from gearing_opt.model.conversions import velocity_from_lambda
    from gearing_opt.model.response import static_response  # no command bound: fake gearings reach > 90 deg

    bc, gc = go.commands_for_gearing(problem, lam, beta, r)
    resp = static_response(problem, lam, bc, gc)
    d = problem.derivatives
    rigid_cl = d.cl_beta * resp.beta + d.cl_gamma * resp.gamma
    beta_deg = np.degrees(resp.beta)
    return pd.DataFrame({
        "lambda": lam, "velocity_m_s": velocity_from_lambda(problem.section, lam), "dynamic_pressure_Pa": resp.q,
        "r": resp.gamma / resp.beta, "beta_deg": beta_deg, "gamma_deg": np.degrees(resp.gamma),
        "beta_cmd_deg": np.degrees(resp.beta_cmd), "gamma_cmd_deg": np.degrees(resp.gamma_cmd),
        "alpha_deg": np.degrees(resp.alpha), "cl": resp.cl, "lift_N": resp.lift,
        "L_beta_N_per_deg": np.where(beta_deg != 0, resp.lift / np.where(beta_deg != 0, beta_deg, 1.0), np.nan),
        "L_eff": resp.cl / rigid_cl, "plunge_m": resp.plunge, "te_hinge_moment_Nm": resp.te_hinge_moment,
        "le_hinge_moment_Nm": resp.le_hinge_moment,
    })


def fake_result(problem: Any, robust: bool = False) -> FakeResult:
    """Schedule = rigid gearing at 10 deg TE, baselines r = 0, reversal-free, rigid (model only)."""
    import gearing_opt as go

    lam = problem.lambdas()
    d = problem.derivatives
    beta = np.full(lam.shape, math.radians(10.0))
    named = {"0": 0.0, "reversal-free": go.gearing_reversal_free(d),
             "rigid": go.gearing_rigid(d, problem.section.e_over_c)}
    sched = _frame(problem, lam, beta, np.full(lam.shape, named["rigid"]))
    sched["status"] = ["optimal"] * (len(lam) - 1) + ["excluded-divergence"]
    sched.loc[sched.index[-1], ["lift_N", "L_eff"]] = np.nan
    sched["active_constraints"] = ["te_deflection;alpha" if i % 2 else "te_deflection" for i in range(len(lam))]
    rows = []
    for label, r in named.items():
        f = _frame(problem, lam, beta, np.full(lam.shape, r))
        f.insert(0, "gearing", label)
        f["limiting_constraint"] = "te_deflection"
        rows.append(f[["gearing", "r", "lambda", "beta_deg", "gamma_deg", "lift_N", "L_beta_N_per_deg", "L_eff",
                       "limiting_constraint"]])
    base = pd.concat(rows, ignore_index=True)
    scen = None
    if robust:
        scen = pd.concat([sched.assign(scenario=n) for n in ("paper-numerical", "paper-experimental")],
                         ignore_index=True)
    summary = {"objective": problem.schedule.objective, "solver": "fake", "solver_status": "optimal",
               "solve_time": 0.0123, "derivatives": d.as_dict()}
    return FakeResult(problem, sched, base, scen, summary)

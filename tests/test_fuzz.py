"""Fuzz: hypothesis over TOML mutations of the shipped problem files, through the command line
(issue 14, "must show").

Each example takes one of ``problems/*.toml``, applies a few mutations (a value replaced by an edge
value of another type or size, a key deleted, an unknown key added, control characters or a long
string, a 600-deep array) and runs ``gearing-opt check`` and ``gearing-opt solve --no-figures`` on it
(``gearing_opt.shell.cli.main`` in this process: the same code path as the command, without the interpreter
start-up per example). It asserts what the contract promises for any input:

- no traceback on stderr and no exception out of ``main``;
- exit status 0, 1 or 2 only; stderr lines are printable (no control characters reach the terminal);
- every written result is within its limits: ``schedule.csv``'s deflections, commands, alpha, LE
  incidence, C_L and servo torques are re-checked at every ``optimal`` point against the limits of the
  mutated file as loaded (tolerance 1e-6 relative plus 1e-6 absolute: the solvers' feasibility
  tolerance, well below any rounding of the ``%.10g`` CSV).

Bounded in time: by default ``GEARING_OPT_FUZZ_EXAMPLES`` = 8 examples with a fixed seed (the ``fuzz``
marker; CI runs this); ``GEARING_OPT_FUZZ_EXAMPLES=500`` runs a long random search. Sizes that the
loader does not bound yet (issue 13 item 14: ``points = 100000`` takes all the memory) are kept out of
the mutations: ``points`` and ``panels`` only take small values here.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import gearing_opt as go  # noqa: E402

pytestmark = pytest.mark.fuzz

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted(p for p in (ROOT / "problems").glob("*.toml") if not p.name.startswith("wing-"))  # section files
EXAMPLES = int(os.environ.get("GEARING_OPT_FUZZ_EXAMPLES", "8"))
LONG_RUN = "GEARING_OPT_FUZZ_EXAMPLES" in os.environ
TOL_REL, TOL_ABS = 1e-6, 1e-6

# ---- a small TOML writer (the shipped files use tables of scalars, arrays and strings) ---------


def _value(v: Any) -> str:
    if isinstance(v, RawToml):
        return v.text
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # JSON string escapes are valid TOML basic-string escapes
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


class RawToml:
    """TOML text inserted as is (a value no Python object writes, e.g. 600 nested arrays)."""

    def __init__(self, text: str) -> None:
        self.text = text


def dumps(data: dict[str, Any]) -> str:
    lines = [f"{json.dumps(k)} = {_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"\n[{json.dumps(k)}]")
            lines += [f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


# ---- mutations ---------------------------------------------------------------------------------

EDGE_NUMBERS = [0, -1, 1, 2, 0.0, -0.0, 1e-300, -1e-300, 1e-12, 1e300, -1e300, math.inf, -math.inf, math.nan,
                0.5, 0.49999, 1e6, 2 ** 63 - 1, -(2 ** 63)]
SMALL_SIZES = [-1, 0, 1, 2, 3, 7, 40, 2.5]  # points, panels, multistart: never a size the loader does not bound yet
STRINGS = ["", "inf", "max-lift", "min-effort", "robust-max-lift", "max-control-power", "nonlinear", "convex",
           "panel", "thin-airfoil", "box", "rigid", "reversal-free", "\u001b[2J\u0007", "x" * 5000, "..", "a/b",
           "naca0012", "naca9999", "é", "nul\u0000byte"]
SIZE_KEYS = {"points", "panels", "multistart"}

values = st.one_of(
    st.sampled_from(EDGE_NUMBERS),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.integers(min_value=-10, max_value=10),
    st.sampled_from(STRINGS),
    st.booleans(),
    st.lists(st.sampled_from(EDGE_NUMBERS + ["rigid", "x"]), max_size=4),
    st.just({"nested": {"deeper": 1}}),
    st.just(RawToml("[" * 600 + "]" * 600)),
)


def _is_number_or_numbers(v: Any) -> bool:
    def num(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    return num(v) or (isinstance(v, list) and bool(v) and all(num(x) for x in v))


@st.composite
def mutated(draw: st.DrawFn) -> tuple[str, str]:
    """(name of the shipped file, mutated TOML text)."""
    path = draw(st.sampled_from(SHIPPED))
    data: dict[str, Any] = tomllib.loads(path.read_text())
    for _ in range(draw(st.integers(min_value=1, max_value=3))):
        tables = [k for k, v in data.items() if isinstance(v, dict)]
        kind = draw(st.sampled_from(["scale"] * 6 + ["set"] * 3 + ["delete", "add", "table"]))
        table = draw(st.sampled_from(tables + [""]))
        target = data if table == "" else data[table]
        keys = [k for k, v in target.items() if not isinstance(v, dict)]
        numeric = [k for k in keys if k not in SIZE_KEYS and _is_number_or_numbers(target[k])]
        if kind == "scale" and numeric:
            key = draw(st.sampled_from(numeric))
            factor = draw(st.sampled_from([-1.0, 1.0, 1.0, 1.0])) * draw(st.one_of(
                st.floats(min_value=0.5, max_value=2.0), st.floats(min_value=0.5, max_value=2.0),
                st.floats(min_value=0.01, max_value=100.0), st.sampled_from([1e-300, 1e-12, 1e12, 1e300, 0.0])))
            old = target[key]
            target[key] = [float(x) * factor for x in old] if isinstance(old, list) else float(old) * factor
        elif kind in ("set", "scale") and keys:
            key = draw(st.sampled_from(keys))
            old = target[key]
            if key in SIZE_KEYS:
                target[key] = draw(st.sampled_from(SMALL_SIZES))
            elif isinstance(old, (int, float)) and not isinstance(old, bool) and draw(st.booleans()):
                # a plausible value (scaled, maybe sign-flipped): more mutants reach the solver
                target[key] = float(old) * draw(st.sampled_from([-1.0, 1.0])) * draw(
                    st.floats(min_value=0.01, max_value=100.0))
            elif isinstance(old, list) and old and all(isinstance(x, (int, float)) for x in old) \
                    and draw(st.booleans()):
                target[key] = [float(x) * draw(st.floats(min_value=0.1, max_value=10.0)) for x in old]
            else:
                target[key] = copy.deepcopy(draw(values))
        elif kind == "delete" and keys:
            del target[draw(st.sampled_from(keys))]
        elif kind == "add":
            target[draw(st.sampled_from(["unknown_key", "te_deflection_deg", "cl_max", "rate_limit",
                                         "table", "name", "multistart"]))] = copy.deepcopy(draw(values))
        elif kind == "table":
            name = draw(st.sampled_from(tables + ["bogus"]))
            data[name] = copy.deepcopy(draw(st.sampled_from([{}, "not a table", {"x": 1}])))
    return path.name, dumps(data)


# ---- checking a written result -----------------------------------------------------------------

def _within(values: np.ndarray, limit: float, what: str, where: str) -> None:
    excess = np.abs(values) - limit
    bad = excess > TOL_REL * abs(limit) + TOL_ABS
    assert not bad.any(), f"{where}: {what} exceeds its limit {limit:g} by up to {float(excess.max()):.3g}"


def check_limits(problem_file: Path, folder: Path) -> None:
    """Re-check ``folder/schedule.csv`` against the limits of ``problem_file`` at every optimal point."""
    import gearing_opt as go

    p = go.load_problem(problem_file)
    sched = pd.read_csv(folder / "schedule.csv")
    ok = sched[sched["status"] == "optimal"]
    for col in ("beta_deg", "gamma_deg", "alpha_deg", "cl", "lift_N"):
        assert np.isfinite(ok[col].to_numpy(float)).all(), f"{folder}: non-finite {col} at an optimal point"
    lim, act = p.limits, p.actuators
    where = str(folder)
    checks = [(lim.te_deflection, ok["beta_deg"], "|beta|"), (lim.le_deflection, ok["gamma_deg"], "|gamma|"),
              (lim.te_command, ok["beta_cmd_deg"], "|beta_cmd|"), (lim.le_command, ok["gamma_cmd_deg"], "|gamma_cmd|"),
              (lim.alpha, ok["alpha_deg"], "|alpha|"),
              (lim.le_incidence, ok["alpha_deg"] - ok["gamma_deg"], "|alpha - gamma|")]
    for limit_rad, col, what in checks:
        if limit_rad is not None:
            _within(col.to_numpy(float), math.degrees(limit_rad), what + " [deg]", where)
    if lim.cl_max is not None:
        _within(ok["cl"].to_numpy(float), lim.cl_max, "|C_L|", where)
    if lim.torque:
        _within(ok["te_hinge_moment_Nm"].to_numpy(float), act.te_torque_limit, "|TE hinge moment| [N m]", where)
        _within(ok["le_hinge_moment_Nm"].to_numpy(float), act.le_torque_limit, "|LE hinge moment| [N m]", where)


# ---- the property ------------------------------------------------------------------------------

#: Internal errors the fuzz found that are not fixed yet: the random search tolerates exactly these messages
#: (so that it keeps looking for new ones) and nothing else. Empty: the four found before the validation
#: work (tiny alpha limit, tiny TE chord fraction, huge chord, tiny servo stiffness) are now refused at load
#: (``REFUSED_AT_LOAD`` below).
KNOWN_INTERNAL: dict[str, tuple[str, str, dict[str, dict[str, Any]]]] = {}

#: The fuzz's earlier findings, each now refused by ``check`` with one line naming file, table, key, value
#: and the allowed range: id -> (shipped file, {table: {key: value}}, the line's expected tail)
REFUSED_AT_LOAD: dict[str, tuple[str, dict[str, dict[str, Any]], str]] = {
    # was LPSolverError: Clarabel stopped with status ... (issue 14 item 4)
    "tiny-alpha-limit-robust": ("robust-box.toml", {"limits": {"alpha_deg": 8e-300}},
                                "[limits] alpha_deg = 8e-300: must be a number in [0.01, 90] deg"),
    # was ZeroDivisionError in aero/thin_airfoil.py (issue 14 item 2)
    "tiny-te-chord-fraction": ("paper-ec-0.06365.toml", {"section": {"te_chord_fraction": 2e-301}},
                               "[section] te_chord_fraction = 2e-301: must be a number in [0.01, 0.5)"),
    # was OverflowError: (34, 'Numerical result out of range')
    "huge-chord": ("robust-named-scenarios.toml", {"section": {"chord": 3.81e299}},
                   "[section] chord = 3.81e+299: must be a number in [0.01, 100] m"),
    # was ValueError: the static system is singular at lambda = 0.02
    "tiny-servo-stiffness": ("compliance-soft-servos.toml", {"actuators": {"te_stiffness": 1.25e-13}},
                             "[actuators] te_stiffness = 1.25e-13: must be a number in [0.001, 1e+09] N m/rad "
                             "or \"inf\""),
}
_KNOWN = re.compile("|".join(f"(?:{v[0]})" for v in KNOWN_INTERNAL.values())) if KNOWN_INTERNAL else None


def run(*args: str) -> tuple[int, str, str]:
    from gearing_opt.shell.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(args))
    return rc, out.getvalue(), err.getvalue()


#: an exception's class name in a message: a bug or an unhandled case, never a user's error (issue 14 item 4)
INTERNAL = re.compile(r"\b[A-Z][A-Za-z]*(Error|Exception|Warning): |internal error")


def _assert_clean(rc: int, err: str, what: str, tolerate_known: bool = True) -> None:
    assert rc in (0, 1, 2), f"{what}: exit status {rc}\n{err[-3000:]}"
    assert "Traceback" not in err, f"{what}: traceback\n{err[-5000:]}"
    internal = [line for line in err.splitlines()
                if INTERNAL.search(line) and not (tolerate_known and _KNOWN is not None and _KNOWN.search(line))]
    assert not internal, f"{what}: an internal error reached the user: {internal[0][:400]}"
    for line in err.splitlines():
        assert line.isprintable(), f"{what}: unescaped control characters in {line[:200]!r}"
        assert len(line) <= 700, f"{what}: a {len(line)}-character line"


def fuzz_one(shipped: str, text: str, work: Path, tolerate_known: bool = True) -> int:
    """Run one mutant through check and solve; returns solve's exit status."""
    work.mkdir(parents=True, exist_ok=True)
    f = work / shipped
    f.write_text(text, encoding="utf-8")
    for data in ("naca0012-le15-te20-re3e5.csv",):  # nonlinear-table names ../data/<table>
        (work.parent / "data").mkdir(exist_ok=True)
        target = work.parent / "data" / data
        if not target.exists():
            target.write_bytes((ROOT / "data" / data).read_bytes())
    rc, _, err = run("check", str(f))
    _assert_clean(rc, err, f"check {shipped}", tolerate_known)
    out = work / "out"
    rc, _, err = run("solve", str(f), "--out", str(out), "--no-figures", "--quiet")
    _assert_clean(rc, err, f"solve {shipped}", tolerate_known)
    for folder in (d for d in out.iterdir() if d.is_dir() and not d.name.startswith(".")) if out.is_dir() else ():
        check_limits(f, folder)
    if out.is_dir():
        assert not [d.name for d in out.iterdir() if d.name.startswith(".tmp-")], "a temporary folder survived"
    return rc


@settings(max_examples=EXAMPLES, deadline=None, derandomize=not LONG_RUN, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                 HealthCheck.data_too_large])
@given(case=mutated())
def test_mutated_shipped_files(case: tuple[str, str], tmp_path_factory: pytest.TempPathFactory) -> None:
    shipped, text = case
    fuzz_one(shipped, text, tmp_path_factory.mktemp("fuzz") / "problems")


def test_unmutated_shipped_files_pass_the_checks(tmp_path: Path) -> None:
    """The fuzz's own checks accept the shipped files as they are (so a failure above is the mutation's)."""
    for path in SHIPPED[:4]:
        fuzz_one(path.name, path.read_text(), tmp_path / path.stem / "problems")
        assert (tmp_path / path.stem / "problems" / "out").is_dir()


def test_limit_check_catches_a_violation(tmp_path: Path) -> None:
    """The re-check is not vacuous: a schedule with one deflection past its limit is caught."""
    path = SHIPPED[0]
    rc, _, err = run("solve", str(path), "--out", str(tmp_path), "--no-figures", "--quiet")
    assert rc == 0, err
    folder = next(d for d in tmp_path.iterdir() if d.is_dir())
    sched = pd.read_csv(folder / "schedule.csv")
    i = int(np.flatnonzero(sched["status"] == "optimal")[0])
    sched.loc[i, "beta_deg"] = 1e3
    sched.to_csv(folder / "schedule.csv", index=False)
    with pytest.raises(AssertionError, match=r"\|beta\|"):
        check_limits(path, folder)


def _mutant(shipped: str, changes: dict[str, dict[str, Any]], folder: Path) -> Path:
    data = tomllib.loads((ROOT / "problems" / shipped).read_text())
    for table, kv in changes.items():
        data.setdefault(table, {}).update(kv)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / shipped
    path.write_text(dumps(data), encoding="utf-8")
    return path


@pytest.mark.parametrize("known", sorted(REFUSED_AT_LOAD))
def test_earlier_fuzz_findings_are_refused_at_load(known: str, tmp_path: Path) -> None:
    """The fuzz's findings before the validation work: `check` and `solve` refuse each with exactly one line
    (file, table, key, value, allowed range), exit 1, and write nothing."""
    shipped, changes, tail = REFUSED_AT_LOAD[known]
    path = _mutant(shipped, changes, tmp_path / "problems")
    for args in (("check", str(path)), ("solve", str(path), "--out", str(tmp_path / "out"), "--no-figures")):
        rc, _, err = run(*args)
        assert rc == 1, (args[0], err)
        lines = [ln for ln in err.splitlines() if ln.strip() and "problem(s) failed" not in ln]
        assert lines == [f"{path}: {tail}"], (args[0], err)
    out = tmp_path / "out"
    assert not out.exists() or not [d for d in out.iterdir() if not d.name.startswith(".")]


def test_servo_stiffness_at_the_range_end_solves(tmp_path: Path) -> None:
    """What the tiny-stiffness reproducer reached (a compliant divergence below the schedule): at the smallest
    allowed stiffness every point lies past the divergence margin and is excluded-divergence, never a crash."""
    path = _mutant("compliance-soft-servos.toml", {"actuators": {"le_stiffness": 1e-3}}, tmp_path / "problems")
    p = go.load_problem(path)
    assert go.lambda_divergence_effective(p) < 0.02  # below the schedule's first point
    rc, _, err = run("solve", str(path), "--out", str(tmp_path / "out"), "--no-figures", "--quiet")
    _assert_clean(rc, err, "solve", tolerate_known=False)
    assert rc == 0, err
    sched = pd.read_csv(tmp_path / "out" / p.name / "schedule.csv")
    assert set(sched["status"]) == {"excluded-divergence"}


def test_divergence_exactly_at_a_grid_point_is_excluded(tmp_path: Path) -> None:
    """divergence_margin = 0 and the LE servo stiffness chosen (root-finding) so that the compliant divergence
    falls on a grid point, where the static system is singular: that point and every later one are
    excluded-divergence, the points before it are solved (also with the stiffness 1e-9 either side)."""
    from scipy.optimize import brentq

    base = go.replace_problem(go.load_problem(ROOT / "problems" / "compliance-soft-servos.toml"),
                              limits={"divergence_margin": 0.0})
    lam = np.linspace(0.02, 0.45, 16)  # the file's schedule
    target = float(lam[5])
    k = brentq(lambda s: go.lambda_divergence_effective(go.replace_problem(base, actuators={"le_stiffness": s}))
               - target, 0.01, 0.3, xtol=1e-14, rtol=1e-14)
    for kk in (k, k * (1 + 1e-9), k * (1 - 1e-9)):
        p = go.replace_problem(base, actuators={"le_stiffness": kk})
        assert go.lambda_divergence_effective(p) == pytest.approx(target, rel=1e-6)
        status = go.solve(p).schedule["status"].tolist()
        assert status[5:] == ["excluded-divergence"] * 11
        assert "excluded-divergence" not in status[:5]

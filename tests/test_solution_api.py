"""One result class for every kind of problem (issue 18, "one result"): ``go.solve`` returns ``go.Solution`` for a
te/le section, a ``[[surface]]`` file and a ``[wing]`` file, and ``go.replace_problem`` takes all three.

Guards against: three classes with different members (shadow prices only for te/le, ``tables`` missing for te/le,
no ``ax=``), ``.tables`` drifting from the CSVs the folder holds, shadow prices of the system LP that are not the
derivative of the optimum (checked by re-solving with the limit's bound moved by 1 %), ``plot(ax=...)`` drawing
into a new figure instead of the caller's Axes, and ``replace_problem`` raising AttributeError on a ``[[surface]]``
or wing problem or accepting a value its loader refuses.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go

from .conftest import PROBLEMS

FILES = {"section": "paper-ec-m0.08595.toml", "surfaces": "three-surfaces.toml",
         "wing": "wing-uniform-aileron-le.toml"}


@pytest.fixture(scope="module")
def solved() -> dict[str, go.Solution]:
    """One small solve of a shipped file of each kind (fewer points than the file)."""
    points = {"section": 8, "surfaces": 10, "wing": 8}
    return {kind: go.solve(go.replace_problem(go.load(PROBLEMS / f), schedule={"points": points[kind]}))
            for kind, f in FILES.items()}


def test_one_class_for_every_kind(solved: dict[str, go.Solution]) -> None:
    assert {type(s) for s in solved.values()} == {go.Solution}
    assert go.Result is go.SurfacesSolution is go.WingSolution is go.Solution
    assert isinstance(solved["section"], go.Result)
    for kind, sol in solved.items():
        assert sol.kind == kind
        assert sol.scenarios is None  # none of the three is robust
        assert sol.problem.name == FILES[kind].removesuffix(".toml")
    sec = solved["section"]  # the te/le members scripts use
    assert (sec.schedule["lam"] == sec.schedule["lambda"]).all()
    assert "lam" not in sec.solved().schedule.columns and sec.solved() is sec.result


def test_tables_and_summary_are_the_written_folder(solved: dict[str, go.Solution], tmp_path: Path) -> None:
    for kind, sol in solved.items():
        folder = sol.write(tmp_path / kind, figures=False)
        assert sorted(p.name for p in folder.glob("*.csv")) == sorted(sol.tables), kind
        for name, frame in sol.tables.items():
            back = pd.read_csv(folder / name, keep_default_na=False, na_values=[""])
            assert list(frame.columns) == list(back.columns), f"{kind} {name}"
            assert len(frame) == len(back), f"{kind} {name}"
            for col in frame.columns:
                ours = frame[col]
                if pd.api.types.is_numeric_dtype(ours) and not pd.api.types.is_bool_dtype(ours):
                    np.testing.assert_allclose(ours.to_numpy(float), back[col].to_numpy(float), rtol=1e-9,
                                               atol=1e-300, equal_nan=True, err_msg=f"{kind} {name}:{col}")
                else:
                    assert ["" if v is None or v != v else str(v) for v in ours] == \
                        ["" if v != v else str(v) for v in back[col]], f"{kind} {name}:{col}"
        written = json.loads((folder / "summary.json").read_text())
        assert set(written) == set(sol.summary), kind
        assert written["name"] == sol.summary["name"] == sol.problem.name


def test_plot_draws_into_the_given_axes(solved: dict[str, go.Solution]) -> None:
    from matplotlib.figure import Figure

    for kind, sol in solved.items():
        assert set(go.Solution.PLOT_KINDS) == {"section", "surfaces", "wing"}
        for k in go.Solution.PLOT_KINDS[kind]:
            if k == "scenarios":  # robust results only
                continue
            fig = Figure()
            ax = fig.subplots()
            before = len(ax.get_children())
            got = sol.plot(k, ax=ax)
            assert got is ax.figure is fig, f"{kind} {k}"
            assert fig.axes == [ax], f"{kind} {k}: only the main panel reaches the caller's figure"
            assert len(ax.get_children()) > before and (ax.lines or ax.collections or ax.patches), f"{kind} {k}"
            assert ax.get_xlabel(), f"{kind} {k}"
        new = sol.plot(go.Solution.PLOT_KINDS[kind][0])
        assert isinstance(new, Figure) and new.axes and new is not sol.plot(go.Solution.PLOT_KINDS[kind][0])
        with pytest.raises(ValueError) as info:
            sol.plot("nope")
        msg = str(info.value)
        assert "\n" not in msg and msg.startswith("kind must be one of ") and "'nope'" in msg
        assert all(k in msg for k in go.Solution.PLOT_KINDS[kind])
    sec = solved["section"]
    fig = sec.plot("lift", x="velocity_m_s")  # the te/le option still taken
    assert "[m/s]" in fig.axes[0].get_xlabel()
    with pytest.raises(ValueError, match=r"^plot option x='lambda' does not apply to a wing solution"):
        solved["wing"].plot("roll", x="lambda")


def test_shadow_price_columns_are_one_table(solved: dict[str, go.Solution]) -> None:
    columns = {kind: list(sol.shadow_prices.columns) for kind, sol in solved.items()}
    assert columns["section"] == columns["surfaces"] == columns["wing"] == \
        ["lambda", "limit", "price", "unit", "dynamic_pressure_Pa"]
    for kind, sol in solved.items():
        sp = sol.shadow_prices
        assert len(sp) > 0 and sp["price"].notna().all(), kind  # each has binding limits with duals
        # every row is a limit that binds at that point, as schedule.csv says
        sched = sol.tables["schedule.csv"]
        for _, row in sp.iterrows():
            i = int(np.argmin(np.abs(sched["dynamic_pressure_Pa"].to_numpy(float) - row["dynamic_pressure_Pa"])))
            assert row["limit"] in str(sched["active_constraints"].iloc[i]).split(";"), (kind, row["limit"])
    assert solved["wing"].shadow_prices["lambda"].isna().all()  # a wing has no lambda
    assert set(solved["wing"].shadow_prices["unit"]) <= {"N m per deg", "N m per N m"}


def _lifts(problem: go.SurfacesProblem) -> np.ndarray:
    return np.asarray(go.solve(problem).schedule["lift_N"].to_numpy(float))


@pytest.mark.parametrize("limit, change, bound", [
    ("le_incidence", lambda b: {"limits": {"le_incidence_deg": b}}, 12.0),
    ("tab", lambda b: {"surface": {"tab": {"deflection_deg": b}}}, 15.0),
])
def test_surfaces_price_is_the_derivative_of_the_optimum(limit: str, change, bound: float) -> None:  # type: ignore[no-untyped-def]
    """A [[surface]] price against the optimum re-solved with the limit's bound moved by -1 % and +1 % (per
    point: the schedule pointwise, so each point's lift depends on its own rows only). Where the two one-sided
    differences agree the optimum is differentiable in the bound and the dual must equal that derivative."""
    base = go.replace_problem(go.load(PROBLEMS / FILES["surfaces"]),
                              schedule={"points": 12, "deflection_rate_deg": None, "between_points": False})
    sol = go.solve(base)
    sp = sol.shadow_prices
    sp = sp[sp["limit"] == limit]
    assert len(sp) >= 3, f"{limit} binds at a few points"
    h = 0.01 * bound
    mid = sol.schedule["lift_N"].to_numpy(float)
    up, down = (_lifts(go.replace_problem(base, **change(bound + s * h))) for s in (1.0, -1.0))
    lam = sol.schedule["lambda"].to_numpy(float)
    checked = 0
    for _, row in sp.iterrows():
        i = int(np.argmin(np.abs(lam - row["lambda"])))
        right, left = (up[i] - mid[i]) / h, (mid[i] - down[i]) / h
        if math.isclose(right, left, rel_tol=1e-4, abs_tol=1e-9):
            assert row["price"] == pytest.approx(0.5 * (right + left), rel=1e-4, abs=1e-8), (limit, row["lambda"])
            checked += 1
        else:  # a kink (the binding set changes): the lift is concave in the bound, the dual a supergradient
            assert right - 1e-8 <= row["price"] <= left + 1e-8, (limit, row["lambda"], right, left)
    assert checked >= 3
    assert set(sp["unit"]) == {"N per deg"}  # both angle limits, given in degrees


def _loader_message(tmp_path: Path, name: str, old: str, new: str) -> str:
    """The loader's message for the shipped file with one line changed (without the file's name)."""
    text = (PROBLEMS / name).read_text()
    assert old in text
    bad = tmp_path / name
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(go.ProblemError) as info:
        go.load(bad)
    return str(info.value).split(": ", 1)[1]


@pytest.mark.parametrize("kind, good, check, bad, old, new", [
    ("section", {"section": {"chord": 0.4}}, lambda p: p.section.chord == 0.4,
     {"section": {"chord": -1.0}}, "chord = 0.3810", "chord = -1.0"),
    ("surfaces", {"surface": {"te": {"deflection_deg": 12.0}}},
     lambda p: [lim.bound for lim in p.limits if lim.output == "te"] == [math.radians(12.0)],
     {"limits": {"alpha_deg": -1.0}}, "alpha_deg = 8.0", "alpha_deg = -1.0"),
    ("wing", {"wing": {"gj": 500.0}, "schedule": {"points": 5}}, lambda p: p.q.size == 5,
     {"wing": {"gj": -3.0}}, "gj = 400.0", "gj = -3.0"),
])
def test_replace_problem_every_kind(kind: str, good, check, bad, old: str, new: str,  # type: ignore[no-untyped-def]
                                    tmp_path: Path) -> None:
    p = go.load(PROBLEMS / FILES[kind])
    q = go.replace_problem(p, **good)
    assert type(q) is type(p) and check(q) and not check(p)
    assert q.name == p.name and go.replace_problem(p, name="other").name == "other"
    with pytest.raises(go.ProblemError) as info:
        go.replace_problem(p, **bad)
    msg = str(info.value)
    assert "\n" not in msg and msg.split(": ", 1)[1] == _loader_message(tmp_path, FILES[kind], old, new)
    with pytest.raises(go.ProblemError) as info:
        go.replace_problem(p, limtis={"x": 1.0})
    msg = str(info.value)
    assert "\n" not in msg and "unknown table 'limtis'" in msg and "limits" in msg and "schedule" in msg
    with pytest.raises(go.ProblemError) as info:
        go.replace_problem(p, limits={"zzz": 1.0})
    msg = str(info.value)
    assert "\n" not in msg and "[limits] unknown key 'zzz' (valid keys: " in msg and "divergence_margin" in msg


def test_replace_problem_surface_names_and_gearing() -> None:
    s = go.load(PROBLEMS / FILES["surfaces"])
    with pytest.raises(go.ProblemError, match=r"^replace_problem: surface has no entry named 'flap' \(names: te, "
                                              r"le, tab\)$"):
        go.replace_problem(s, surface={"flap": {"deflection_deg": 5.0}})
    changed = go.replace_problem(s, schedule={"velocity_m_s": [2.0, 10.0]})  # the other grid key is dropped
    assert changed.velocity[0] == pytest.approx(2.0) and changed.velocity[-1] == pytest.approx(10.0)


def test_repr_and_html(solved: dict[str, go.Solution]) -> None:
    for kind, sol in solved.items():
        text = repr(sol)
        sched = sol.tables["schedule.csv"]
        counts = sched["status"].astype(str).value_counts()
        assert "\n" not in text and kind in text and sol.problem.name in text
        assert f"{len(sched)} points" in text
        assert all(f"{status} {n}" in text for status, n in counts.items())
        page = sol._repr_html_()
        assert page.startswith("<table>") and sol.problem.name in page and f"<td>{len(sched)}</td>" in page

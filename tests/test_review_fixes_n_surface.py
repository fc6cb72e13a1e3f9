"""Findings of the fresh-eyes review of the n-surface continuity, baselines and robust work (issue 10), each a
regression test: check warnings of [[surface]] files, the q_margin in the valid-range sentence, the baselines'
rate note, the empty [compare] entry, the API's figure names."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from gearing_opt.optimise.surfaces.schedule import solve_surfaces
from gearing_opt.optimise.surfaces.check import surfaces_warnings
from gearing_opt.shell.output import render_surfaces_result
from gearing_opt.files.schema import ProblemError
from gearing_opt.files.surfaces import surfaces_problem_from_dict

from ._cli_helpers import run_cli

ROOT = Path(__file__).resolve().parents[1]


def _three(**schedule: Any) -> dict[str, Any]:
    d = tomllib.loads((ROOT / "problems" / "three-surfaces.toml").read_text())
    d["schedule"].update(schedule)
    return d


def test_check_counts_the_points_past_the_flutter_margin_with_q_margin() -> None:
    """lambda (1 + q_margin) > (1 - 0.15) 1.145 by hand: the warning's count and range."""
    d = _three()
    d["limits"]["q_margin"] = 0.1
    p = surfaces_problem_from_dict(d, file="f.toml")
    lam = np.linspace(0.05, 1.3, 26)
    over = lam * 1.1 > 0.85 * 1.145
    warn = [w for w in surfaces_warnings(p) if "flutter margin" in w]
    assert len(warn) == 1
    assert f"{int(over.sum())} of 26 points" in warn[0] and f"lambda {lam[over].min():.4g}.." in warn[0]
    # the threshold is on lambda itself, so the points counted are exactly those above it
    assert f"lambda > {0.85 * 1.145 / 1.1:.4g} = (1 - 0.15) x lambda_F 1.145" in warn[0]
    assert "/ (1 + q_margin 0.1)" in warn[0]


def test_check_warns_of_an_unlimited_surface_and_of_compliant_servos() -> None:
    d = _three()
    del d["surface"][2]["deflection_deg"]  # the tab
    d["surface"][1]["stiffness_Nm_per_rad"] = 5.0  # the LE servo
    warn = surfaces_warnings(surfaces_problem_from_dict(d, file="f.toml"))
    assert any('"tab" has neither deflection_deg nor command_deg' in w for w in warn)
    assert any("flutter_lambda = 1.145 with compliant servos (le)" in w for w in warn)
    assert not any('"te" has neither' in w for w in warn)
    clean = surfaces_warnings(surfaces_problem_from_dict(_three(), file="f.toml"))
    assert not any("compliant" in w or "neither" in w for w in clean)


def test_valid_range_sentence_names_the_q_margin() -> None:
    """The last valid lambda is set by lambda (1 + q_margin), and the report says so."""
    d = _three()
    d["limits"]["q_margin"] = 0.1
    res = solve_surfaces(surfaces_problem_from_dict(d, file="f.toml"), baselines=False)
    md = render_surfaces_result(res, figures=False)["report.md"].decode()
    first = "\n## ".join(md.split("\n## ")[:2])  # the headline table, the prose and the Validity section
    assert "ends because the flutter margin" in first
    assert "applied at lambda (1 + q_margin) with q_margin = 0.1" in first
    lam_hi = max(lv for lv, s in zip(res.problem.lambdas, res.status) if s == "optimal")
    assert lam_hi * 1.1 <= 0.85 * 1.145 < (lam_hi + 0.05) * 1.1
    assert "across each point's q-margin range" in first


def test_baselines_rate_note_only_with_a_rate() -> None:
    with_rate = render_surfaces_result(solve_surfaces(surfaces_problem_from_dict(_three(), file="f.toml")),
                                       figures=False)["report.md"].decode()
    d = _three()
    del d["schedule"]["deflection_rate_deg"]
    without = render_surfaces_result(solve_surfaces(surfaces_problem_from_dict(d, file="f.toml")),
                                     figures=False)["report.md"].decode()
    assert "The baselines are not rate-limited" in with_rate
    assert "The baselines are not rate-limited" not in without


def test_robust_report_says_the_baselines_hold_the_nominal_limits_only() -> None:
    d = tomllib.loads((ROOT / "problems" / "three-surfaces-robust.toml").read_text())
    d["schedule"]["points"] = 8
    md = render_surfaces_result(solve_surfaces(surfaces_problem_from_dict(d, file="f.toml")),
                                figures=False)["report.md"].decode()
    assert "the baselines fly the nominal scenario under the nominal limits only" in md


def test_an_empty_compare_entry_is_refused() -> None:
    for entry in ({}, {"te": 1.0}):
        d = _three()
        d["compare"] = {"gearing": [{"le": -0.5}, entry]}
        with pytest.raises(ProblemError, match=r"gearing entry 2 = .*names no surface other than the reference") as e:
            surfaces_problem_from_dict(d, file="f.toml")
        assert "\n" not in str(e.value) and str(e.value).startswith("f.toml: [compare]")


def test_api_plot_takes_the_figure_file_stems() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import gearing_opt as go

    d = _three(points=6)
    sol = go.solve(surfaces_problem_from_dict(d, file="f.toml"))
    for stem, kind in (("lift", "surfaces_lift"), ("gearings", "surfaces_gearings")):
        a, b = sol.plot(stem), sol.plot(kind)
        assert a is not b
        la = [ln.get_label() for ax in a.axes for ln in ax.get_lines()]
        lb = [ln.get_label() for ax in b.axes for ln in ax.get_lines()]
        assert la == lb and la
    with pytest.raises(ValueError, match="kind must be one of"):
        sol.plot("roll")
    assert math.isfinite(float(sol.schedule["lift_N"].max()))


def test_report_states_how_far_an_unlimited_surface_is_deflected(tmp_path: Path) -> None:
    """A [[surface]] without deflection_deg or command_deg (three-surfaces' tab without its 15 deg): the report's
    first paragraph names it and its largest |deflection|, which equals schedule.csv's largest |tab_deg|; with its
    limit, no such sentence."""
    text = (ROOT / "problems" / "three-surfaces.toml").read_text()
    head, tab = text.split('name = "tab"', 1)
    assert "deflection_deg = 15.0" in tab
    free = tmp_path / "free.toml"
    free.write_text(head + 'name = "tab"' + tab.replace("deflection_deg = 15.0", "", 1))
    out = tmp_path / "out"
    r = run_cli("solve", str(free), "--out", str(out), "--no-figures")
    assert r.returncode == 0, r.stderr
    (folder,) = [d for d in out.iterdir() if d.is_dir()]
    report = (folder / "report.md").read_text()
    first = report.split("## Validity\n\n")[1].split("\n\n")[0]
    assert "**Unlimited surface:** `tab`" in first
    tab_deg = pd.read_csv(folder / "schedule.csv")["tab_deg"].abs().max()
    m = re.search(r"`tab` has no `deflection_deg` or `command_deg`; the schedule deflects it up to ([0-9.e+-]+) deg",
                  first)
    assert m and float(m.group(1)) == pytest.approx(tab_deg, rel=2e-3)
    assert tab_deg > 15.0  # freed, the tab goes past its old limit
    r = run_cli("solve", str(ROOT / "problems" / "three-surfaces.toml"), "--out", str(tmp_path / "lim"), "--no-figures")
    assert r.returncode == 0
    assert "Unlimited surface" not in next((tmp_path / "lim").glob("*/report.md")).read_text()

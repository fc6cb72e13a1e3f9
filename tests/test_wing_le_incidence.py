"""The wing's leading-edge incidence limit (issue 20, item 4): ``[limits] le_incidence_deg`` bounds the flow angle
at the drooped nose, alpha_n - delta, on every strip a leading-edge surface covers, as the section's
``le_incidence_deg`` bounds alpha - gamma.

Guards against: a limit that is read but not enforced (the shipped uniform wing held its LE surface at -25 deg,
25 deg at the nose, with only the strip incidence limited); rows on the wrong strips; a schedule column that
reports another quantity than what is limited; a wing file that silently leaves the nose unlimited.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gearing_opt.shell.dispatch import load_any, solve_any
from gearing_opt.optimise.wing.schedule import WingResult, wing_warnings
from gearing_opt.report.wing import schedule_table
from gearing_opt.files.schema import ProblemError
from gearing_opt.wing.geometry import le_incidence_strips

from ._cli_helpers import ROOT

UNIFORM = ROOT / "problems" / "wing-uniform-aileron-le.toml"


def _variant(tmp_path: Path, text: str, name: str = "v.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _small(tmp_path: Path, limit: str | None) -> Path:
    """The shipped uniform wing on 12 points, pointwise, with ``le_incidence_deg = limit`` (or none)."""
    text = UNIFORM.read_text().replace("le_incidence_deg = 12.0", "" if limit is None else f"le_incidence_deg = {limit}")
    text = text.replace("points = 30", "points = 12").replace("deflection_rate_deg_per_kPa = 20.0", "")
    return _variant(tmp_path, text.replace('reference = "aileron"', 'reference = "aileron"\nbetween_points = false'))


def _nose_incidence(res: WingResult) -> np.ndarray:
    """max over le_out's strips of |alpha_n - delta| [rad] at each solved point, from the strip incidence outputs
    ``incidence_<k>`` (tested against the closed forms elsewhere) and the surface's own deflection output, at the
    schedule's commands through the system's own solve (not the new rows)."""
    model = res.problem.model
    j = model.names.index("le_out")
    lo, hi = model.surfaces[j].span
    k = [i for i in range(model.stations) if lo <= (i + 0.5) / model.stations <= hi]
    sch = res.schedule
    ok = np.all(np.isfinite(sch.commands), axis=1)
    y = res.system.response(res.problem.q[ok], sch.commands[ok])
    names = res.system.outputs
    alpha = np.stack([y[:, names.index(f"incidence_{i + 1}")] for i in k], axis=1)
    delta = y[:, names.index("le_out")][:, None]
    return np.max(np.abs(alpha - delta), axis=1)


def test_strips_are_those_under_the_surface() -> None:
    """span [0.6, 1.0] of 40 strips: the strips whose middle (k + 1/2)/40 lies in it are 25..40 (1-based)."""
    problem = load_any(UNIFORM)
    names = [n for _, _, n in le_incidence_strips(problem.model)]
    assert names == [f"le_out_incidence_{k}" for k in range(25, 41)]


def test_limit_holds_and_binds(tmp_path: Path) -> None:
    """With 12 deg the nose incidence, recomputed independently, stays within 12 deg (1e-6 relative) and reaches
    it; without the key the same schedule goes past 20 deg (so the limit is what holds it)."""
    limited = solve_any(load_any(_small(tmp_path, "12.0")))
    free = solve_any(load_any(_small(tmp_path, None)))
    assert isinstance(limited, WingResult) and isinstance(free, WingResult)
    inc = _nose_incidence(limited)
    assert inc.size >= 8
    assert np.all(inc <= math.radians(12.0) * (1 + 1e-6))
    assert np.max(inc) >= math.radians(12.0) * (1 - 1e-6)
    assert np.max(_nose_incidence(free)) > math.radians(20.0)


def test_schedule_column_is_the_largest_nose_incidence(tmp_path: Path) -> None:
    res = solve_any(load_any(_small(tmp_path, "12.0")))
    assert isinstance(res, WingResult)
    col = schedule_table(res)["le_out_incidence_deg"].to_numpy()
    ok = np.isfinite(col)
    np.testing.assert_allclose(np.abs(col[ok]), np.degrees(_nose_incidence(res)), rtol=1e-9, atol=1e-9)


def test_check_warns_where_the_nose_is_unlimited(tmp_path: Path) -> None:
    free = [w for w in wing_warnings(load_any(_small(tmp_path, None))) if "le_incidence_deg" in w]
    assert len(free) == 1 and "le_out" in free[0]
    assert not [w for w in wing_warnings(load_any(_small(tmp_path, "12.0"))) if "le_incidence_deg" in w]


def test_a_surface_name_that_would_shadow_an_incidence_output_is_refused(tmp_path: Path) -> None:
    text = UNIFORM.read_text().replace('name = "aileron"', 'name = "le_out_incidence_3"').replace(
        'reference = "aileron"', 'reference = "le_out_incidence_3"')
    with pytest.raises(ProblemError, match="reserved"):
        load_any(_variant(tmp_path, text))

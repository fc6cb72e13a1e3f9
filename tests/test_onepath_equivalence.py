"""One optimiser stack: a te/le file and the same section written as two ``[[surface]]`` tables give the same schedule.

The te/le shorthand desugars to a two-surface system (``system.shorthand``) and is solved by ``solve_system_lp``,
as a ``[[surface]]`` file is. Written here as a ``[[surface]]`` file (its derivative set as overrides, the same
section, servos, limits, grid and continuity keys: ``as_surfaces_file``), each shipped te/le problem must give
the same statuses, the same binding limits (te/le names through ``SHORTHAND_OUTPUTS``) and the same lift,
actual deflections and commands to 1e-12 of the schedule's largest value (the same LPs: only the order of the
floating-point operations that build the system may differ).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.optimise.surfaces.schedule import solve_surfaces
from gearing_opt.optimise.section.shorthand import te_le_names
from gearing_opt.files.surfaces import load_surfaces_problem

from .test_surfaces_problem import as_surfaces_file, toml_text

ROOT = Path(__file__).resolve().parents[1]
#: shipped te/le files on the linear path (no rate_limit on r: a [[surface]] file has no gearing-rate key)
FILES = ["paper-ec-m0.08595", "paper-ec-m0.08595-compliant", "objective-max-control-power", "compliance-soft-servos"]
TOL = 1e-12


def _stated(data: Any) -> Any:
    """The ``*_deg`` values as a file states them (12.0, not 12.000000000000002 from the radians' round trip)."""
    if isinstance(data, dict):
        return {k: round(v, 9) if k.endswith("_deg") and isinstance(v, float) else _stated(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_stated(v) for v in data]
    return data


@pytest.mark.parametrize("name", FILES)
def test_surface_file_gives_the_te_le_schedule(name: str, tmp_path: Path) -> None:
    p = go.load(ROOT / "problems" / f"{name}.toml")
    old = go.solve(p).schedule
    f = tmp_path / f"{name}.toml"
    f.write_text(toml_text(_stated(as_surfaces_file(p))))
    new = solve_surfaces(load_surfaces_problem(f), baselines=False)
    assert list(new.status) == old["status"].astype(str).tolist()
    ok = np.array([s in ("optimal", "target-unreachable") for s in new.status])
    for i in np.flatnonzero(ok):
        assert te_le_names(new.active[i]) == str(old["active_constraints"].iloc[i]).split(";"), i
    for out, col, conv in (("lift", "lift_N", 1.0), ("te", "beta_deg", np.pi / 180), ("le", "gamma_deg", np.pi / 180),
                           ("te_cmd", "beta_cmd_deg", np.pi / 180), ("le_cmd", "gamma_cmd_deg", np.pi / 180)):
        ref = old[col].to_numpy(float)[ok] * conv
        scale = float(np.max(np.abs(ref)))
        np.testing.assert_allclose(new.output(out)[ok], ref, rtol=0, atol=TOL * scale, err_msg=col)

"""Wing ``baselines.csv`` gives each surface's actual deflection ``<name>_deg`` at the baseline's commands.

Guards against: a baselines table from which a designer cannot read how far each surface moves (the section's
has te_deg/le_deg; the wing's had only the reference command). Invariants checked, not values copied: with rigid
servos every surface's deflection is the reference command times its gearing (summary.json's gearing vector),
and where a baseline is fixed by a surface's deflection limit that surface sits at its limit (the problem file's
``deflection_deg``) to 1e-9 deg.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go

from ._cli_helpers import ROOT

PROBLEMS = ROOT / "problems"


@pytest.mark.parametrize("name", ["wing-uniform-aileron-le.toml", "wing-tapered-swept-5-surfaces.toml"])
def test_baseline_deflections_follow_the_gearing_and_sit_at_the_binding_limit(name: str, tmp_path) -> None:
    problem = go.load(PROBLEMS / name)
    folder = go.solve(problem).write(tmp_path / "out", figures=False)
    b = pd.read_csv(folder / "baselines.csv")
    gearings = json.loads((folder / "summary.json").read_text())["baselines"]
    names = list(problem.model.names)
    assert [c for c in b.columns if c.endswith("_deg") and c != "reference_command_deg"] == \
        [f"{n}_deg" for n in names]
    with open(PROBLEMS / name, "rb") as f:
        limits = {s["name"]: float(s["deflection_deg"]) for s in tomllib.load(f)["surface"] if "deflection_deg" in s}
    at_limit = 0
    for label, rows in b.groupby("baseline", sort=False):
        g = gearings[label]["gearing"]
        cmd = rows["reference_command_deg"].to_numpy(float)
        ok = np.isfinite(cmd)
        for n in names:
            np.testing.assert_allclose(rows[f"{n}_deg"].to_numpy(float)[ok], cmd[ok] * g[n], rtol=1e-9, atol=1e-9,
                                       err_msg=f"{label}: {n}")
            assert np.isnan(rows[f"{n}_deg"].to_numpy(float)[~ok]).all()
        for _, r in rows[ok].iterrows():
            if r["binding"] in limits:
                assert abs(r[f"{r['binding']}_deg"]) == pytest.approx(limits[r["binding"]], abs=1e-9)
                at_limit += 1
    assert at_limit > 0, "some baseline must be held by a deflection limit, or the second check tests nothing"
    assert math.isfinite(float(b["roll_moment_Nm"].max()))

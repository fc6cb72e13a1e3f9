"""One wing solve builds each wing system once and shares the responses (issue 20 item 7).

Main built ``wing_system`` 2 + (baselines + 1) times per solve (the reversal pressures rebuilt it: 10 on the
6-surface benchmark wing) and the report solved every baseline again."""

from __future__ import annotations

import dataclasses
import math
from collections import Counter

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.optimise.wing import refined as wing_refined, schedule as wing_schedule
from gearing_opt.report.wing import baseline_table
from gearing_opt.wing import analysis, builder
from gearing_opt.wing.geometry import WingModel

from ._cli_helpers import ROOT


def _kind(model: WingModel, coarse: WingModel) -> str:
    if model.stations != coarse.stations:
        return f"{model.stations} stations"
    return "rigid" if math.isinf(model.gj if isinstance(model.gj, float) else model.gj[0]) else "nominal"


@pytest.mark.parametrize("name", ["wing-uniform-aileron-le", "wing-tapered-swept-5-surfaces"])
def test_one_build_per_system_per_solve(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    p = go.load(ROOT / "problems" / f"{name}.toml")
    real = builder.wing_system
    built: Counter[str] = Counter()

    def counted(model: WingModel, *args: object, **kwargs: object) -> object:
        built[_kind(model, p.model)] += 1
        return real(model, *args, **kwargs)

    for mod in (builder, analysis, wing_schedule, wing_refined):
        monkeypatch.setattr(mod, "wing_system", counted)
    res = go.solve(p)
    assert res.kind == "wing"
    assert built == {"nominal": 1, "rigid": 1, "80 stations": 1}


def test_the_report_takes_the_baselines_responses_from_their_certification() -> None:
    """The kept responses are the system's own: the table is the same as with every baseline solved again."""
    res = wing_schedule.solve_wing(go.load(ROOT / "problems" / "wing-uniform-aileron-le.toml"))
    assert all(b.values is not None for b in res.baselines)
    again = dataclasses.replace(res, baselines=tuple(dataclasses.replace(b, values=None) for b in res.baselines))
    a, b = baseline_table(res), baseline_table(again)
    assert a.columns.equals(b.columns)
    for c in a.columns:
        if a[c].dtype.kind == "f":
            np.testing.assert_allclose(a[c], b[c], rtol=1e-12, atol=1e-12, equal_nan=True)
        else:
            assert (a[c] == b[c]).all()

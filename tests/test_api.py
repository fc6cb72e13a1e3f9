"""The Python API's facade (``gearing_opt/shell/api.py``) and the fast CSV writer (issue 13 items 7, 8, 12).

Guards against: ``help(go.solve)`` showing ``(problem, **kwargs) -> Any`` and unknown options passing
silently; ``res.schedule.query("lambda < 1")`` having no workable spelling; shadow prices only as
nested lists; the ``lam`` alias leaking into ``schedule.csv``; and the CSV writer drifting by one
byte from pandas' ``to_csv(float_format="%.10g")``, which the contract's "same input, same bytes"
and every earlier result folder rely on.
"""

from __future__ import annotations

import inspect
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go
from gearing_opt.shell.output import FLOAT_FORMAT, csv_bytes

from ._cli_helpers import fake_result

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def solved(paper_m: go.Problem) -> go.Result:
    return go.solve(paper_m)


def test_public_names_agree_and_each_resolves_to_its_module() -> None:
    """``__all__`` (what type checkers read), the lazy table and the TYPE_CHECKING imports name the same things, and
    each name is found in the module the table says (read from the source, not from the running table)."""
    import ast

    tree = ast.parse(Path(go.__file__).read_text(encoding="utf-8"))
    typed = {(node.module, a.name) for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.level
             for a in node.names}
    assert {n for _, n in typed} == set(go.__all__) - {"__version__"} == set(go._LAZY)
    for module, name in typed:
        assert go._LAZY[name] == "." + str(module), name
        assert getattr(go, name) is not None


def test_solve_signature_is_typed() -> None:
    sig = inspect.signature(go.solve)
    assert list(sig.parameters) == ["problem", "solver", "backend", "multistart", "seed", "warm_start"]
    assert all(p.kind is p.KEYWORD_ONLY for n, p in sig.parameters.items() if n not in ("problem", "solver"))
    assert not any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())
    assert sig.return_annotation == "Solution"  # one class for every kind (an overload per kind for its options)
    doc = inspect.getdoc(go.solve) or ""
    for option in ("backend", "multistart", "seed", "warm_start", '"clarabel"', '"zero"'):
        assert option in doc


def test_solve_rejects_unknown_and_misplaced_options(paper_m: go.Problem) -> None:
    with pytest.raises(TypeError, match="backnd"):
        go.solve(paper_m, backnd="cvxpy")  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="multistart=3 belongs to solver 'nonlinear'.*uses solver 'convex'"):
        go.solve(paper_m, multistart=3)
    with pytest.raises(ValueError, match="backend must be one of 'clarabel', 'cvxpy', got 'gurobi'"):
        go.solve(paper_m, backend="gurobi")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="solver must be one of 'convex', 'nonlinear', got 'simplex'"):
        go.solve(paper_m, solver="simplex")  # type: ignore[arg-type]


def test_result_is_the_public_type(solved: go.Result) -> None:
    assert isinstance(solved, go.Result)
    assert type(solved).__module__ == "gearing_opt.shell.api"
    assert {"schedule", "baselines", "summary", "scenarios", "problem"} <= set(vars(solved))


def test_lam_alias_queries_and_stays_out_of_the_csv(solved: go.Result, tmp_path: Path) -> None:
    sched = solved.schedule
    assert sched.columns[-1] == "lam"
    assert list(sched.columns[:-1]) == list(solved.solved().schedule.columns)
    assert (sched["lam"] == sched["lambda"]).all()
    low = sched.query("lam < 1")
    assert len(low) == int((sched["lambda"] < 1).sum()) > 0
    assert (low["lambda"] < 1).all()
    folder = solved.write(tmp_path, figures=False)
    header = (folder / "schedule.csv").read_text().splitlines()[0].split(",")
    assert "lam" not in header and header[0] == "lambda"
    assert "lam" not in solved.solved().schedule.columns


def test_shadow_prices_frame(solved: go.Result) -> None:
    sp = solved.shadow_prices
    assert list(sp.columns) == ["lambda", "limit", "price", "unit", "dynamic_pressure_Pa"]
    raw = solved.summary["shadow_prices"]
    assert raw, "the paper problem has binding limits"
    expected = sum(1 for e in raw.values() for v in e["values"] if v is not None and not math.isnan(v))
    assert len(sp) == expected > 0
    limit = next(iter(raw))
    first = sp[sp["limit"] == limit].iloc[0]
    i = int(np.flatnonzero(np.isclose(solved.schedule["lambda"], first["lambda"]))[0])
    assert first["price"] == raw[limit]["values"][i]
    assert first["unit"] == raw[limit]["unit"] and first["unit"].startswith("N per ")
    assert sp["price"].notna().all()


def test_plot_returns_a_figure(solved: go.Result) -> None:
    figures = pytest.importorskip("gearing_opt.report.figures.section")
    if not hasattr(figures, "make_figure"):
        pytest.skip("the report layer's make_figure is not on this branch yet")
    from matplotlib.figure import Figure

    fig = solved.plot(figures.FIGURE_KINDS[0])
    assert isinstance(fig, Figure)


# ---- the CSV writer --------------------------------------------------------------------------

def _pandas(df: pd.DataFrame) -> bytes:
    return df.to_csv(index=False, float_format=FLOAT_FORMAT, lineterminator="\n").encode("utf-8")


def test_csv_writer_matches_pandas_on_awkward_values() -> None:
    rng = np.random.default_rng(0)
    mags = 10.0 ** rng.uniform(-320, 308, 400)
    floats = np.concatenate([mags * rng.choice([-1, 1], 400), [0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324,
                                                              1.7976931348623157e308, 0.1, 1 / 3, 123456789012.5]])
    n = floats.size
    df = pd.DataFrame({
        "f": floats,
        "i": np.arange(n, dtype=np.int64) - 5,
        "b": np.arange(n) % 2 == 0,
        "s": [["optimal", "a;b", 'q"uote', "com,ma", "new\nline", "", None, "é"][k % 8] for k in range(n)],
        "nan_obj": [None if k % 3 else math.nan for k in range(n)],
    })
    assert csv_bytes(df) == _pandas(df)
    assert csv_bytes(df, ("s", "f")) == _pandas(df[["s", "f", "i", "b", "nan_obj"]])


def test_csv_writer_falls_back_for_other_dtypes() -> None:
    df = pd.DataFrame({"c": pd.Categorical(["a", "b"]), "o": [1.5, "x"], "f": [1.0, 2.0]})
    assert csv_bytes(df) == _pandas(df)
    assert csv_bytes(pd.DataFrame({"f": []}, dtype=float)) == _pandas(pd.DataFrame({"f": []}, dtype=float))


def test_csv_writer_matches_pandas_on_results(paper_m: go.Problem, solved: go.Result) -> None:
    fake = fake_result(paper_m, robust=True)
    plain = solved.solved()
    for frame in (fake.schedule, fake.baselines, fake.scenarios, plain.schedule, plain.baselines):
        assert frame is not None
        assert csv_bytes(frame) == _pandas(frame)

"""Issue 21 item 2: the te/le tables without pandas (gearing_opt.table.Table). What pandas does with the same
columns is the reference: the frame a Table builds has the dtypes ``pandas.DataFrame`` infers, and csv_bytes of a
Table are the bytes of ``DataFrame.to_csv(index=False, float_format="%.10g")``; the optimiser's Result still gives
DataFrames, and a change made through one is seen by the other."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go
from gearing_opt.shell.output import FLOAT_FORMAT, csv_bytes, result_tables
from gearing_opt.table import Table, column, numbers

ROOT = Path(__file__).resolve().parents[1]


def _columns() -> dict[str, object]:
    rng = np.random.default_rng(7)
    f = rng.normal(size=6) * 10.0 ** rng.integers(-12, 12, size=6)
    f[2], f[4] = np.nan, -0.0
    return {"f": f, "i": np.arange(6), "b": np.array([True, False] * 3), "s": ["a", "b,c", 'q"x', "", "e", "f"],
            "maybe": ["x", None, "y", None, "z", "w"], "plain": [1.0, 2.5, math.inf, -math.inf, 0.1, 3.0],
            "text": np.array(["u", "v", "w", "x", "y", "z"])}


def test_a_table_builds_the_frame_pandas_builds_and_writes_its_bytes() -> None:
    cols = _columns()
    t = Table(cols)
    ref = pd.DataFrame(cols)
    assert t.columns == tuple(ref.columns) and len(t) == len(ref)
    assert dict(t.frame().dtypes) == dict(ref.dtypes)
    empty = {"f": np.zeros(0), "s": [], "i": np.zeros(0, dtype=int)}
    assert dict(Table(empty).frame().dtypes) == dict(pd.DataFrame(empty).dtypes)
    assert csv_bytes(Table(empty)) == pd.DataFrame(empty).to_csv(index=False, lineterminator="\n").encode()
    want = ref.to_csv(index=False, float_format=FLOAT_FORMAT, lineterminator="\n").encode()
    assert csv_bytes(Table(cols)) == want
    order = ("s", "f")
    assert csv_bytes(Table(cols), order) == ref[["s", "f", "i", "b", "maybe", "plain", "text"]].to_csv(
        index=False, float_format=FLOAT_FORMAT, lineterminator="\n").encode()


def test_column_readers_agree_with_pandas() -> None:
    cols = {"x": ["1.5", "no", None, "2"], "y": np.array([1, 2, 3, 4])}
    for frame in (Table(cols), pd.DataFrame(cols)):
        np.testing.assert_array_equal(numbers(frame, "x"), pd.to_numeric(pd.Series(cols["x"]), errors="coerce"))
        np.testing.assert_array_equal(column(frame, "y"), cols["y"])


def test_a_scalar_column_is_repeated_and_a_wrong_length_refused() -> None:
    t = Table({"a": np.zeros(3)})
    t["name"] = "s0"
    assert t["name"].tolist() == ["s0"] * 3 and t["name"].dtype == object
    with pytest.raises(ValueError):
        t["b"] = np.zeros(4)


def test_the_result_gives_dataframes_and_the_writer_the_same_tables(tmp_path: Path) -> None:
    from gearing_opt.optimise.solve import solve

    res = solve(go.load_problem(ROOT / "problems" / "paper-ec-m0.08595.toml"))  # the optimiser's plain Result
    table = res.table("schedule")
    assert isinstance(table, Table) and "pointwise_lift_N" in table.columns
    before = csv_bytes(result_tables(res)["schedule.csv"])
    frame = res.schedule  # a DataFrame from here on, which the table reads through
    assert isinstance(frame, pd.DataFrame) and isinstance(res.baselines, pd.DataFrame)
    assert csv_bytes(result_tables(res)["schedule.csv"]) == before
    frame["extra"] = 1.0
    assert "extra" in res.table("schedule").columns
    np.testing.assert_array_equal(res.table("schedule")["lift_N"], frame["lift_N"].to_numpy())

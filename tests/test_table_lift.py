"""Reading and validating a lift table (``lift_model = "table"``): :func:`read_table`.

Guards against: a bad CSV surfacing as a bare ``ValueError`` or a pandas traceback instead of one
line naming the file, the line and the column; a table that is not a full, finite grid (or too
small for the cubic B-spline) being accepted; values or grid order changing on the way in.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gearing_opt.model.table_lift import TABLE_COLUMNS, TableError, read_table

ALPHA = (-4.0, -1.5, 0.0, 2.5)
BETA = (-10.0, 0.0, 5.0, 10.0)
GAMMA = (-6.0, 0.0, 3.0, 6.0, 9.0)
HEADER = "alpha_deg,beta_deg,gamma_deg,cl,cm,cd"


def _cl(a: float, b: float, g: float) -> float:
    return 0.1 * a + 0.07 * b - 0.003 * g + 1e-3 * a * b + 1.0 / 3.0


def _cm(a: float, b: float, g: float) -> float:
    return -0.01 * b - 0.002 * g + 0.1 / 7.0 + 1e-4 * a * g


def _rows() -> list[str]:
    """The full grid, gamma varying fastest, values written with repr (round trip exact)."""
    return [f"{a!r},{b!r},{g!r},{_cl(a, b, g)!r},{_cm(a, b, g)!r},0.01"
            for a in ALPHA for b in BETA for g in GAMMA]


def _write(tmp_path: Path, rows: list[str], header: str = HEADER, comments: bool = True) -> Path:
    path = tmp_path / "table.csv"
    top = ["# a small lift table", "# second comment line", ""] if comments else []
    path.write_text("\n".join([*top, header, *rows]) + "\n")
    return path


def _line(row: int) -> int:
    """The file line number of data row ``row`` (0-based) as written by :func:`_write` with comments:
    three lines of comments and blank, the header on line 4."""
    return 5 + row


def _error(path: Path) -> str:
    with pytest.raises(TableError) as info:
        read_table(path)
    msg = str(info.value)
    assert "\n" not in msg, msg
    assert msg.startswith(f"{path}: "), msg
    return msg


def test_table_error_is_value_error() -> None:
    assert issubclass(TableError, ValueError)


def test_good_table_reads_back_exactly(tmp_path: Path) -> None:
    rows = _rows()
    rows = rows[::-1]  # row order in the file does not matter
    g = read_table(_write(tmp_path, rows))
    assert g.cl.shape == g.cm.shape == (len(ALPHA), len(BETA), len(GAMMA))
    for ax, want in zip(g.axes_rad, (ALPHA, BETA, GAMMA)):
        assert ax.tolist() == [math.radians(v) for v in want]
    for i, a in enumerate(ALPHA):
        for j, b in enumerate(BETA):
            for k, c in enumerate(GAMMA):
                assert g.cl[i, j, k] == _cl(a, b, c)
                assert g.cm[i, j, k] == _cm(a, b, c)


def test_columns_in_any_order_with_spaces(tmp_path: Path) -> None:
    rows = [",".join(reversed(r.split(",")[:5])) for r in _rows()]
    g = read_table(_write(tmp_path, rows, header="cm, cl ,gamma_deg,beta_deg,alpha_deg", comments=False))
    assert g.cl[1, 2, 3] == _cl(ALPHA[1], BETA[2], GAMMA[3])


def test_linear_table_from_generator(tmp_path: Path) -> None:
    from gearing_opt.aero.paper import paper_derivatives
    from gearing_opt.aero.table_generator import write_linear_table

    d = paper_derivatives("paper-numerical")
    path = write_linear_table(tmp_path / "lin.csv", d, ALPHA, BETA, GAMMA)
    g = read_table(path)
    A, B, G = np.meshgrid(*g.axes_rad, indexing="ij")
    assert np.allclose(g.cl, d.cl_alpha * A + d.cl_beta * B + d.cl_gamma * G, rtol=1e-13, atol=1e-15)
    assert np.allclose(g.cm, d.cm_alpha * A + d.cm_beta * B + d.cm_gamma * G, rtol=1e-13, atol=1e-15)


def test_missing_file(tmp_path: Path) -> None:
    msg = _error(tmp_path / "nowhere.csv")
    assert "lift table: cannot read the file" in msg and "No such file" in msg


def test_not_text(tmp_path: Path) -> None:
    path = tmp_path / "table.csv"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    assert "not UTF-8" in _error(path)


def test_empty_and_header_only(tmp_path: Path) -> None:
    path = tmp_path / "table.csv"
    path.write_text("# only a comment\n\n")
    assert "the lift table is empty" in _error(path)
    path.write_text(HEADER + "\n")
    assert "no data rows after the header on line 1" in _error(path)


def test_missing_columns(tmp_path: Path) -> None:
    rows = [",".join(r.split(",")[:3]) for r in _rows()]
    msg = _error(_write(tmp_path, rows, header="alpha_deg,beta_deg,gamma_deg"))
    assert "line 4: missing column(s) cl, cm" in msg
    assert ", ".join(TABLE_COLUMNS) in msg


def test_repeated_column(tmp_path: Path) -> None:
    msg = _error(_write(tmp_path, _rows(), header="alpha_deg,beta_deg,gamma_deg,cl,cm,cl"))
    assert "line 4: column cl appears 2 times in the header" in msg


def test_wrong_field_count(tmp_path: Path) -> None:
    rows = _rows()
    rows[6] = rows[6] + ",extra"
    msg = _error(_write(tmp_path, rows))
    assert f"line {_line(6)} has 7 fields, the header (line 4) has 6" in msg


@pytest.mark.parametrize("cell, what", [
    ("abc", "'abc' is not a number"),
    ("", "empty value"),
    ("nan", "nan is not finite"),
    ("NaN", "NaN is not finite"),
    ("inf", "inf is not finite"),
    ("-Infinity", "-Infinity is not finite"),
])
@pytest.mark.parametrize("column", [1, 3, 4])
def test_bad_value_names_line_and_column(tmp_path: Path, cell: str, what: str, column: int) -> None:
    rows = _rows()
    bad = 17
    fields = rows[bad].split(",")
    fields[column] = cell
    rows[bad] = ",".join(fields)
    msg = _error(_write(tmp_path, rows))
    assert f"line {_line(bad)}, column {TABLE_COLUMNS[column]}: {what}" in msg
    assert "must be a finite number" in msg


def test_duplicate_grid_point(tmp_path: Path) -> None:
    rows = _rows()
    rows[30] = rows[5]
    msg = _error(_write(tmp_path, rows))
    a, b, g = (float(v) for v in rows[5].split(",")[:3])
    assert (f"line {_line(30)} repeats the grid point alpha_deg={a:g}, beta_deg={b:g}, gamma_deg={g:g} "
            f"of line {_line(5)}") in msg


def test_not_a_full_grid(tmp_path: Path) -> None:
    rows = _rows()
    del rows[7]
    a, b, g = (float(v) for v in _rows()[7].split(",")[:3])
    msg = _error(_write(tmp_path, rows))
    n = len(ALPHA) * len(BETA) * len(GAMMA)
    assert f"not a full grid: {n - 1} rows for 4 x 4 x 5 = {n}" in msg
    assert f"missing alpha_deg={a:g}, beta_deg={b:g}, gamma_deg={g:g}" in msg


@pytest.mark.parametrize("column, keep", [("alpha_deg", 3), ("beta_deg", 1), ("gamma_deg", 2)])
def test_too_few_axis_values(tmp_path: Path, column: str, keep: int) -> None:
    k = TABLE_COLUMNS.index(column)
    axis = (ALPHA, BETA, GAMMA)[k][:keep]
    rows = [r for r in _rows() if float(r.split(",")[k]) in axis]
    msg = _error(_write(tmp_path, rows))
    assert f"column {column} has {keep} distinct value(s)" in msg and "at least 4 per axis" in msg

"""One Python API for every kind of problem file: ``go.load`` and ``go.solve`` of te/le, ``[[surface]]`` and
``[wing]`` files.

Guards against: the API and the command line disagreeing (each shipped file is solved both ways and the
API's DataFrames are compared, value by value, with the CSVs ``gearing-opt solve`` writes, read back with
pandas); an option of another kind passing silently; ``.write`` writing a different folder from the CLI's;
``.plot`` not giving a new Figure.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import gearing_opt as go
from gearing_opt.shell.cli import main as cli_main
from gearing_opt.files.kind import problem_kind

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
SHIPPED = sorted(p.name for p in PROBLEMS.glob("*.toml") if problem_kind(p) in ("surfaces", "wing"))
KIND_CLASS = {"section": "Problem", "surfaces": "SurfacesProblem", "wing": "WingProblem"}


def _cli_folder(path: Path, out: Path) -> Path:
    rc = cli_main(["solve", str(path), "--out", str(out), "--no-figures", "--quiet"])
    assert rc == 0
    folders = [p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")]
    assert len(folders) == 1
    return folders[0]


def _assert_frame_matches_csv(frame: pd.DataFrame, csv: Path) -> None:
    """Every column of ``frame`` equals the CSV's (written with %.10g: 1e-9 relative), in the CSV's order."""
    back = pd.read_csv(csv, keep_default_na=False, na_values=[""])
    assert list(frame.columns) == list(back.columns), csv.name
    assert len(frame) == len(back), csv.name
    for col in frame.columns:
        ours = frame[col]
        if pd.api.types.is_numeric_dtype(ours) and not pd.api.types.is_bool_dtype(ours):
            np.testing.assert_allclose(ours.to_numpy(float), back[col].to_numpy(float), rtol=1e-9, atol=1e-300,
                                       equal_nan=True, err_msg=f"{csv.name}:{col}")
        else:
            a = ["" if (v is None or (isinstance(v, float) and np.isnan(v))) else str(v) for v in ours]
            b = ["" if (isinstance(v, float) and np.isnan(v)) else str(v) for v in back[col]]
            assert a == b, f"{csv.name}:{col}"


@pytest.mark.parametrize("name", SHIPPED)
def test_api_tables_equal_the_cli_csvs(name: str, tmp_path: Path) -> None:
    path = PROBLEMS / name
    problem = go.load(path)
    assert type(problem).__name__ == KIND_CLASS[problem_kind(path)]
    res = go.solve(problem)
    assert isinstance(res, (go.SurfacesSolution, go.WingSolution))
    folder = _cli_folder(path, tmp_path / "cli")
    csvs = sorted(p.name for p in folder.glob("*.csv"))
    assert sorted(res.tables) == csvs  # every table of the folder, no other
    for file, frame in res.tables.items():
        _assert_frame_matches_csv(frame, folder / file)
    assert res.schedule is res.tables["schedule.csv"]
    if "baselines.csv" in csvs:
        assert res.baselines is res.tables["baselines.csv"]
    else:
        assert res.baselines.empty
    assert res.summary["name"] == problem.name == folder.name
    if isinstance(res, go.SurfacesSolution):
        assert (res.scenarios is None) == ("scenarios.csv" not in csvs)


def test_section_api_agrees_with_its_cli_csvs(tmp_path: Path) -> None:
    """The te/le Result: its columns (the ``lam`` alias aside) equal the CLI's schedule.csv and baselines.csv."""
    path = PROBLEMS / "paper-ec-m0.08595.toml"
    res = go.solve(go.load(path))
    assert isinstance(res, go.Result)
    folder = _cli_folder(path, tmp_path)
    for frame, file in ((res.solved().schedule, "schedule.csv"), (res.baselines, "baselines.csv")):
        back = pd.read_csv(folder / file)
        for col in frame.columns:
            if pd.api.types.is_numeric_dtype(frame[col]) and not pd.api.types.is_bool_dtype(frame[col]):
                np.testing.assert_allclose(frame[col].to_numpy(float), back[col].to_numpy(float), rtol=1e-9,
                                           atol=1e-300, equal_nan=True, err_msg=f"{file}:{col}")


def test_write_gives_the_cli_folder(tmp_path: Path) -> None:
    for name in ("three-surfaces.toml", "wing-uniform-aileron-le.toml"):
        path = PROBLEMS / name
        res = go.solve(go.load(path))
        cli = _cli_folder(path, tmp_path / f"cli-{name}")
        ours = res.write(tmp_path / f"api-{name}", figures=False)
        assert ours.name == cli.name
        files = sorted(p.relative_to(ours).as_posix() for p in ours.rglob("*") if p.is_file())
        assert files == sorted(p.relative_to(cli).as_posix() for p in cli.rglob("*") if p.is_file())
        assert ".inputs-hash" in files
        for f in files:
            if f.endswith(".csv") or f in ("report.md", ".inputs-hash"):
                assert (ours / f).read_bytes() == (cli / f).read_bytes(), f
        assert not [p for p in ours.parent.iterdir() if p.name.startswith(".")]  # no temporary left


def test_wrong_option_names_the_option_and_the_kind() -> None:
    wing = go.load(PROBLEMS / "wing-uniform-aileron-le.toml")
    surf = go.load(PROBLEMS / "three-surfaces.toml")
    with pytest.raises(ValueError, match=r"^solve option solver='nonlinear' does not apply to a wing problem"):
        go.solve(wing, solver="nonlinear")  # type: ignore[call-overload]
    with pytest.raises(ValueError, match=r"^solve option backend='cvxpy' does not apply to a wing problem"):
        go.solve(wing, backend="cvxpy")  # type: ignore[call-overload]
    with pytest.raises(ValueError, match=r"^solve option multistart=2 does not apply to a surfaces problem"):
        go.solve(surf, multistart=2)  # type: ignore[call-overload]
    with pytest.raises(ValueError, match=r"^solve option solver='nonlinear' does not apply to a surfaces problem"):
        go.solve(surf, solver="nonlinear")  # type: ignore[call-overload]
    with pytest.raises(ValueError, match="backend must be one of 'clarabel', 'cvxpy', got 'gurobi'"):
        go.solve(surf, backend="gurobi")  # type: ignore[call-overload]
    with pytest.raises(ValueError) as info:
        go.solve(wing, seed=1)  # type: ignore[call-overload]
    assert "\n" not in str(info.value) and "seed=1" in str(info.value) and "wing" in str(info.value)
    with pytest.raises(TypeError, match="Problem, SurfacesProblem or WingProblem"):
        go.solve("problems/three-surfaces.toml")  # type: ignore[call-overload]


def test_surfaces_backends_agree() -> None:
    """backend applies to an n-surface problem: cvxpy and Clarabel's own API give the same schedule."""
    surf = go.load(PROBLEMS / "three-surfaces.toml")
    a, b = go.solve(surf), go.solve(surf, backend="cvxpy")
    np.testing.assert_allclose(a.schedule["lift_N"].to_numpy(float), b.schedule["lift_N"].to_numpy(float),
                               rtol=1e-5, equal_nan=True)


def test_plot_gives_new_figures() -> None:
    from matplotlib.figure import Figure

    from gearing_opt.report.figures.section import SURFACES_FIGURE_KINDS
    from gearing_opt.report.figures.wing import WING_FIGURE_KINDS

    for name, kinds in (("three-surfaces.toml", SURFACES_FIGURE_KINDS), ("wing-uniform-aileron-le.toml",
                                                                          WING_FIGURE_KINDS)):
        res = go.solve(go.load(PROBLEMS / name))
        figs = [res.plot(k) for k in kinds]
        assert all(isinstance(f, Figure) and f.axes for f in figs)
        assert figs[0] is not res.plot(kinds[0])
        with pytest.raises(ValueError, match=f"kind must be one of {kinds[0]}"):
            res.plot("nope")


def test_load_keeps_load_problem_for_te_le() -> None:
    p = go.load(PROBLEMS / "paper-ec-m0.08595.toml")
    assert isinstance(p, go.Problem)
    assert p == go.load_problem(PROBLEMS / "paper-ec-m0.08595.toml")
    with pytest.raises(go.ProblemError):
        go.load(PROBLEMS / "no-such-file.toml")

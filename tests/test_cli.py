"""The command line as a user meets it: ``python -m gearing_opt ...`` in a subprocess.

Guards against: tracebacks reaching the user for a bad file, error lines that do not name the
file and the key, wrong exit statuses (contract: 0 ok / 1 some problem failed / 2 usage error).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ._cli_helpers import ROOT, good_toml, run_cli, write

BAD_KEY = """\
[section]
chord = 0.381
span = 0.5945
k_alpha = 7.445
k_h = 2844.0
e_over_c = -0.08595

[schedule]
lamda = [0.1, 1.0]
points = 5
"""


@pytest.fixture()
def files(tmp_path: Path) -> dict[str, Path]:
    return {
        "good": write(tmp_path / "good.toml", good_toml("good", points=5)),
        "bad_key": write(tmp_path / "bad_key.toml", BAD_KEY),
        "bad_value": write(tmp_path / "bad_value.toml", good_toml("bad_value").replace("k_h = 2844.0", "k_h = -1.0")),
        "not_toml": write(tmp_path / "not_toml.toml", "[section\nchord = 1\n"),
    }


def test_check_good(files: dict[str, Path]) -> None:
    p = run_cli("check", str(files["good"]))
    assert p.returncode == 0, p.stderr
    assert "ok (good: max-lift, 5 points" in p.stdout


@pytest.mark.parametrize("which, pieces", [
    ("bad_key", ["bad_key.toml", "[schedule]", "unknown key 'lamda'", "did you mean 'lambda'"]),
    ("bad_value", ["bad_value.toml", "[section]", "k_h", "-1"]),
    ("not_toml", ["not_toml.toml", "not valid TOML"]),
])
def test_check_bad_file_is_one_line(files: dict[str, Path], which: str, pieces: list[str]) -> None:
    p = run_cli("check", str(files[which]))
    assert p.returncode == 1
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    for piece in pieces:
        assert piece in lines[0]
    assert "Traceback" not in p.stderr


def test_check_mixed_names_every_bad_file(files: dict[str, Path]) -> None:
    p = run_cli("check", *(str(f) for f in files.values()))
    assert p.returncode == 1
    # the good file's one warning (no flutter point) is not a failure line
    assert len([ln for ln in p.stderr.strip().splitlines() if ": warning: " not in ln]) == 3
    for k in ("bad_key", "bad_value", "not_toml"):
        assert f"{k}.toml" in p.stderr


def test_debug_shows_traceback(files: dict[str, Path]) -> None:
    p = run_cli("check", "--debug", str(files["bad_key"]))
    assert p.returncode == 1
    assert "Traceback" in p.stderr and "unknown key 'lamda'" in p.stderr
    p2 = run_cli("--debug", "check", str(files["bad_key"]))  # before the subcommand too
    assert "Traceback" in p2.stderr


@pytest.mark.parametrize("args", [[], ["frobnicate"], ["check"], ["batch", "x", "--jobs", "0", "--out", "o"],
                                  ["solve", "x.toml"], ["derivatives", "--le", "0.7"],
                                  ["derivatives", "--method", "vortex"]])
def test_usage_errors_exit_2(args: list[str]) -> None:
    p = run_cli(*args)
    assert p.returncode == 2, (args, p.stdout, p.stderr)
    assert "Traceback" not in p.stderr


def test_batch_missing_path_is_usage_error(tmp_path: Path) -> None:
    p = run_cli("batch", str(tmp_path / "nowhere"), "--out", str(tmp_path / "out"))
    assert p.returncode == 2
    assert "nowhere: no such file or folder" in p.stderr


def test_check_missing_file_and_folder_fail_one_line_each(files: dict[str, Path], tmp_path: Path) -> None:
    """A FILE argument of check/solve that is not a file is a failed problem (1), not a usage error."""
    p = run_cli("check", str(tmp_path / "missing.toml"), str(tmp_path), str(files["good"]))
    assert p.returncode == 1
    lines = [ln for ln in p.stderr.strip().splitlines() if ": warning: " not in ln]  # the good file's flutter
    assert lines == [f"{tmp_path / 'missing.toml'}: no such file",
                     f"{tmp_path}: is a folder, not a problem file ('gearing-opt batch' searches folders)"]
    assert "good.toml: ok" in p.stdout


def test_help_explains_missing_path_vs_missing_file() -> None:
    batch = " ".join(run_cli("batch", "--help").stdout.split())
    assert "A PATH that does not exist" in batch and "usage error" in batch and "exit status 2" in batch
    for cmd in ("solve", "check"):
        text = " ".join(run_cli(cmd, "--help").stdout.split())
        assert "a FILE that does not exist (or is a folder) counts as a failed problem" in text, cmd


def test_help_and_version() -> None:
    assert run_cli("--help").returncode == 0
    p = run_cli("--version")
    assert p.returncode == 0 and p.stdout.startswith("gearing-opt ")


def test_derivatives_thin_airfoil_table() -> None:
    """Thin-airfoil lift slope is 2 pi per rad (Glauert), whatever the surfaces."""
    p = run_cli("derivatives", "--airfoil", "naca0012", "--le", "0.15", "--te", "0.20", "--method", "thin-airfoil")
    assert p.returncode == 0, p.stderr
    rows = dict(line.split() for line in p.stdout.splitlines()[2:14])
    assert float(rows["cl_alpha"]) == pytest.approx(2 * math.pi, rel=1e-5)
    assert set(rows) >= {"cl_beta", "cm_beta", "cl_gamma", "cm_gamma", "ch_te_beta", "ch_le_gamma"}


def test_derivatives_panel_json() -> None:
    import json

    p = run_cli("derivatives", "--method", "panel", "--panels", "120", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["source"] == "panel" and 6.0 < d["cl_alpha"] < 7.5


def test_derivatives_bad_airfoil_one_line() -> None:
    p = run_cli("derivatives", "--airfoil", "naca99", "--method", "thin-airfoil")
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


def test_solve_writes_folder(files: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "res"
    p = run_cli("solve", str(files["good"]), "--out", str(out), "--no-figures")
    assert p.returncode == 0, p.stderr
    folder = out / "good"
    for name in ("schedule.csv", "baselines.csv", "summary.json", "report.md", ".inputs-hash"):
        assert (folder / name).is_file(), name
    assert not (folder / "figures").exists()


def test_solve_bad_and_missing_files(files: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "res"
    p = run_cli("solve", str(files["good"]), str(files["bad_key"]), str(tmp_path / "missing.toml"), "--out",
                str(out), "--no-figures")
    assert p.returncode == 1
    assert (out / "good" / "schedule.csv").is_file()
    assert "bad_key.toml: [schedule] unknown key 'lamda'" in p.stderr
    assert "missing.toml: no such file" in p.stderr
    assert "Traceback" not in p.stderr


def _calibration_csv(path: Path) -> Path:
    """Noise-free sweeps generated from Table 2's numerical column, so the fit must return it."""
    import numpy as np

    d = {"cl_alpha": 6.757, "cl_beta": 3.774, "cm_beta": -0.6719, "cl_gamma": -0.1566, "cm_gamma": -0.1005}
    lines = ["alpha_deg,beta_deg,gamma_deg,cl,cm"]
    for deg in np.linspace(-4, 4, 5):
        r = math.radians(deg)
        lines.append(f"{deg},0,0,{d['cl_alpha'] * r},0")
        if deg:
            lines.append(f"0,{deg},0,{d['cl_beta'] * r},{d['cm_beta'] * r}")
            lines.append(f"0,0,{deg},{d['cl_gamma'] * r},{d['cm_gamma'] * r}")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_calibrate_prints_table(tmp_path: Path) -> None:
    p = run_cli("calibrate", str(_calibration_csv(tmp_path / "sweeps.csv")))
    assert p.returncode == 0, p.stderr
    assert "cl_beta" in p.stdout and "3.774" in p.stdout


def test_calibrate_bad_csv_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\n")
    p = run_cli("calibrate", str(bad))
    assert p.returncode == 1
    assert len(p.stderr.strip().splitlines()) == 1 and "bad.csv" in p.stderr and "Traceback" not in p.stderr
    p = run_cli("calibrate", str(tmp_path / "missing.csv"))
    assert p.returncode == 1 and "missing.csv" in p.stderr and "Traceback" not in p.stderr


def test_derivatives_too_many_panels_one_line() -> None:
    """--panels above the problem file's bound (2000) is a bad value: one line, exit 2, no traceback."""
    p = run_cli("derivatives", "--method", "panel", "--panels", "100000")
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "panels must be an even integer >= 20 and <= 2000, got 100000" in lines[0]
    assert "Traceback" not in p.stderr


def test_derivatives_help_states_trailing_edge_rule() -> None:
    text = " ".join(run_cli("derivatives", "--help").stdout.split())
    assert "closed for panel" in text and "open for neuralfoil" in text and "20 <= N <= 2000" in text


def test_calibrate_stiffness_from_deflections_with_problem(tmp_path: Path) -> None:
    """Fig. 8-style CSV without hinge moments: needs --problem, then recovers the problem's own
    servo stiffnesses (data from the model layer's static response) within 3 sigma."""
    import json

    import numpy as np

    import gearing_opt as go

    problem_path = ROOT / "problems" / "compliance-soft-servos.toml"
    problem = go.load_problem(problem_path)
    lam = np.repeat(np.linspace(0.02, 0.45, 10), 2)
    bc = np.radians(np.tile([4.0, 8.0], 10))
    r = go.static_response(problem, lam, bc, -2.0 * bc)
    s = problem.section
    rng = np.random.default_rng(3)
    lines = ["dynamic_pressure_Pa,alpha_deg,beta_cmd_deg,beta_deg,gamma_cmd_deg,gamma_deg"]
    for i in range(lam.size):
        q = lam[i] * s.k_alpha / (s.chord * s.span * s.chord)
        lines.append(f"{q},{math.degrees(r.alpha[i])},{math.degrees(bc[i])},"
                     f"{math.degrees(r.beta[i]) + rng.normal(0, 0.05)},{math.degrees(-2 * bc[i])},"
                     f"{math.degrees(r.gamma[i]) + rng.normal(0, 0.05)}")
    csv = tmp_path / "fig8.csv"
    csv.write_text("\n".join(lines) + "\n")

    p = run_cli("calibrate", str(csv))
    assert p.returncode == 1 and "--problem" in p.stderr and len(p.stderr.strip().splitlines()) == 1

    p = run_cli("calibrate", str(csv), "--problem", str(problem_path), "--json")
    assert p.returncode == 0, p.stderr
    rows = {row["surface"]: row for row in json.loads(p.stdout)}
    for surface, true in (("te", problem.actuators.te_stiffness), ("le", problem.actuators.le_stiffness)):
        row = rows[surface]
        assert abs(row["stiffness_Nm_per_rad"] - true) <= 3 * row["std_error_Nm_per_rad"], row

    p = run_cli("calibrate", str(csv), "--problem", str(tmp_path / "nope.toml"))
    assert p.returncode == 1 and "nope.toml" in p.stderr and "Traceback" not in p.stderr
    assert "--problem" in " ".join(run_cli("calibrate", "--help").stdout.split())


def test_calibrate_non_numeric_cell_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "cells.csv"
    bad.write_text("alpha_deg,beta_deg,gamma_deg,cl,cm\n0,0,0,0,0\n2,0,0,abc,0\n")
    p = run_cli("calibrate", str(bad))
    assert p.returncode == 1
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "cells.csv: line 3, column 'cl': not a number: 'abc'" in lines[0]


def _help(*args: str) -> str:
    import contextlib
    import io

    from gearing_opt.shell.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main([*args, "--help"]) == 0
    return " ".join(buf.getvalue().split())


def test_readme_commands_parse_and_claim_no_missing_flag() -> None:
    """Issue 13 item 7: the README said `solve` takes `--force`, which it does not. Every command line of
    the README parses, and every flag the README names belongs to some subcommand."""
    import re

    from gearing_opt.shell.cli import build_parser

    text = (ROOT / "README.md").read_text()
    assert not re.search(r"`solve` and `batch` take `--no-figures` \(tables and report only\) and `--force`", text)
    lines = [ln.split("#")[0].split() for ln in text.splitlines() if ln.startswith("gearing-opt ")]
    assert len(lines) >= 6
    parser = build_parser()
    for words in lines:
        parser.parse_args([w for w in words[1:] if "*" not in w] if words[1] != "check" else ["check", "x.toml"])
    flags = set(re.findall(r"(?<![\w-])--[a-z][a-z-]+", text))
    helps = " ".join(_help(c) for c in ("solve", "batch", "check", "derivatives", "calibrate", "flutter",
                                        "cache")) + _help()
    for flag in flags - {"--resolution"}:
        assert flag in helps, flag


def test_calibrate_help_lists_the_csv_columns() -> None:
    from gearing_opt.aero.calibrate import DERIVATIVE_COLUMNS, HINGE_MOMENT_COLUMNS, STIFFNESS_COLUMNS

    text = _help("calibrate")
    for col in DERIVATIVE_COLUMNS + STIFFNESS_COLUMNS + HINGE_MOMENT_COLUMNS + ("sweep",):
        assert col in text, col


def test_derivatives_help_explains_every_option() -> None:
    text = _help("derivatives")
    assert "--deflection-model {rotate,shear} how the panel" in text
    assert "--hinge-source {thin-airfoil,panel,none} where the hinge-moment coefficients" in text
    assert "--jobs N, -j N local worker processes, or 'auto' (default)" in _help("batch")


def test_cache_clear_deletes_the_stored_sets(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 13 item 4: a CLI way to clear the derivative cache. Two stored sets (and a file that is not
    one) in the cache folder: `cache clear` deletes the two, leaves the other, and says how many."""
    from gearing_opt.shell.cli import main

    monkeypatch.setenv("GEARING_OPT_CACHE_DIR", str(tmp_path))
    folder = tmp_path / "derivatives"
    folder.mkdir()
    for name in ("a.json", "b.json", "notes.txt"):
        (folder / name).write_text("{}")
    assert main(["cache", "path"]) == 0
    assert capsys.readouterr().out.strip() == str(folder)
    assert main(["cache", "clear"]) == 0
    out = capsys.readouterr().out
    assert "deleted 2 cached derivative sets" in out
    assert sorted(p.name for p in folder.iterdir()) == ["notes.txt"]
    assert main(["cache", "clear"]) == 0
    assert "deleted 0 cached" in capsys.readouterr().out

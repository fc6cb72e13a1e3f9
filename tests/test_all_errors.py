"""Every fault of a file in one run, one line each; inputs that used to end in tracebacks (issue 13
items 6 and 13, issue 14 items 1 and 6).

Guards against: a file missing almost everything that reported only ``missing table [schedule]``; a
600-deep array ending in a 3,000-line RecursionError; control characters echoed raw to the terminal
(``\\u001b[2J`` clears the screen) and 216 KB echoed for one value; a lift-table or problem path that is
too long, holds a NUL byte or loops through symbolic links ending in a traceback; ``check`` silent
about points past the divergence or flutter margin.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import gearing_opt as go
from gearing_opt.files.section import problem_warnings
from gearing_opt.files.schema import MAX_ECHO, fmt_value

from ._cli_helpers import ROOT, run_cli
from .conftest import PROBLEMS, make_problem


def errors_of(path: Path) -> go.ProblemError:
    with pytest.raises(go.ProblemError) as info:
        go.load_problem(path)
    err = info.value
    assert str(err) == "\n".join(err.errors)
    assert all(line.startswith(f"{path}: ") for line in err.errors), err.errors
    return err


def test_every_error_of_a_file_at_once(tmp_path: Path) -> None:
    f = tmp_path / "almost-empty.toml"
    f.write_text('[section]\nchord = -1.0\nkalpha = 3.0\n[aero]\nsource = "magic"\n'
                 '[limits]\nte_deflection_deg = 1e-300\n[actuators]\nle_torque_limit = 1e-12\n')
    err = errors_of(f)
    expected = [
        "[section] unknown key 'kalpha' (did you mean 'k_alpha'?)",  # the misspelling first (contract)
        "missing table [schedule]",
        "[section] missing required key 'span'",
        "[section] missing required key 'k_h'",
        "[section] missing required key 'e_over_c'",
        "[section] chord = -1.0: must be a number in [0.01, 100] m",
        '[aero] source = "magic": must be one of paper-numerical',
        "[actuators] le_torque_limit = 1e-12: must be a number in [1e-06, 10000] N m",
        "[limits] te_deflection_deg = 1e-300: must be a number in [0.01, 90] deg",
    ]
    assert len(err.errors) == len(expected)
    for line, want in zip(err.errors, expected):
        assert line.startswith(f"{f}: {want}"), (line, want)
    assert "missing required key 'k_alpha'" not in str(err)  # the misspelling already names it
    assert err.key == "kalpha" and err.table == "section"


def test_stages_that_need_a_failed_table_are_skipped(tmp_path: Path) -> None:
    """A bad [section] value does not also produce derivative or boundedness errors."""
    f = tmp_path / "p.toml"
    text = (PROBLEMS / "paper-ec-0.toml").read_text().replace("chord = 0.3810", "chord = 0.0")
    f.write_text(text)
    err = errors_of(f)
    assert len(err.errors) == 1 and "[section] chord = 0.0" in err.errors[0]


@pytest.mark.parametrize("body", [
    "x = " + "[" * 600 + "]" * 600,
    "x = " + "{a = " * 600 + "1" + "}" * 600,
])
def test_deep_nesting_is_one_line(tmp_path: Path, body: str) -> None:
    """issue 14.1: 600-deep arrays or inline tables gave a RecursionError traceback."""
    f = tmp_path / "deep.toml"
    f.write_text(body + "\n")
    err = errors_of(f)
    assert len(err.errors) == 1 and "nested too deeply" in str(err)


def test_huge_integers_are_one_line(tmp_path: Path) -> None:
    """A 5000-digit integer ended in a ValueError traceback from int(); a 400-digit one in OverflowError."""
    f = tmp_path / "big.toml"
    f.write_text("[section]\nchord = " + "1" * 5000 + "\n")
    err = errors_of(f)
    assert len(err.errors) == 1 and "more than 4300 digits" in str(err)
    with pytest.raises(go.ProblemError, match=r"\[schedule\] lambda = \[0\.1, 1000.*\u2026: must be a finite"):
        make_problem(schedule={"lambda": [0.1, 10**400]})
    with pytest.raises(go.ProblemError, match=r"chord = <an integer of 13288 bits>: must be a number in"):
        make_problem(section={"chord": 10**4000})


def test_deep_values_in_a_dict_are_one_line() -> None:
    deep: object = 1
    for _ in range(5000):
        deep = [deep]
    with pytest.raises(go.ProblemError) as info:
        make_problem(section={"chord": deep})
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


def test_control_characters_are_escaped_and_values_truncated(tmp_path: Path) -> None:
    """issue 14.6: ESC [2J reached the terminal raw; one bad value was echoed in full."""
    f = tmp_path / "ctrl.toml"
    text = (PROBLEMS / "paper-ec-0.toml").read_text()
    f.write_text(text.replace('name = "paper-ec-0"', 'name = "x\\u001b[2J\\u0007"')
                 .replace('[section]', '[section]\n"k\\u001b[2J" = 1\nspan2 = "' + "a" * 5000 + '"'))
    err = errors_of(f)
    msg = str(err)
    assert "\x1b" not in msg and "\x07" not in msg
    assert "\\u001b[2J" in msg and "\\u0007" in msg
    assert all(len(line) < len(str(f)) + 250 for line in err.errors)
    assert len(fmt_value("b" * 10_000)) == MAX_ECHO and fmt_value("b" * 10_000).endswith("\u2026")
    assert fmt_value([[[[[[1]]]]]]) == "[[[[[...]]]]]"


def _table_problem(tmp_path: Path, table: str) -> Path:
    text = (PROBLEMS / "nonlinear-table.toml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.strip().startswith("table =")]
    out = "\n".join(lines).replace("[aero]", f'[aero]\ntable = "{table}"', 1)
    f = tmp_path / "t.toml"
    f.write_text(out + "\n")
    return f


@pytest.mark.parametrize("kind", ["too-long", "nul", "loop"])
def test_bad_table_paths_are_one_line(tmp_path: Path, kind: str) -> None:
    """issue 13.13: a lift-table path too long, with a NUL byte, or through a link loop."""
    if kind == "loop":
        (tmp_path / "loop").symlink_to(tmp_path / "loop")
        table, fragment = "loop/table.csv", "symbolic link"
    elif kind == "nul":
        table, fragment = "a\\u0000b.csv", "NUL byte"
    else:
        table, fragment = "x" * 5000 + ".csv", "too long"
    err = errors_of(_table_problem(tmp_path, table))
    assert len(err.errors) == 1 and "[aero] table = " in str(err) and fragment in str(err), str(err)
    assert len(str(err)) < 600


@pytest.mark.parametrize("kind", ["too-long", "nul", "loop"])
def test_bad_problem_paths_are_one_line(tmp_path: Path, kind: str) -> None:
    if kind == "loop":
        (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
        (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
        path, fragment = str(tmp_path / "a.toml"), "symbolic link"
    elif kind == "nul":
        path, fragment = str(tmp_path / "a\0b.toml"), "NUL byte"
    else:
        path, fragment = str(tmp_path / ("y" * 5000 + ".toml")), "too long"
    with pytest.raises(go.ProblemError) as info:
        go.load_problem(path)
    msg = str(info.value)
    assert "\n" not in msg and "\0" not in msg and "cannot read the file" in msg and fragment in msg, msg
    assert len(msg) < 450


def test_check_warns_past_the_divergence_and_flutter_margins(tmp_path: Path) -> None:
    """issue 13.6: check says ok (exit 0) and warns about points that will be excluded."""
    p = go.load_problem(PROBLEMS / "paper-ec-0.06365.toml")
    div, no_flutter = problem_warnings(p)  # the paper gives no flutter point for it: not limited by flutter
    assert "no [limits] flutter_lambda" in no_flutter
    # q_margin 0.02: lambda (1 + 0.02) > 0.8 x 2.325 past lambda 1.824, so 1.85 ... 2.0 of the 0.05 grid
    assert "4 of 40 points" in div and "divergence margin" in div and "lambda_DIV,eff 2.325" in div
    q = make_problem(limits={"flutter_lambda": 1.145})
    (flut,) = [w for w in problem_warnings(q) if "flutter margin" in w]
    # the integration's wording names lambda_F and its source ([limits] flutter_lambda or [inertia])
    assert "1 of 5 points (lambda 1.2..1.2)" in flut and "flutter margin" in flut
    assert "(1 - 0.15) x lambda_F 1.145, [limits] flutter_lambda" in flut and "0.9732" in flut
    assert [w for w in problem_warnings(make_problem()) if "warning: no [" not in w] == []  # only keys left out
    proc = run_cli("check", str(PROBLEMS / "paper-ec-0.06365.toml"), cwd=ROOT)
    assert proc.returncode == 0 and "ok" in proc.stdout
    assert "warning: [schedule] 4 of 40 points" in proc.stderr and "Traceback" not in proc.stderr


def test_the_te_le_check_counts_q_margin_in_both_warnings() -> None:
    """lambda (1 + q_margin) past (1 - m) lambda_limit, by hand on the grid 0.1..1.2 (5 points): with
    q_margin 0.1 and lambda_F 1.145 the points 0.925 and 1.2 are past 0.85 x 1.145 / 1.1 = 0.8848."""
    q = make_problem(limits={"flutter_lambda": 1.145, "q_margin": 0.1})
    (flut,) = [w for w in problem_warnings(q) if "flutter margin" in w]
    assert "2 of 5 points (lambda 0.925..1.2)" in flut and "lambda > 0.8848" in flut
    assert "/ (1 + q_margin 0.1)" in flut
    # the count agrees with the exclusion the solve applies
    res = go.solve(q)
    assert int((res.schedule["status"] == "excluded-flutter").sum()) == 2


def test_cli_check_reports_a_broken_file_without_traceback(tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text("[section]\nchord = 1e-300\n")
    proc = run_cli("check", str(f), cwd=ROOT)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert "missing table [schedule]" in proc.stderr and "chord = 1e-300" in proc.stderr


# -- every kind of file: [[surface]] and wing files collect like the te/le files -------------------------------

#: (fault, the text before, the text after) on problems/three-surfaces.toml: one fault in each of four tables
SURFACE_FAULTS = {
    "unknown schedule key": ('objective = "max-lift"', 'objective = "max-lift"\npointz = 3'),
    "missing section key": ("k_h = 2844.0\n", ""),
    "section value": ("chord = 0.3810", "chord = -1.0"),
    "surface deflection": ("deflection_deg = 10.0", "deflection_deg = 120.0"),
    "compare entry": ("between two points\n", "between two points\n[compare]\ngearing = [{le = 0.5, rudder = 1.0}]\n"),
}
#: the same on problems/wing-uniform-aileron-le.toml
WING_FAULTS = {
    "unknown schedule key": ('objective = "max-roll"', 'objective = "max-roll"\npointz = 3'),
    "missing wing key": ("elastic_axis = 0.35 ", "#"),
    "wing value": ("stations = 40", "stations = 0"),
    "surface deflection": ("deflection_deg = 20.0", "deflection_deg = 120.0"),
    "compare entry": ('reference = "aileron"', 'reference = "aileron"\n[compare]\ngearing = [{rudder = 1.0}]'),
}
#: the line each fault alone gives (after the file name), in the contract's order: unknown, missing, values,
#: combinations (written from the messages' definitions, not from a run)
SURFACE_LINES = [
    "[schedule] unknown key 'pointz' (did you mean 'points'?)",
    "[section] missing required key 'k_h'",
    "[section] chord = -1.0: must be a number in [0.01, 100] m",
    "[surface[1]] deflection_deg = 120.0: must be a number in [0.01, 90] deg",
    "[compare] gearing entry 1: rudder = 1.0: not a surface (surfaces: te, le, tab)",
]
WING_LINES = [
    "[schedule] unknown key 'pointz' (did you mean 'points'?)",
    "[wing] missing required key 'elastic_axis'",
    "[wing] stations = 0: must be a whole number >= 1 and <= 500",
    "[surface[1]] deflection_deg = 120.0: must be a number in [0.01, 90] deg",
    "[compare] gearing entry 1 names unknown surfaces rudder (surfaces: aileron, le_out)",
]


def _broken(tmp_path: Path, shipped: str, faults: dict[str, tuple[str, str]], name: str) -> Path:
    text = (PROBLEMS / shipped).read_text()
    for old, new in faults.values():
        assert text.count(old) >= 1, old
        text = text.replace(old, new, 1)
    f = tmp_path / name
    f.write_text(text)
    return f


def _load_errors(path: Path, loader: str) -> go.ProblemError:
    with pytest.raises(go.ProblemError) as info:
        getattr(go, loader)(path)
    err = info.value
    assert str(err) == "\n".join(err.errors)
    assert all(line.startswith(f"{path}: ") for line in err.errors), err.errors
    return err


@pytest.mark.parametrize("shipped, faults, lines, loader, first", [
    ("three-surfaces.toml", SURFACE_FAULTS, SURFACE_LINES, "load_surfaces_problem", ("schedule", "pointz")),
    ("wing-uniform-aileron-le.toml", WING_FAULTS, WING_LINES, "load_wing_problem", ("schedule", "pointz")),
])
def test_every_error_of_a_surface_or_wing_file_at_once(tmp_path: Path, shipped: str,
                                                        faults: dict[str, tuple[str, str]], lines: list[str],
                                                        loader: str, first: tuple[str, str]) -> None:
    """Five independent faults in five tables: every line, in the order unknown -> missing -> values ->
    combinations, each the line the fault gives alone; the first error's table and key."""
    f = _broken(tmp_path, shipped, faults, "all.toml")
    err = _load_errors(f, loader)
    assert [line[len(f"{f}: "):] for line in err.errors] == lines
    assert (err.table, err.key) == first
    for k, (what, fault) in enumerate(faults.items()):
        alone = _broken(tmp_path, shipped, {what: fault}, f"alone-{k}.toml")
        one = _load_errors(alone, loader)
        assert [line[len(f"{alone}: "):] for line in one.errors] == [lines[k]], what


def test_a_failed_surface_table_skips_the_stages_that_need_it(tmp_path: Path) -> None:
    """A bad surface chord fraction: no derivative, limit or scenario line follows from it; a bad [aero]
    skips the surfaces' derivatives but not the surfaces' own keys."""
    text = (PROBLEMS / "three-surfaces.toml").read_text()
    f = tmp_path / "s.toml"
    f.write_text(text.replace("chord_fraction = 0.20", "chord_fraction = 1.5")
                 .replace('\nsource = "thin-airfoil"', '\nsource = "magic"'))
    err = _load_errors(f, "load_surfaces_problem")
    assert len(err.errors) == 2, err.errors
    assert '[aero] source = "magic": must be one of thin-airfoil, table' in err.errors[0]
    assert "[surface[1]] chord_fraction = 1.5: must be a number in [0.01, 1)" in err.errors[1]


def test_cli_check_prints_every_error_of_a_surface_file(tmp_path: Path) -> None:
    f = _broken(tmp_path, "three-surfaces.toml", SURFACE_FAULTS, "bad.toml")
    proc = run_cli("check", str(f), cwd=ROOT)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    positions = [proc.stderr.find(line) for line in SURFACE_LINES]
    assert all(p >= 0 for p in positions) and positions == sorted(positions), proc.stderr


def test_a_refused_key_is_one_line_among_the_others(tmp_path: Path) -> None:
    """A te/le shorthand key in a [[surface]] file is refused once (not again as an unknown key), first as
    before, and the other tables are still read."""
    text = (PROBLEMS / "three-surfaces.toml").read_text()
    f = tmp_path / "r.toml"
    f.write_text(text.replace("chord = 0.3810", "chord = 0.3810\nte_chord_fraction = 0.2", 1)
                 .replace("points = 26", "points = 1", 1))
    err = _load_errors(f, "load_surfaces_problem")
    assert len(err.errors) == 2, err.errors
    assert "[section] 'te_chord_fraction' belongs to the te/le shorthand" in err.errors[0]
    assert "[schedule] points = 1: must be a whole number >= 2" in err.errors[1]
    assert (err.table, err.key) == ("section", "te_chord_fraction")


def test_a_surface_table_takes_the_te_le_limit_ranges_and_sorts_its_unknown_key_first(tmp_path: Path) -> None:
    """A [[surface]] limit is held to the te/le ranges (a 1e-300 deg deflection and a 1e-12 N m torque are no
    motion and no servo, refused with their units); an unknown key in [surface[3]] comes before every value
    error (the contract's order: unknown -> missing -> values), whatever the table label's brackets."""
    text = (PROBLEMS / "three-surfaces.toml").read_text()
    assert text.count("deflection_deg = 10.0") >= 1
    broken = text.replace("deflection_deg = 10.0", "deflection_deg = 1e-300", 1).replace(
        "chord = 0.3810", "chord = -1.0", 1)
    broken += '\n'  # the tab is the third [[surface]]: give it a misspelt key
    k = broken.rfind("[[surface]]")
    broken = broken[:k] + broken[k:].replace("\n", "\ntorque_limit_nm = 1.0\n", 1)
    f = tmp_path / "tiny.toml"
    f.write_text(broken)
    err = _load_errors(f, "load_surfaces_problem")
    lines = [line[len(f"{f}: "):] for line in err.errors]
    assert lines[0].startswith("[surface[3]] unknown key 'torque_limit_nm'"), lines
    assert "[surface[1]] deflection_deg = 1e-300: must be a number in [0.01, 90] deg" in lines
    assert "[section] chord = -1.0: must be a number in [0.01, 100] m" in lines
    g = tmp_path / "torque.toml"
    g.write_text(text.replace("deflection_deg = 10.0", "deflection_deg = 10.0\ntorque_limit_Nm = 1e-12", 1))
    (line,) = _load_errors(g, "load_surfaces_problem").errors
    assert line.endswith("[surface[1]] torque_limit_Nm = 1e-12: must be a number in [1e-06, 10000] N m")


def test_a_bad_reference_is_reported_beside_another_bad_schedule_key(tmp_path: Path) -> None:
    """[schedule] reference naming no surface is its own line even when another [schedule] key is bad."""
    text = (PROBLEMS / "three-surfaces.toml").read_text()
    assert 'reference = "te"' in text and "points = 26" in text
    f = tmp_path / "ref.toml"
    f.write_text(text.replace('reference = "te"', 'reference = "rudder"').replace("points = 26", "points = 1"))
    lines = [line[len(f"{f}: "):] for line in _load_errors(f, "load_surfaces_problem").errors]
    assert len(lines) == 2, lines
    assert lines[0].startswith("[schedule] points = 1: must be a whole number >= 2")
    assert lines[1] == '[schedule] reference = "rudder": must be one of the surfaces (te, le, tab)'


def test_a_bad_wing_reference_is_reported_beside_another_bad_schedule_key(tmp_path: Path) -> None:
    text = (PROBLEMS / "wing-uniform-aileron-le.toml").read_text()
    assert 'reference = "aileron"' in text and "points = 30" in text
    f = tmp_path / "wref.toml"
    f.write_text(text.replace('reference = "aileron"', 'reference = "rudder"').replace("points = 30", "points = 1"))
    lines = [line[len(f"{f}: "):] for line in _load_errors(f, "load_wing_problem").errors]
    assert any(line.startswith("[schedule] points = 1") for line in lines), lines
    assert '[schedule] reference = "rudder": must be one of aileron, le_out' in lines


def test_a_wing_takes_the_angle_ranges_of_the_other_files(tmp_path: Path) -> None:
    """held_deg and the wing's angle limits are [0.01, 90] deg as in te/le and [[surface]] files (1e-300 deg gave
    gains of ~1e-288)."""
    text = (PROBLEMS / "wing-csv-stiffness.toml").read_text()
    assert "held_deg = 10.0" in text and "[limits]" in text
    f = tmp_path / "w.toml"
    f.write_text(text.replace("held_deg = 10.0", "held_deg = 1e-300").replace("[limits]", "[limits]\ntip_twist_deg = 1e-300", 1))
    lines = [line[len(f"{f}: "):] for line in _load_errors(f, "load_wing_problem").errors]
    assert "[limits] tip_twist_deg = 1e-300: must be a number in [0.01, 90] deg" in lines, lines
    assert "[schedule] held_deg = 1e-300: must be a number in [0.01, 90] deg" in lines, lines


@pytest.mark.parametrize("shipped, loader, held_line, limit", [
    ("wing-csv-stiffness.toml", "load_wing_problem", "held_deg = 10.0", 'surface "aileron"\'s deflection_deg = 15'),
    ("three-surfaces.toml", "load_surfaces_problem", None, 'surface "te"\'s deflection_deg = 10'),
])
def test_held_deg_beyond_the_reference_limit_is_refused(tmp_path: Path, shipped: str, loader: str,
                                                        held_line: str | None, limit: str) -> None:
    """held_deg = 30 with the reference limited below it: every point would be infeasible; refused at load as
    te/le's te_deflection_deg beyond [limits] te_deflection_deg is."""
    text = (PROBLEMS / shipped).read_text()
    if held_line is None:  # three-surfaces is max-lift: make it hold the reference
        text = text.replace('objective = "max-lift"', 'objective = "max-control-power"\nheld_deg = 30.0', 1)
    else:
        assert held_line in text
        text = text.replace(held_line, "held_deg = 30.0").replace('"../data/', f'"{PROBLEMS.parent / "data"}/')
    f = tmp_path / "h.toml"
    f.write_text(text)
    lines = [line[len(f"{f}: "):] for line in _load_errors(f, loader).errors]
    assert lines == [f"[schedule] held_deg = 30: must not exceed the reference {limit}"], lines


def test_a_key_in_the_wrong_case_gets_its_name_suggested(tmp_path: Path) -> None:
    text = (PROBLEMS / "wing-uniform-aileron-le.toml").read_text()
    assert "\ngj = " in text
    f = tmp_path / "case.toml"
    f.write_text(text.replace("\ngj = ", "\nGJ = ", 1))
    (line,) = _load_errors(f, "load_wing_problem").errors
    assert line.endswith("[wing] unknown key 'GJ' (did you mean 'gj'?)"), line

"""Operating-system errors and hostile inputs at the shell: one line each, the right exit status, the
other problems of a batch still written, no temporary folder left behind (issue 13 item 13, issue 14
items 1, 3, 5, 6).

Guards against: tracebacks from OSError (file name too long, file-size limit, read-only folder,
``--out`` under a file), a write error stopping the whole batch, a deep TOML stopping a batch in
``peek_name``, ``name = ".."`` reading outside ``--out``, and control characters or huge values
echoed raw to the terminal. Each test runs the command as a user does (``python -m gearing_opt``).
"""

from __future__ import annotations

import errno
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from gearing_opt.shell import batch, output
from gearing_opt.shell.batch import inputs_hash

from ._cli_helpers import ROOT, good_toml, run_cli, write


def _dirs(out: Path) -> list[str]:
    return sorted(p.name for p in out.iterdir() if p.is_dir() and not p.name.startswith("."))


def _hidden(out: Path) -> list[str]:
    return sorted(p.name for p in out.iterdir() if p.name.startswith("."))


def _one_line(stderr: str, *pieces: str) -> str:
    """The single stderr line holding every piece (and no traceback anywhere), apart from the closing
    list of failed files."""
    assert "Traceback" not in stderr, stderr[-3000:]
    lines = [x for x in stderr.splitlines() if all(p in x for p in pieces) and " problem(s) failed: " not in x]
    assert len(lines) == 1, stderr[-3000:]
    return lines[0]


# ---- file names and folders -------------------------------------------------------------------

def test_name_of_250_characters_is_written(tmp_path: Path) -> None:
    """Today the temporary folder name (.tmp-<pid>-<hex>-<name>) passes the 255-byte limit: Errno 36."""
    name = "n" * 250
    write(tmp_path / "src" / "long.toml", good_toml(name, points=5))
    out = tmp_path / "out"
    p = run_cli("batch", str(tmp_path / "src"), "--out", str(out), "--no-figures")
    assert p.returncode == 0, p.stderr[-3000:]
    assert "Traceback" not in p.stderr
    assert _dirs(out) == [name]
    assert (out / name / "schedule.csv").is_file()
    assert _hidden(out) == []


def test_name_longer_than_the_file_system_allows(tmp_path: Path) -> None:
    """A name the folder cannot hold is refused before work, in one line; the other problem is written."""
    write(tmp_path / "src" / "a_long.toml", good_toml("n" * 300, points=5))
    write(tmp_path / "src" / "b_good.toml", good_toml("good", points=5))
    out = tmp_path / "out"
    p = run_cli("batch", str(tmp_path / "src"), "--out", str(out), "--no-figures")
    assert p.returncode == 1
    line = _one_line(p.stderr, "a_long.toml", "300 characters")
    assert "at most 255" in line and "shorter name" in line
    assert _dirs(out) == ["good"]
    assert _hidden(out) == []
    assert ",failed," in (out / "index.csv").read_text()


def test_out_under_a_file_is_a_usage_error(tmp_path: Path) -> None:
    write(tmp_path / "src" / "a.toml", good_toml("a", points=5))
    (tmp_path / "plain").write_text("x")
    for command, target in (("batch", tmp_path / "src"), ("solve", tmp_path / "src" / "a.toml")):
        for out in (tmp_path / "plain", tmp_path / "plain" / "sub"):
            p = run_cli(command, str(target), "--out", str(out), "--no-figures")
            assert p.returncode == 2, (command, out, p.stderr)
            line = _one_line(p.stderr, f"--out {out}")
            assert "folder" in line
    assert (tmp_path / "plain").read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only (mode 555) folder")
def test_read_only_out_is_a_usage_error(tmp_path: Path) -> None:
    write(tmp_path / "src" / "a.toml", good_toml("a", points=5))
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    try:
        p = run_cli("batch", str(tmp_path / "src"), "--out", str(out), "--no-figures")
    finally:
        out.chmod(0o755)
    assert p.returncode == 2
    _one_line(p.stderr, f"--out {out}", "cannot write")


def test_read_only_result_folder_fails_that_problem_only(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    """A write refused by the file system (EROFS here, injected: root ignores mode bits) fails that problem
    in one line; the batch goes on, writes the index and exits 1."""
    src = tmp_path / "src"
    for n in ("a", "b", "c"):
        write(src / f"{n}.toml", good_toml(n, points=5))
    real = output._write_synced

    def refuse_b(path: Path, data: bytes) -> None:
        if path.name == "summary.json" and b'"name": "b"' in data:
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
        real(path, data)

    monkeypatch.setattr(output, "_write_synced", refuse_b)
    from gearing_opt.shell.cli import main

    out = tmp_path / "out"
    assert main(["batch", str(src), "--out", str(out), "--no-figures", "--jobs", "1"]) == 1
    err = capsys.readouterr().err
    line = _one_line(err, "b.toml", "cannot write")
    assert "read-only" in line and str(out / "b") in line
    assert _dirs(out) == ["a", "c"]
    assert _hidden(out) == []
    index = (out / "index.csv").read_text()
    assert index.count(",solved,") == 2 and index.count(",failed,") == 1


def test_file_size_limit_fails_only_the_big_results(tmp_path: Path) -> None:
    """With `ulimit -f` a write ends in EFBIG (today: a traceback from place_files and the rest never
    tried). Big results fail one line each, the small ones around them and the index are written."""
    src = tmp_path / "src"
    for n, points in (("a_big", 400), ("b_small", 5), ("c_big", 400), ("d_small", 5)):
        write(src / f"{n}.toml", good_toml(n, points=points))
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    cmd = (f"ulimit -f 24 && exec {shlex.quote(sys.executable)} -m gearing_opt batch {shlex.quote(str(src))} "
           f"--out {shlex.quote(str(out))} --no-figures --jobs 1")
    p = subprocess.run(["bash", "-c", cmd], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 1, p.stderr[-3000:]
    for n in ("a_big", "c_big"):
        line = _one_line(p.stderr, f"{n}.toml", "cannot write")
        assert "File too large" in line and "ulimit -f" in line
    assert _dirs(out) == ["b_small", "d_small"]
    assert _hidden(out) == [], "a temporary folder survived"
    index = (out / "index.csv").read_text()
    assert index.count(",solved,") == 2 and index.count(",failed,") == 2


def test_index_that_cannot_be_written_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "src"
    write(src / "a.toml", good_toml("a", points=5))
    real = output.write_file_atomic

    def full(path: str | Path, data: bytes) -> None:
        if Path(path).name == "index.csv":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, data)

    monkeypatch.setattr(output, "write_file_atomic", full)
    from gearing_opt.shell.cli import main

    out = tmp_path / "out"
    assert main(["batch", str(src), "--out", str(out), "--no-figures"]) == 1
    line = _one_line(capsys.readouterr().err, "index.csv", "cannot write the index")
    assert "free some disk space" in line
    assert _dirs(out) == ["a"]


def test_symlink_loop_as_problem_file(tmp_path: Path) -> None:
    loop = tmp_path / "loop.toml"
    loop.symlink_to(loop)
    good = write(tmp_path / "good.toml", good_toml("good", points=5))
    for command in ("check", "solve"):
        args = [command, str(loop), str(good)] + (["--out", str(tmp_path / "o"), "--no-figures"]
                                                  if command == "solve" else [])
        p = run_cli(*args)
        assert p.returncode == 1, p.stderr
        line = _one_line(p.stderr, "loop.toml")
        assert "symbolic links" in line
    assert (tmp_path / "o" / "good" / "schedule.csv").is_file()


def test_os_error_at_the_command_boundary_is_one_line(tmp_path: Path) -> None:
    """The last line of defence: an OSError the commands do not expect (here the --timings file in a
    missing folder) is one line naming the file, exit 1."""
    write(tmp_path / "src" / "a.toml", good_toml("a", points=5))
    target = tmp_path / "no" / "such" / "t.json"
    p = run_cli("batch", str(tmp_path / "src"), "--out", str(tmp_path / "o"), "--no-figures", "--timings",
                str(target))
    assert p.returncode == 1
    _one_line(p.stderr, str(target), "No such file or directory")


# ---- hostile files ----------------------------------------------------------------------------

DEEP = "x = " + "[" * 600 + "]" * 600 + "\n"


def test_deep_nesting_in_a_batch(tmp_path: Path) -> None:
    """A 600-deep array: today RecursionError in batch.peek_name and nothing written at all."""
    src = tmp_path / "src"
    write(src / "a_deep.toml", DEEP)
    write(src / "b_good.toml", good_toml("good", points=5))
    out = tmp_path / "out"
    p = run_cli("batch", str(src), "--out", str(out), "--no-figures")
    assert p.returncode == 1
    _one_line(p.stderr, "a_deep.toml")
    assert len(p.stderr) < 2000
    assert _dirs(out) == ["good"]
    assert batch.peek_name(src / "a_deep.toml") == "a_deep"


@pytest.mark.parametrize("command", ["check", "solve"])
def test_deep_nesting_check_and_solve(tmp_path: Path, command: str) -> None:
    deep = write(tmp_path / "deep.toml", DEEP)
    good = write(tmp_path / "good.toml", good_toml("good", points=5))
    extra = ["--out", str(tmp_path / "o"), "--no-figures"] if command == "solve" else []
    p = run_cli(command, str(deep), str(good), *extra)
    assert p.returncode == 1
    _one_line(p.stderr, "deep.toml")
    assert len(p.stderr) < 2000


def test_dotdot_name_with_planted_hash_is_refused(tmp_path: Path) -> None:
    """name = ".." with a matching .inputs-hash one level above --out: today rc 0, "1 up to date"."""
    src = tmp_path / "src"
    evil = write(src / "evil.toml", good_toml("x", points=5).replace('name = "x"', 'name = ".."'))
    write(src / "good.toml", good_toml("good", points=5))
    out = tmp_path / "area" / "out"
    out.mkdir(parents=True)
    planted = out.parent / ".inputs-hash"
    planted.write_bytes(output.hash_record(inputs_hash(evil), False))
    p = run_cli("batch", str(src), "--out", str(out), "--no-figures")
    assert p.returncode == 1
    line = _one_line(p.stderr, "evil.toml")
    assert 'name = ".."' in line and "starting with a letter or digit" in line
    assert "1 solved, 0 up to date, 1 failed" in p.stdout
    assert _dirs(out) == ["good"]
    assert sorted(x.name for x in out.parent.iterdir()) == [".inputs-hash", "out"]


def test_control_characters_and_huge_values_are_escaped(tmp_path: Path) -> None:
    """"\\u001b[2J" in a value clears the terminal when echoed raw; a 100 kB value is echoed in full."""
    esc = write(tmp_path / "esc.toml", good_toml("esc", points=5).replace('"max-lift"', '"\\u001b[2Jmax"'))
    huge = write(tmp_path / "huge.toml", good_toml("huge", points=5).replace('"max-lift"', '"' + "y" * 100_000 + '"'))
    for command in ("check", "solve", "batch"):
        extra = ["--out", str(tmp_path / f"o-{command}"), "--no-figures"] if command != "check" else []
        p = run_cli(command, str(esc), str(huge), *extra)
        assert p.returncode == 1, p.stderr[-2000:]
        assert "\x1b" not in p.stderr and "\x1b" not in p.stdout
        # escaped by the file validation as in a TOML basic string (docs/contract.md, "Validation")
        assert '"\\u001b[2Jmax"' in _one_line(p.stderr, "esc.toml", "objective")
        line = _one_line(p.stderr, "huge.toml")
        # truncated by the file validation (80 characters and an ellipsis) before the terminal's 600-character cut
        assert len(line) <= 700 and re.search(r'objective = "y{20,80}\u2026: must be one of', line), line
        assert len(p.stderr) < 3000


def test_printable_escapes_and_shortens() -> None:
    from gearing_opt.shell.terminal import printable

    assert printable("a\x1b[2Jb\tc\u202ed\x85") == "a\\x1b[2Jb\\x09c\\u202ed\\x85"
    assert printable("ok: é ü 1.5 [deg]") == "ok: é ü 1.5 [deg]"
    long = "head " + "v" * 5000 + " tail: do this"
    short = printable(long)
    assert len(short) <= 650 and short.startswith("head ") and short.endswith(" tail: do this")


def test_scheduler_without_dask_is_a_usage_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """dask is an extra now: --scheduler without it is one line naming the extra, exit 2, before any work."""
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    write(tmp_path / "src" / "a.toml", good_toml("a", points=5))
    from gearing_opt.shell.cli import main

    out = tmp_path / "out"
    assert main(["batch", str(tmp_path / "src"), "--out", str(out), "--scheduler", "tcp://127.0.0.1:8786"]) == 2
    err = capsys.readouterr().err
    line = _one_line(err, "--scheduler")
    assert "pip install 'gearing-opt[dask]'" in line
    assert _dirs(out) == []


def test_broken_pipe_is_silent(tmp_path: Path) -> None:
    """`gearing-opt ... | head`: today BrokenPipeError and a traceback; for every command that prints."""
    good = write(tmp_path / "good.toml", good_toml("good", points=5))
    csv_file = tmp_path / "c.csv"
    csv_file.write_text("alpha_deg,beta_deg,gamma_deg,cl,cm\n" + "".join(
        f"{a},0,0,{0.1 * a},0\n0,{a},0,{0.06 * a},{-0.01 * a}\n0,0,{a},{-0.003 * a},{-0.002 * a}\n"
        for a in (-2, -1, 1, 2)))
    commands = [["--help"], ["check", str(good)], ["derivatives", "--method", "thin-airfoil", "--json"],
                ["calibrate", str(csv_file), "--json"],
                ["solve", str(good), "--out", str(tmp_path / "o"), "--no-figures"]]
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    for args in commands:
        proc = subprocess.Popen([sys.executable, "-m", "gearing_opt", *args], cwd=ROOT, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()  # the reader is gone before anything is printed
        err = proc.stderr.read().decode()
        rc = proc.wait(timeout=120)
        assert "Traceback" not in err and "BrokenPipe" not in err, (args, err[-2000:])
        assert rc in (0, 1), (args, rc)


def test_index_row_from_bytes_matches_written_folder(tmp_path: Path) -> None:
    """The index row is computed from the rendered bytes (no re-reading of the folder): an up-to-date
    rerun, which reads the folder, gives the same index."""
    src = tmp_path / "src"
    write(src / "a.toml", good_toml("a", points=7))
    out = tmp_path / "out"
    assert run_cli("batch", str(src), "--out", str(out), "--no-figures").returncode == 0
    first = (out / "index.csv").read_text()
    assert run_cli("batch", str(src), "--out", str(out), "--no-figures").returncode == 0
    second = (out / "index.csv").read_text()
    assert first.replace(",solved,", ",up-to-date,") == second
    row = first.splitlines()[1].split(",")
    assert row[0] == "a" and row[4] == "0.1" and row[5] == "1.4"

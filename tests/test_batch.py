"""``gearing-opt batch`` end to end, in a subprocess as a user runs it.

Guards against: a bad problem stopping a batch or costing good results, a rerun recomputing what is
up to date (or skipping what changed), a killed run leaving a partial result folder, outputs that
differ between identical runs (contract: same input, same CSV bytes), a Dask run that differs from
a local one, and two problems silently writing the same folder.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from gearing_opt.shell.batch import discover, inputs_hash

from ._cli_helpers import ROOT, good_toml, run_cli, write

RESULT_FILES = ("schedule.csv", "baselines.csv", "summary.json", "report.md", ".inputs-hash")


def _problems(folder: Path, n: int, points: int = 7) -> list[Path]:
    return [write(folder / f"p{i:02d}.toml", good_toml(f"p{i:02d}", e_over_c=-0.08 + 0.01 * i, points=points))
            for i in range(n)]


def _complete(folder: Path) -> bool:
    return all((folder / f).is_file() for f in RESULT_FILES)


def _result_dirs(out: Path) -> list[Path]:
    return sorted(p for p in out.iterdir() if p.is_dir() and not p.name.startswith("."))


def test_good_and_bad_files(tmp_path: Path) -> None:
    src = tmp_path / "problems"
    _problems(src, 3)
    write(src / "sub" / "bad_key.toml", good_toml("bad_key").replace("k_h =", "kh ="))
    write(src / "zz_not_toml.toml", "this is = = not toml")
    out = tmp_path / "out"
    p = run_cli("batch", str(src), "--out", str(out), "--jobs", "2", "--no-figures")
    assert p.returncode == 1, p.stderr
    assert [d.name for d in _result_dirs(out)] == ["p00", "p01", "p02"]
    assert all(_complete(d) for d in _result_dirs(out))
    assert "bad_key.toml: [section] unknown key 'kh'" in p.stderr
    assert "zz_not_toml.toml: not valid TOML" in p.stderr
    assert "Traceback" not in p.stderr
    index = (out / "index.csv").read_text().splitlines()
    assert len(index) == 1 + 5
    assert sum(",failed," in line for line in index) == 2
    assert (out / "index.md").read_text().count("[p0") == 3


def test_a_file_with_two_errors_prints_each_on_its_own_line(tmp_path: Path) -> None:
    """batch prints every error of a bad file one line each, as ``check`` does (not one line with the
    newline escaped)."""
    src = tmp_path / "problems"
    _problems(src, 1)
    bad = write(src / "two.toml", good_toml("two").replace("k_h =", "kh =").replace("points = 9", "points = 1"))
    p = run_cli("batch", str(src), "--out", str(tmp_path / "out"), "--no-figures")
    assert p.returncode == 1 and "Traceback" not in p.stderr
    lines = p.stderr.splitlines()
    assert any(line.startswith(f"{bad}: [section] unknown key 'kh'") for line in lines), p.stderr
    assert any(line.startswith(f"{bad}: [schedule] points = 1") for line in lines), p.stderr
    assert "\\n" not in p.stderr


def test_rerun_skips_up_to_date(tmp_path: Path) -> None:
    src = tmp_path / "problems"
    files = _problems(src, 3)
    out = tmp_path / "out"
    assert run_cli("batch", str(src), "--out", str(out), "--no-figures").returncode == 0
    stamp = {d.name: (d / "schedule.csv").stat().st_mtime_ns for d in _result_dirs(out)}
    p = run_cli("batch", str(src), "--out", str(out), "--no-figures")
    assert p.returncode == 0
    assert "0 solved, 3 up to date" in p.stdout
    assert {d.name: (d / "schedule.csv").stat().st_mtime_ns for d in _result_dirs(out)} == stamp
    # a changed file is recomputed, the others are not
    files[1].write_text(files[1].read_text().replace("points = 7", "points = 8"))
    p = run_cli("batch", str(src), "--out", str(out), "--no-figures")
    assert "1 solved, 2 up to date" in p.stdout
    assert len((out / "p01" / "schedule.csv").read_text().splitlines()) == 1 + 8
    # asking for figures where there were none recomputes; --force recomputes everything
    assert "3 solved" in run_cli("batch", str(src), "--out", str(out)).stdout
    assert "3 up to date" in run_cli("batch", str(src), "--out", str(out), "--no-figures").stdout
    assert "3 solved" in run_cli("batch", str(src), "--out", str(out), "--force", "--no-figures").stdout


def test_hash_follows_table_file(tmp_path: Path) -> None:
    """The up-to-date hash covers the bytes of the [aero] table the problem names."""
    f = write(tmp_path / "t.toml", good_toml("t").replace('[aero]\n', '[aero]\ntable = "t.csv"\n'))
    (tmp_path / "t.csv").write_text("a\n1\n")
    h1 = inputs_hash(f)
    (tmp_path / "t.csv").write_text("a\n2\n")
    assert inputs_hash(f) != h1


def test_same_name_twice(tmp_path: Path) -> None:
    src = tmp_path / "problems"
    write(src / "a.toml", good_toml("same"))
    write(src / "b.toml", good_toml("same"))
    out = tmp_path / "out"
    p = run_cli("batch", str(src), "--out", str(out), "--no-figures")
    assert p.returncode == 1
    line = [x for x in p.stderr.splitlines() if "b.toml" in x][0]
    assert "a.toml" in line and '"same"' in line
    assert [d.name for d in _result_dirs(out)] == ["same"]


@pytest.mark.parametrize("command", ["batch", "solve"])
def test_bad_file_does_not_claim_a_name(tmp_path: Path, command: str) -> None:
    """A file that fails to load is reported with its own error and costs no good file its name
    (here the bad one sorts first and both would be called "paper-ec-0")."""
    src = tmp_path / "problems"
    src.mkdir()
    text = (ROOT / "problems" / "paper-ec-0.toml").read_text()
    assert "\nk_h = " in text
    (src / "good.toml").write_text(text)
    (src / "a_bad.toml").write_text(text.replace("\nk_h = ", "\nk_hh = "))
    out = tmp_path / "out"
    args = [str(src)] if command == "batch" else [str(src / "a_bad.toml"), str(src / "good.toml")]
    p = run_cli(command, *args, "--out", str(out), "--no-figures")
    assert p.returncode == 1, p.stderr
    assert "already used" not in p.stderr
    assert "a_bad.toml: [section] unknown key 'k_hh' (did you mean 'k_h'?)" in p.stderr
    assert "Traceback" not in p.stderr
    assert [d.name for d in _result_dirs(out)] == ["paper-ec-0"]
    assert _complete(out / "paper-ec-0")
    assert "1 solved" in p.stdout and "1 failed" in p.stdout
    if command == "batch":
        index = (out / "index.csv").read_text()
        assert ",solved," in index and ",failed," in index
        # the rerun skips the good result and still reports the bad file
        p = run_cli(command, *args, "--out", str(out), "--no-figures")
        assert p.returncode == 1 and "0 solved, 1 up to date, 1 failed" in p.stdout, p.stdout + p.stderr


def test_two_good_files_same_name_one_bad(tmp_path: Path) -> None:
    """Of several files with one name, the first that loads claims it; a later good one is refused."""
    src = tmp_path / "problems"
    write(src / "a.toml", good_toml("same").replace("k_h =", "kh ="))
    write(src / "b.toml", good_toml("same"))
    write(src / "c.toml", good_toml("same"))
    out = tmp_path / "out"
    p = run_cli("batch", str(src), "--out", str(out), "--no-figures", "--jobs", "2")
    assert p.returncode == 1
    assert "a.toml: [section] unknown key 'kh'" in p.stderr
    line = [x for x in p.stderr.splitlines() if x.startswith(str(src / "c.toml"))][0]
    assert f'problem name "same" is already used by {src / "b.toml"}' in line
    assert [d.name for d in _result_dirs(out)] == ["same"]
    assert "1 solved" in p.stdout and "2 failed" in p.stdout


def test_discovery_is_sorted(tmp_path: Path) -> None:
    for n in ("b.toml", "a.toml", "sub/c.toml", ".hidden/d.toml", "notes.txt"):
        write(tmp_path / n, "")
    assert [p.relative_to(tmp_path).as_posix() for p in discover([tmp_path])] == ["a.toml", "b.toml", "sub/c.toml"]


def test_byte_identical_csvs(tmp_path: Path) -> None:
    src = tmp_path / "problems"
    _problems(src, 2)
    for run in ("one", "two"):
        assert run_cli("batch", str(src), "--out", str(tmp_path / run), "--jobs", "2").returncode == 0
    for name in ("p00", "p01"):
        for f in ("schedule.csv", "baselines.csv", "report.md", "figures/lift_effectiveness.png"):
            assert (tmp_path / "one" / name / f).read_bytes() == (tmp_path / "two" / name / f).read_bytes(), f


@pytest.mark.slow
@pytest.mark.parametrize("jobs", ["1", "2"])
def test_killed_run_leaves_no_partial_folder(tmp_path: Path, jobs: str) -> None:
    src = tmp_path / "problems"
    _problems(src, 5, points=15)  # with figures: each takes long enough to be killed amid the run
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "gearing_opt", "batch", str(src), "--out", str(out), "--jobs", jobs],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if out.is_dir() and _result_dirs(out):
                break
            time.sleep(0.01)
        else:
            pytest.fail("no result appeared")
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    done = _result_dirs(out)
    assert 1 <= len(done) < 5
    assert all(_complete(d) for d in done), "a visible result folder is incomplete"
    if jobs != "1":
        time.sleep(1.0)  # orphaned workers notice their parent is gone within 0.5 s
    p = run_cli("batch", str(src), "--out", str(out), "--jobs", jobs)
    assert p.returncode == 0, p.stderr
    assert f"{len(done)} up to date" in p.stdout
    assert sorted(x.name for x in out.iterdir() if x.name.startswith(".")) == [], "stale temporaries survive"
    assert len(_result_dirs(out)) == 5


@pytest.mark.slow  # distributed retries until the batch's connect timeout (DASK_CONNECT_TIMEOUT_S)
def test_dask_bad_address_is_usage_error(tmp_path: Path) -> None:
    from gearing_opt.shell.batch import DASK_CONNECT_TIMEOUT_S

    src = tmp_path / "problems"
    _problems(src, 1)
    t0 = time.monotonic()
    p = run_cli("batch", str(src), "--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:1", timeout=120)
    assert p.returncode == 2
    assert "cannot connect" in p.stderr and "Traceback" not in p.stderr
    assert time.monotonic() - t0 < DASK_CONNECT_TIMEOUT_S + 30  # a typo is not waited on for long


def fake_task(task: Any) -> Any:
    """A stand-in for batch.run_task (module level, so it pickles to the workers): 200 kB of result."""
    from gearing_opt.shell.batch import Outcome

    return Outcome(task.file, Path(task.file).stem, True, files={"big": b"x" * 200_000})


def test_outcomes_are_not_kept_until_the_pool_closes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 13 item 11: the parent held every rendered result until the pool closed (RSS 137 -> 330 MiB
    from 100 to 1000 problems with figures). Now at most 2 x jobs are in flight and each outcome is
    dropped once handed on: count the outcomes still alive while the batch is consumed."""
    import gc
    import weakref

    from gearing_opt.shell import batch

    monkeypatch.setattr(batch, "run_task", fake_task)
    tasks = [batch.Task(file=str(tmp_path / f"p{i}.toml"), figures=False) for i in range(24)]
    alive: list[weakref.ref[batch.Outcome]] = []
    most = 0
    for _task, outcome in batch._run_local(tasks, 2):
        assert outcome.ok and outcome.files is not None, outcome.message
        alive.append(weakref.ref(outcome))
        del outcome, _task
        gc.collect()
        most = max(most, sum(r() is not None for r in alive))
    assert len(alive) == 24
    assert most <= 1, f"{most} outcomes alive at once"


def test_auto_jobs() -> None:
    """--jobs auto: in this process below 2 x AUTO_PROBLEMS_PER_JOB problems (the pool costs more than
    a second core saves, issue 13 item 8), never more workers than usable CPUs or problems."""
    from gearing_opt.shell.batch import AUTO_PROBLEMS_PER_JOB, resolve_jobs, usable_cpus

    assert resolve_jobs("auto", 1) == 1
    assert resolve_jobs("auto", 2 * AUTO_PROBLEMS_PER_JOB - 1) == 1
    assert resolve_jobs("auto", 1000) == usable_cpus()
    assert resolve_jobs(4, 2) == 2
    assert resolve_jobs(3, 100) == 3
    with pytest.raises(ValueError, match="'auto'"):
        resolve_jobs("many", 10)


@pytest.mark.slow
def test_dask_workers_in_another_folder_equal_a_local_run(tmp_path: Path) -> None:
    """One Dask cluster (2 worker processes, 1 thread each) checks two things. The CSV and report bytes equal a
    local run's (the swept wing differed in the last digits on a worker, OMP_NUM_THREADS=1, until the wing solve
    took 1 thread). Issue 13 item 10: with relative paths every problem failed ("cannot read the file") because
    each worker opened it relative to its own folder; the workers here run in an empty folder elsewhere and the
    problems (one naming a lift table through '../data') are given relative to the batch's folder."""
    pytest.importorskip("distributed")
    work = tmp_path / "user"
    src = work / "problems"
    _problems(src, 3)
    swept = "wing-tapered-swept-5-surfaces"
    write(src / f"{swept}.toml", (ROOT / "problems" / f"{swept}.toml").read_text())
    table_text = (ROOT / "problems" / "nonlinear-table.toml").read_text()
    write(src / "table.toml", table_text.replace("points = ", "points = 3 #"))
    (work / "data").mkdir()
    (work / "data" / "naca0012-le15-te20-re3e5.csv").write_bytes(
        (ROOT / "data" / "naca0012-le15-te20-re3e5.csv").read_bytes())
    elsewhere = tmp_path / "workers"
    elsewhere.mkdir()
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")  # the workers import gearing_opt from the tree
    script = ("import sys, time\nfrom distributed import LocalCluster\n"
              "c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)\n"
              "print(c.scheduler_address, flush=True)\nsys.stdin.read()\nc.close()\n")
    cluster = subprocess.Popen([sys.executable, "-c", script], cwd=elsewhere, env=env, stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        local = run_cli("batch", "problems", "--out", "local", "--no-figures", "--jobs", "1", cwd=work)
        assert cluster.stdout is not None
        address = cluster.stdout.readline().strip()
        assert address.startswith("tcp://"), address
        p = run_cli("batch", "problems", "--out", "out", "--no-figures", "--scheduler", address, cwd=work)
    finally:
        assert cluster.stdin is not None
        cluster.stdin.close()
        cluster.wait(timeout=60)
    assert p.returncode == 0, p.stderr[-3000:]
    assert local.returncode == 0, local.stderr[-3000:]
    assert sorted(d.name for d in _result_dirs(work / "out")) == ["nonlinear-table", "p00", "p01", "p02", swept]
    for name in ("nonlinear-table", "p00", "p01", "p02", swept):
        for f in ("schedule.csv", "baselines.csv", "report.md"):
            assert (work / "out" / name / f).read_bytes() == (work / "local" / name / f).read_bytes(), (name, f)
    assert list(elsewhere.rglob("*.csv")) == [], "the workers wrote into their own folder"


def test_a_wing_that_does_not_diverge_leaves_its_lambda_cells_blank(tmp_path: Path) -> None:
    """A wing row has no lambda cells (they are lambda = q S c / k_alpha, section rows only); a wing without
    divergence (elastic axis ahead of the aerodynamic centre) writes q_divergence_Pa = inf and still gives its
    grid in Pa and the point counts."""
    import csv as csv_module
    import math

    import gearing_opt as go
    from gearing_opt.wing.analysis import divergence_pressure

    src = tmp_path / "src"
    src.mkdir()
    text = (ROOT / "problems" / "wing-uniform-aileron-le.toml").read_text()
    assert "elastic_axis = 0.35" in text
    (src / "wing.toml").write_text(text.replace("elastic_axis = 0.35", "elastic_axis = 0.2"))
    assert math.isinf(divergence_pressure(go.load(src / "wing.toml")))
    out = tmp_path / "out"
    p = run_cli("batch", str(src), "--out", str(out), "--no-figures")
    assert p.returncode == 0, p.stderr
    (row,) = list(csv_module.DictReader((out / "index.csv").open()))
    assert row["lambda_min"] == row["lambda_max"] == row["lambda_reversal_r0"] == ""
    assert row["q_divergence_Pa"] == "inf" and float(row["q_max_Pa"]) == 6500.0
    assert int(row["points"]) > 0


def test_a_wing_whose_reference_never_reverses_writes_inf(tmp_path: Path) -> None:
    """q_reversal_r0_Pa is ``inf`` where the reference alone does not reverse (the contract's "inf if none"),
    not empty: the LE surface as the reference of the uniform wing."""
    import csv as csv_module
    import json

    src = tmp_path / "src"
    src.mkdir()
    text = (ROOT / "problems" / "wing-uniform-aileron-le.toml").read_text()
    assert 'reference = "aileron"' in text
    (src / "wing.toml").write_text(text.replace('reference = "aileron"', 'reference = "le_out"'))
    out = tmp_path / "out"
    assert run_cli("batch", str(src), "--out", str(out), "--no-figures").returncode == 0
    summary = json.loads(next(out.glob("*/summary.json")).read_text())
    assert summary["baselines"]["le_out alone"]["roll_reversal_pressure_Pa"] == "inf"
    (row,) = list(csv_module.DictReader((out / "index.csv").open()))
    assert row["q_reversal_r0_Pa"] == "inf" and float(row["q_max_Pa"]) > 0 and row["lambda_reversal_r0"] == ""

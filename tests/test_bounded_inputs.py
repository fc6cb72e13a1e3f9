"""Work bounded before it starts (issue 21, part 3): sizes, devices and faults of every kind of input file.

For each kind of file (te/le section, ``[[surface]]`` section, wing; the lift table, the stiffness CSV, the
calibration CSV and the problem file itself) and for each size key, hypothesis draws sizes from 1 to 10^7 and
devices, FIFOs, sockets, ``/proc`` files, oversized, non-UTF-8 and password-like files. What must hold:

- ``check`` (the loader ``go.load``) never takes more than a few seconds or 300 MB on any of them (before: 2,000
  ``[[surface]]`` tables took 3.4 GB, a wing with 10^5 points 2.9 GB, ``/dev/zero`` all the memory, a FIFO hung);
- a refusal is one line naming the file and the key, with no exception name and no line of a named file;
- an accepted file is within every maximum that docs/contract.md's "Limits" table states (read from the doc,
  not from the code), so ``check`` accepts only what the documented bounds allow.

Short by default (``GEARING_OPT_FUZZ_EXAMPLES`` = 8 examples a test, fixed seed); set it for a long search.
"""

from __future__ import annotations

import copy
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import gearing_opt as go  # noqa: E402

from .test_fuzz import dumps  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
EXAMPLES = int(os.environ.get("GEARING_OPT_FUZZ_EXAMPLES", "8"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize="GEARING_OPT_FUZZ_EXAMPLES" not in os.environ,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
#: what loading (``check``) may cost on any input: far below the sizes the fuzzer found (GB, minutes)
LOAD_SECONDS, LOAD_BYTES = 20.0, 300e6
SECRET = "secret-token-4b1d"  # a line no message may quote


def _doc_maxima() -> dict[str, int]:
    """The "Limits" table of docs/contract.md: the first backticked name of each row -> its maximum."""
    text = (ROOT / "docs" / "contract.md").read_text()
    section = text[text.index("### Limits"):]
    out: dict[str, int] = {}
    for line in section.splitlines():
        m = re.match(r"\|\s*(.+?)\s*\|\s*(\d+)\s*\|$", line)
        if m:
            names = re.findall(r"`([^`]+)`", m.group(1))
            label = names[0] if names else m.group(1).split(" (")[0]
            out[label] = int(m.group(2))
    return out


DOC = _doc_maxima()
for _name in ("paper-ec-m0.08595.toml", "three-surfaces.toml", "wing-csv-stiffness.toml", "nonlinear-table.toml"):
    go.load(PROBLEMS / _name)  # the loaders' lazy imports done here, not in a metered child


def test_the_limits_table_lists_every_size_key() -> None:
    """Guards the parser: each size key the issue names has a row."""
    for key in ("[schedule] points", "[[surface]]", "[schedule] scenarios", "[compare] gearing", "[wing] stations",
                "[wing] chordwise_panels", "name"):
        assert key in DOC, (key, DOC)


# ---- loading under a clock and a memory meter ---------------------------------------------------

def _peak_rss_kb() -> int:
    """This process's resident-set high-water mark [kB] (VmHWM)."""
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmHWM"))


def _load(path: Path) -> tuple[Any, str | None, float, float]:
    """(problem or None, the refusal or None, seconds, peak bytes) of ``go.load``, measured in a forked child:
    its resident memory's high-water mark reset at the start (``/proc/self/clear_refs``), so the peak is what
    loading adds, C allocations included (tracemalloc, the earlier meter, made loading 8x slower); a child
    still loading after :data:`LOAD_SECONDS` is killed by its alarm and fails the test instead of blocking it.
    An accepted file is loaded again here for the caller (not metered)."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: measure, report as JSON, exit without running pytest's teardown
        try:
            os.close(r)
            signal.signal(signal.SIGALRM, signal.SIG_DFL)
            signal.alarm(int(LOAD_SECONDS) + 1)
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")
            base, t0 = _peak_rss_kb(), time.perf_counter()
            try:
                go.load(path)
                refusal = None
            except go.ProblemError as exc:
                refusal = str(exc)
            seconds = time.perf_counter() - t0
            os.write(w, json.dumps([refusal, seconds, 1024.0 * (_peak_rss_kb() - base)]).encode())
        finally:
            os._exit(0)
    os.close(w)
    with os.fdopen(r, "rb") as f:
        data = f.read()
    os.waitpid(pid, 0)
    if not data:
        pytest.fail(f"loading {path.name} took more than {LOAD_SECONDS} s (or its process died)")
    refusal, seconds, peak = json.loads(data)
    return (go.load(path) if refusal is None else None), refusal, seconds, peak


def _one_line_refusal(msg: str, file: Path, key: str) -> None:
    first = msg.splitlines()[0]
    assert str(file) in first and key in first, (key, msg)
    assert not re.search(r"\b[A-Z][a-z]+(Error|Exception)\b", msg), msg  # no exception name
    assert SECRET not in msg and "root:x:0" not in msg and "PATH=" not in msg, msg


# ---- the size of every key ------------------------------------------------------------------------

def _sized(kind: str, key: str, n: int) -> dict[str, Any]:
    """A shipped file of ``kind`` with the size ``key`` set to ``n`` (lists of at most 60,000 entries: more
    only makes the file larger than a problem file may be); ``lattice``: n panels, 64 chordwise."""
    if key in ("surfaces", "gearings", "scenarios"):
        n = min(n, 60_000)
    name = {"section": "paper-ec-m0.08595.toml", "surface": "three-surfaces.toml",
            "wing": "wing-csv-stiffness.toml"}[kind]
    data = tomllib.loads((PROBLEMS / name).read_text())
    if kind == "wing":
        data["wing"]["stiffness_csv"] = str(ROOT / "data" / "wing-stiffness-tapered-box.csv")
    if key == "points":
        data["schedule"]["points"] = n
    elif key == "surfaces":
        base = data["surface"]
        data["surface"] = [dict(copy.deepcopy(base[k % len(base)]), name=f"s{k}") for k in range(n)]
        data["schedule"]["reference"] = "s0"
        data["schedule"].pop("held_deg", None)
    elif key == "gearings":
        names = [s["name"] for s in data.get("surface", [])]
        other = next((s for s in names if s != data["schedule"].get("reference", names[0] if names else "")), None)
        data["compare"] = {"gearing": [({other: 0.001 * k} if other else 0.001 * k) for k in range(n)]}
    elif key == "scenarios":
        data["schedule"]["objective"] = "robust-max-lift"
        extra = {"source": "paper-numerical"} if kind == "section" else {"cm_alpha": 0.0}
        data["schedule"]["scenarios"] = [dict(extra, name=f"s{k}") for k in range(n)]
    elif key == "stations":
        data["wing"]["stations"] = n
    elif key == "chordwise_panels":
        data["wing"]["aerodynamics"] = "vlm"
        data["wing"]["chordwise_panels"] = n
    elif key == "lattice":
        data["wing"].update(aerodynamics="vlm", chordwise_panels=64, stations=n // 64)
    elif key == "name":
        data["name"] = "n" * n
    return data


#: the key a refusal of each size names, and the doc row that bounds it
_KEY = {"points": ("points", "[schedule] points"), "surfaces": ("surface", "[[surface]]"),
        "gearings": ("gearing", "[compare] gearing"), "scenarios": ("scenarios", "[schedule] scenarios"),
        "stations": ("stations", "[wing] stations"), "chordwise_panels": ("panels", "[wing] chordwise_panels"),
        "name": ("name", "name")}
_CASES = [("section", k) for k in ("points", "gearings", "scenarios", "name")] + \
         [("surface", k) for k in ("points", "surfaces", "gearings", "scenarios", "name")] + \
         [("wing", k) for k in ("points", "surfaces", "gearings", "stations", "chordwise_panels", "name")]
sizes = st.one_of(st.integers(1, 100), st.integers(100, 10_000), st.integers(10_000, 10_000_000),
                  st.sampled_from([32, 33, 64, 65, 100, 101, 255, 256, 500, 501, 2000, 20_000, 100_000, 100_001]))


def _size_of(problem: Any, kind: str, key: str) -> int:
    """The size of ``key`` in a loaded problem (from the problem, not the file)."""
    if key == "points":
        return len(problem.lambdas() if kind == "section" else (problem.lambdas if kind == "surface" else problem.q))
    if key == "surfaces":
        return len(problem.surfaces if kind == "surface" else problem.model.surfaces)
    if key == "gearings":
        return len(problem.compare.gearing if kind == "section" else problem.compare)
    if key == "scenarios":
        return len(problem.schedule.scenarios) + 1 if kind == "section" else len(problem.scenarios)
    if key == "stations":
        return int(problem.model.stations)
    if key == "chordwise_panels":
        return int(problem.model.chordwise_panels)
    return len(problem.name)


@pytest.mark.parametrize("kind,key", _CASES, ids=[f"{k}-{s}" for k, s in _CASES])
@FUZZ
@given(n=sizes)
def test_no_size_is_loaded_past_its_bound(tmp_path: Path, kind: str, key: str, n: int) -> None:
    """Any size of any key: refused in one line naming the key, or loaded within the documented maximum;
    loading itself stays small either way."""
    f = tmp_path / f"{kind}-{key}.toml"
    f.write_text(dumps(_sized(kind, key, n)))
    problem, refusal, seconds, peak = _load(f)
    assert seconds < LOAD_SECONDS and peak < LOAD_BYTES, (n, seconds, peak)
    named, row = _KEY[key]
    if problem is None:
        assert refusal is not None
        if n > DOC[row] and "bytes an input file may have" not in refusal:  # (a file too large: its own row)
            _one_line_refusal(refusal, f, named)  # past the documented maximum: this key is what it names
        return
    assert _size_of(problem, kind, key) <= DOC[row], (kind, key, n)


@pytest.mark.parametrize("kind,key,n,named", [
    ("surface", "points", 20_000, "points"), ("section", "points", 20_000, "points"),
    ("wing", "points", 100_000, "points"), ("wing", "stations", 300, "stations"),
    ("wing", "lattice", 64 * 300, "chordwise_panels")])
def test_the_work_estimate_refuses_what_would_take_minutes(tmp_path: Path, kind: str, key: str, n: int,
                                                           named: str) -> None:
    """The sizes the fuzzer ran for minutes or gigabytes (each within its own maximum): refused by the one
    estimate, naming the key and stating the estimate above the 60 s / 2 GB bound."""
    f = tmp_path / "big.toml"
    f.write_text(dumps(_sized(kind, key, n)))
    problem, refusal, seconds, _ = _load(f)
    assert problem is None and refusal is not None and seconds < LOAD_SECONDS
    _one_line_refusal(refusal, f, f"{named} = ")
    assert re.search(r"estimated at [\d.e+]+ s and [\d.e+]+ GB, more than the 60 s and 2 GB", refusal), refusal


def test_a_2000_point_te_le_schedule_still_runs(tmp_path: Path) -> None:
    """The maxima are generous for real use: a 2,000-point schedule with the deflection rate solves, and its
    deflections stay within the file's limits (the paper problem's +/-10 deg TE, +/-20 deg LE)."""
    f = tmp_path / "p.toml"
    f.write_text(dumps(_sized("section", "points", 2000)))
    problem = go.load(f)
    sol = go.solve(problem)
    df = sol.schedule
    ok = df[df["status"] == "optimal"]
    assert len(df) == 2000 and len(ok) > 1000
    lim = problem.limits
    assert (ok["beta_deg"].abs() <= 10.0 * (1 + 1e-6)).all() and lim.te_deflection is not None
    assert (ok["gamma_deg"].abs() <= 20.0 * (1 + 1e-6)).all()


# ---- files that are not tables ----------------------------------------------------------------------

@pytest.fixture
def odd_files(tmp_path: Path) -> Iterator[dict[str, Path]]:
    """Paths that must never be read as a table: devices, a FIFO, a socket, /proc, a folder, an oversized
    (sparse) file, a non-UTF-8 file, a password-like file, a link to /dev/zero."""
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    sock_path = tmp_path / "sock.csv"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.bind(str(sock_path))
    big = tmp_path / "big.csv"
    with open(big, "wb") as fh:
        fh.truncate(11_000_000)  # past the 10 MB limit; sparse, so nothing is written
    latin = tmp_path / "latin.csv"
    latin.write_bytes(b"y_over_semi_span,gj,ei\n0,\xe9,1\n")
    secret = tmp_path / "passwd.csv"
    secret.write_text(f"{SECRET}:x:0:0:root:/root:/bin/bash\n{SECRET}2:x:1:1\n")
    link = tmp_path / "zero-link.csv"
    link.symlink_to("/dev/zero")
    (tmp_path / "folder.csv").mkdir()
    yield {"zero": Path("/dev/zero"), "urandom": Path("/dev/urandom"), "fifo": fifo, "socket": sock_path,
           "environ": Path("/proc/self/environ"), "folder": tmp_path / "folder.csv", "big": big, "latin": latin,
           "secret": secret, "link": link, "nul": Path(str(tmp_path / "a\0b.csv"))}
    sock.close()


def _with_table(kind: str, target: Path) -> dict[str, Any]:
    if kind == "lift table":
        data = tomllib.loads((PROBLEMS / "nonlinear-table.toml").read_text())
        data["aero"]["table"] = str(target)
    else:
        data = tomllib.loads((PROBLEMS / "wing-csv-stiffness.toml").read_text())
        data["wing"]["stiffness_csv"] = str(target)
    return data


ODD = ["zero", "urandom", "fifo", "socket", "environ", "folder", "big", "latin", "secret", "link", "nul"]


@pytest.mark.parametrize("kind", ["lift table", "stiffness csv"])
@pytest.mark.parametrize("which", ODD)
def test_a_table_that_is_not_a_table_file_is_one_line(tmp_path: Path, odd_files: dict[str, Path], kind: str,
                                                      which: str) -> None:
    f = tmp_path / "p.toml"
    target = odd_files[which]
    data = _with_table(kind, target)
    if which == "nul":  # TOML cannot hold a raw NUL: the escape
        text = dumps(_with_table(kind, Path("PLACEHOLDER"))).replace("PLACEHOLDER", str(target).replace("\0", "\\u0000"))
    else:
        text = dumps(data)
    f.write_text(text)
    problem, refusal, seconds, peak = _load(f)
    assert problem is None and refusal is not None, which
    assert seconds < 5.0 and peak < 50e6, (which, seconds, peak)
    key = "[aero] table" if kind == "lift table" else "[wing] stiffness_csv"
    assert len(refusal.splitlines()) == 1
    _one_line_refusal(refusal, f, key)
    cause = {"zero": "/dev", "urandom": "/dev", "fifo": "FIFO", "socket": "socket", "environ": "/proc",
             "folder": "folder", "big": "bytes", "latin": "UTF-8", "secret": "not a header", "link": "/dev",
             "nul": "NUL byte"}[which]
    if not (kind == "lift table" and which == "secret"):  # a lift table names its missing columns instead
        assert cause in refusal, refusal


@pytest.mark.parametrize("which", ODD)
def test_a_problem_file_or_calibration_csv_that_is_not_a_file_is_one_line(odd_files: dict[str, Path],
                                                                           which: str) -> None:
    """The problem file itself and a calibration CSV go through the same reader."""
    from gearing_opt.aero.calibrate import read_calibration_csv

    target = odd_files[which]
    problem, refusal, seconds, _ = _load(target)
    assert problem is None and refusal is not None and seconds < 5.0, which
    assert len(refusal.splitlines()) == 1 and SECRET not in refusal and "Error" not in refusal, refusal
    with pytest.raises(ValueError) as info:
        read_calibration_csv(target)
    msg = str(info.value)
    assert len(msg.splitlines()) == 1 and SECRET not in msg and "PATH=" not in msg, msg


@FUZZ
@given(header=st.lists(st.text(min_size=0, max_size=30), min_size=1, max_size=6))
def test_a_stiffness_csv_message_quotes_only_column_names(tmp_path: Path, header: list[str]) -> None:
    """Whatever the first line of a stiffness CSV is, the message quotes it only when it is a list of
    column names (letters, digits, '_', ...), never another line."""
    csv_file = tmp_path / "s.csv"
    first = ",".join(h.replace("\n", " ").replace("\r", " ") for h in header)
    csv_file.write_text(f"{first}\n{SECRET},1,2\n", encoding="utf-8")
    f = tmp_path / "p.toml"
    f.write_text(dumps(_with_table("stiffness csv", csv_file)))
    problem, refusal, _, _ = _load(f)
    if problem is not None:  # a header with the three columns and a data row that parses: fine
        return
    assert refusal is not None and SECRET not in refusal and len(refusal.splitlines()) == 1
    shown = re.search(r"the file has columns (.*)$", refusal)
    if shown:
        assert all(re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.()/ -]*", c) for c in shown.group(1).split(", ")), refusal


# ---- batch, closed stdout, tiny rates ---------------------------------------------------------------

def _cli(*args: str, shell_tail: str = "") -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    cmd = " ".join([f'"{sys.executable}"', "-m", "gearing_opt", *(f"'{a}'" for a in args)]) + shell_tail
    return subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, env=env, timeout=300)


def test_a_batch_names_every_path_it_skips(tmp_path: Path) -> None:
    """A symbolic-link loop, a folder named x.toml and a FIFO named y.toml: each named on stderr, counted as
    failed and in the index; the good file is solved (exit 1)."""
    src = tmp_path / "src"
    src.mkdir()
    (src / "good.toml").write_text((PROBLEMS / "paper-ec-0.toml").read_text())
    (src / "loop.toml").symlink_to(src / "loop.toml")
    (src / "x.toml").mkdir()
    os.mkfifo(src / "y.toml")
    p = _cli("batch", str(src), "--out", str(tmp_path / "out"), "--no-figures")
    assert p.returncode == 1, p.stderr
    for name, cause in (("loop.toml", "symbolic links"), ("x.toml", "folder"), ("y.toml", "FIFO")):
        line = next((ln for ln in p.stderr.splitlines() if name in ln and cause in ln), None)
        assert line is not None, (name, p.stderr)
    assert "3 problem(s) failed" in p.stderr and "1 solved" in p.stdout + p.stderr, (p.stdout, p.stderr)
    index = (tmp_path / "out" / "index.csv").read_text()
    assert index.count(",failed,") == 3 and ",solved," in index


def test_check_with_stdout_closed_exits_with_the_checks_status(tmp_path: Path) -> None:
    good = _cli("check", str(PROBLEMS / "paper-ec-0.toml"), shell_tail=" >&-")
    assert good.returncode == 0 and "internal error" not in good.stderr, good.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("[section]\nchord = -1\n")
    p = _cli("check", str(bad), shell_tail=" >&-")
    assert p.returncode == 1 and "internal error" not in p.stderr and "chord = -1" in p.stderr, p.stderr


@pytest.mark.parametrize("table,key,value", [
    ("schedule", "rate_limit", 5e-324), ("schedule", "rate_limit", 1e-300),
    ("schedule", "deflection_rate_deg", 5e-324), ("surface", "chord_fraction", 5e-324),
    ("surface", "chord_fraction", 1.5e-13), ("wing", "root_chord", 1.8e19)])
def test_tiny_and_huge_values_are_refused_as_the_ranges_say(tmp_path: Path, table: str, key: str,
                                                            value: float) -> None:
    """5e-324 is refused as 1e-300 is (no numpy warning or division by zero later), in one line."""
    name = {"schedule": "objective-max-control-power.toml", "surface": "three-surfaces.toml",
            "wing": "wing-csv-stiffness.toml"}[table]
    data = tomllib.loads((PROBLEMS / name).read_text())
    if table == "wing":
        data["wing"]["stiffness_csv"] = str(ROOT / "data" / "wing-stiffness-tapered-box.csv")
    if table == "surface":
        data["surface"][0][key] = value
    else:
        data[table][key] = value
    f = tmp_path / "p.toml"
    f.write_text(dumps(data))
    problem, refusal, _, _ = _load(f)
    assert problem is None and refusal is not None
    assert len(refusal.splitlines()) == 1 and f"{key} = " in refusal and "must be" in refusal, refusal


def test_an_unreadable_problem_file_is_told_to_be_made_readable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                                                ) -> None:
    """Permission denied on a problem file (simulated: the tests may run as root) says to make the file
    readable, not the --out folder writable; the other file of the batch is solved and the index written."""
    import io

    import gearing_opt.files.safe_read as input_file
    from gearing_opt.shell.batch import run_batch

    src = tmp_path / "src"
    src.mkdir()
    (src / "a.toml").write_text((PROBLEMS / "paper-ec-0.toml").read_text())
    locked = src / "b.toml"
    locked.write_text((PROBLEMS / "paper-ec-m0.08595.toml").read_text())
    real_open = os.open

    def deny(path: Any, flags: int, *args: Any) -> int:
        if Path(os.fsdecode(path)).name == "b.toml":
            raise PermissionError(13, "Permission denied", os.fsdecode(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(input_file.os, "open", deny)
    err = io.StringIO()
    rep = run_batch([src], tmp_path / "out", figures=False, quiet=True, stderr=err)
    (file, message), = rep.failed
    assert file.endswith("b.toml") and "make the file readable" in message and "writable" not in message, message
    assert len(message.splitlines()) == 1
    assert ",solved," in (tmp_path / "out" / "index.csv").read_text()

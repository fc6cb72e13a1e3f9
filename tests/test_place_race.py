"""Concurrent writers of one result folder (issue 14 item 7).

Guards against: ``output.place_files`` racing with itself across processes -- today three processes
placing one name 3,000 times each raised ``Directory not empty`` / ``FileNotFoundError`` and left
``.old-*`` folders behind. Here 3 processes x 200 placements: none may raise, nothing may be left
but the result folder, and that folder must be one writer's complete set of files (never a mix).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from ._cli_helpers import ROOT

WRITER = """
import os, sys, time
from gearing_opt.shell.output import place_files
out, tag, n, go = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
open(go + "." + tag, "w").close()
while not os.path.exists(go):  # start together: the imports take longer than the loop
    time.sleep(0.001)
for i in range(n):
    data = f"{tag}-{i}".encode()
    place_files({"schedule.csv": data, "summary.json": data, "figures/a.png": data}, out, "same")
print("done")
"""


def test_three_processes_place_one_name(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    go = tmp_path / "go"
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(out), f"w{k}", "200", str(go)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for k in range(3)]
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("go.w*"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    go.touch()
    results = [p.communicate(timeout=300) for p in procs]
    for p, (so, se) in zip(procs, results):
        assert p.returncode == 0 and so.strip() == "done", se[-3000:]
        assert "Traceback" not in se
    assert sorted(x.name for x in out.iterdir()) == ["same"], "temporary or old folders left behind"
    folder = out / "same"
    texts = {(folder / f).read_text() for f in ("schedule.csv", "summary.json", "figures/a.png")}
    assert len(texts) == 1, f"a mix of writers: {texts}"
    assert texts.pop().endswith("-199"), "the last placement of some writer must win"

"""Results do not depend on the BLAS thread count (Dask workers run with OMP_NUM_THREADS=1).

The panel method's LU factorisation (OpenBLAS dgetrf) gave derivatives that differed in the last digits
between one and two threads (e.g. C_m_gamma -0.0862392028362453 against -0.08623920283624487 at 400 panels),
and so CSV bytes that differed between a Dask and a local batch. The derivative computations now run with one
BLAS thread (gearing_opt.blas.single_blas_thread), and so do the wing solve and its tables (issue 20)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ._cli_helpers import ROOT, run_cli

SCRIPT = """
import gearing_opt as go
from gearing_opt.blas import blas_thread_controls
for n, m in ((400, "rotate"), (1000, "shear")):
    d = go.derivatives(airfoil="naca0012", le_chord_fraction=0.15, te_chord_fraction=0.20, method="panel",
                       panels=n, deflection_model=m)
    print(n, m, *(repr(getattr(d, f)) for f in ("cl_alpha", "cl_beta", "cm_gamma", "ch_te_beta", "ch_le_gamma")))
print("threads after", sorted({get() for get, _ in blas_thread_controls()}))
"""


def _run(threads: int) -> list[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "GEARING_OPT_CACHE": "0",
           "OMP_NUM_THREADS": str(threads), "OPENBLAS_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads)}
    p = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return p.stdout.splitlines()


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="BLAS libraries are found through /proc/self/maps")
def test_panel_derivatives_are_the_same_with_one_and_two_blas_threads() -> None:
    one, two = _run(1), _run(2)
    assert one[:-1] == two[:-1]
    assert one[-1] == "threads after [1]" and two[-1] == "threads after [2]"  # the counts are restored


def test_single_blas_thread_sets_one_and_restores() -> None:
    from gearing_opt.blas import blas_thread_controls, single_blas_thread

    import numpy as np  # noqa: F401  (loads numpy's BLAS)
    import scipy.linalg  # noqa: F401  (and scipy's)

    controls = blas_thread_controls()
    if not controls:
        pytest.skip("no BLAS thread control found in this process")
    saved = [get() for get, _ in controls]
    try:
        for _, set_ in controls:  # two threads before the block, whatever the test run set (conftest: one a worker)
            set_(2)
        before = [get() for get, _ in controls]
        with single_blas_thread():
            assert [get() for get, _ in controls] == [1] * len(controls)
        assert [get() for get, _ in controls] == before
    finally:
        for (_, set_), n in zip(controls, saved):
            set_(n)


WING_SCRIPT = """
import hashlib, sys
import gearing_opt as go
from gearing_opt.blas import blas_thread_controls
sol = go.solve(go.load(sys.argv[1]))
for name, df in sorted(sol.tables.items()):
    data = df.to_csv(index=False, float_format="%.10g", lineterminator="\\n").encode()
    print(name, hashlib.sha256(data).hexdigest())
print("threads after", sorted({get() for get, _ in blas_thread_controls()}))
"""
WINGS = ("wing-uniform-aileron-le", "wing-tapered-swept-5-surfaces", "wing-csv-stiffness")


def _wing_run(problem: Path, threads: int | None) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                                             "MKL_NUM_THREADS")}
    env.update({"PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"})
    if threads is not None:
        env["OPENBLAS_NUM_THREADS"] = str(threads)
    p = subprocess.run([sys.executable, "-c", WING_SCRIPT, str(problem)], env=env, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    return p.stdout.splitlines()


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="BLAS libraries are found through /proc/self/maps")
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: the default is one BLAS thread")
def test_a_wing_solve_gives_the_same_csv_bytes_with_one_blas_thread_and_the_default() -> None:
    """The swept wing's schedule differed at 30 of 40 points (up to 7e-6 relative: a degenerate LP amplifies the
    threaded LU's last digits) between OPENBLAS_NUM_THREADS=1 and the default; the solve and the tables now run
    on one BLAS thread whatever the process's setting (API as well as CLI)."""
    problem = ROOT / "problems" / "wing-tapered-swept-5-surfaces.toml"
    one, default = _wing_run(problem, 1), _wing_run(problem, None)
    assert one[:-1] == default[:-1] and len(one) == 4


@pytest.mark.slow
def test_batch_with_one_and_two_jobs_gives_the_same_wing_csvs(tmp_path: Path) -> None:
    files = [str(ROOT / "problems" / f"{w}.toml") for w in WINGS]
    for jobs in ("1", "2"):  # --jobs 1 in this process, --jobs 2 in a new one with two worker processes
        p = run_cli("batch", *files, "--out", str(tmp_path / jobs), "--no-figures", "--jobs", jobs, cwd=ROOT)
        assert p.returncode == 0, p.stderr
    for w in WINGS:
        for f in ("schedule.csv", "baselines.csv", "gains.csv", "summary.json"):
            assert (tmp_path / "1" / w / f).read_bytes() == (tmp_path / "2" / w / f).read_bytes(), (w, f)

"""Shared fixtures: the shipped paper problems and a builder of problem dictionaries."""

from __future__ import annotations

import copy
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import gearing_opt as go
from gearing_opt.files.section import problem_from_dict

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"

BASE: dict[str, Any] = {
    "section": {"chord": 0.3810, "span": 0.5945, "k_alpha": 7.445, "k_h": 2844.0, "e_over_c": -0.08595},
    "aero": {"source": "paper-numerical", "hinge_source": "thin-airfoil"},
    # the paper's servos, rigid, 0.654 N m (FUTABA S9402 at 5 V): stated, as a problem file must
    "actuators": {"te_stiffness": "inf", "le_stiffness": "inf", "te_torque_limit": 0.654, "le_torque_limit": 0.654},
    "limits": {"te_deflection_deg": 10.0, "le_deflection_deg": 20.0},
    "schedule": {"lambda": [0.1, 1.2], "points": 5},
}


@pytest.fixture(scope="session", autouse=True)
def _private_derivative_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The derivative cache of the whole test run lives in a temporary folder (inherited by the CLI
    subprocesses and notebook kernels through the environment): tests neither read nor fill the
    user's ``~/.cache/gearing-opt``."""
    folder = tmp_path_factory.mktemp("derivative-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARING_OPT_CACHE_DIR", str(folder))
        mp.delenv("GEARING_OPT_CACHE", raising=False)
        yield folder
    assert os.environ.get("GEARING_OPT_CACHE_DIR") != str(folder)


@pytest.fixture(scope="session", autouse=True)
def _one_blas_thread_per_worker() -> Iterator[None]:
    """Under ``pytest -n auto`` (one pytest-xdist worker per core) each worker's BLAS runs on one thread: a
    threaded OpenBLAS in every worker oversubscribes the cores, and its waiting threads spin (measured on the
    2-core machine: tests/test_vlm_swept.py took 17 s of CPU with the default 2 threads and 9 s with 1, in the
    same wall time). Only this process is set: the interpreters the tests start keep the library's default, and
    tests/test_blas_threads.py sets the counts it needs itself. A run without workers is left as it is."""
    if int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")) < 2:
        yield
        return
    import numpy  # noqa: F401  (loads numpy's BLAS)
    import scipy.linalg  # noqa: F401  (and scipy's own copy)

    from gearing_opt.blas import blas_thread_controls

    controls = blas_thread_controls()
    before = [get() for get, _ in controls]
    for _, set_ in controls:
        set_(1)
    yield
    for (_, set_), n in zip(controls, before):
        set_(n)


def make_problem(**tables: dict[str, Any]) -> go.Problem:
    """A problem from BASE with some tables updated (``section={"e_over_c": 0.0}``, ...)."""
    data = copy.deepcopy(BASE)
    for name, values in tables.items():
        data.setdefault(name, {}).update(values)
    return problem_from_dict(data, file="<test>")


@pytest.fixture(scope="session")
def paper_m() -> go.Problem:
    return go.load_problem(PROBLEMS / "paper-ec-m0.08595.toml")


@pytest.fixture(scope="session")
def paper_0() -> go.Problem:
    return go.load_problem(PROBLEMS / "paper-ec-0.toml")


@pytest.fixture(scope="session")
def paper_p() -> go.Problem:
    return go.load_problem(PROBLEMS / "paper-ec-0.06365.toml")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Tests marked ``slow`` run first (stable order otherwise): with ``pytest -n auto`` a long test
    started last would leave the other workers idle at the end of the run (longest-first scheduling)."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)

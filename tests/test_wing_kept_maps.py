"""A system keeps its maps per q (issue 20: the wing solve under 200 ms), and what that must not change.

The schedule, its certification and the baselines ask the wing system for the same pressures: the state and
output maps are computed once per pressure and kept; with ``reuse_maps`` (the wing's systems) ``solve`` and
``response`` there are products with the kept maps. The regularity check takes its determinants from the pencil's
eigenvalues once :meth:`divergence_pressures` has them. Checked here against independent computations: a fresh
LU solve, the maps of a system that never kept any, a dense determinant."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

import gearing_opt as go
from gearing_opt.system.linear import SingularSystemError
from gearing_opt.wing.builder import wing_system

from ._cli_helpers import ROOT


@pytest.fixture(scope="module")
def wing() -> tuple[object, np.ndarray]:
    p = go.load(ROOT / "problems" / "wing-tapered-swept-5-surfaces.toml")
    return p, np.asarray(p.q, dtype=float)


def _fresh(system: object) -> object:
    return dataclasses.replace(system)  # same matrices, nothing kept


def test_kept_maps_do_not_depend_on_which_pressures_share_a_call(wing: tuple[object, np.ndarray]) -> None:
    p, q = wing
    s = wing_system(p.model)
    sub = q[::3]
    part = s.output_maps(sub).matrix.copy()  # kept first, then asked for among the others
    full = s.output_maps(q).matrix
    assert np.array_equal(full[::3], part)
    assert np.array_equal(full, _fresh(s).output_maps(q).matrix)  # bit for bit what a system that kept none gives
    assert np.array_equal(s.state_maps(q[5:9]), _fresh(s).state_maps(q[5:9]))


def test_solve_and_response_at_kept_pressures_match_a_fresh_solve(wing: tuple[object, np.ndarray]) -> None:
    p, q = wing
    s = wing_system(p.model)
    assert s.reuse_maps
    u = np.random.default_rng(3).normal(size=(q.size, len(s.inputs)))
    s.output_maps(q)
    y, x = s.response(q, u), s.solve(q, u)
    kq, bq = s.matrices(q)[:2]
    x_lu = np.linalg.solve(kq, (bq @ u[..., None]))[..., 0]  # the equations themselves, by LU
    y_lu = s.evaluate(q, x_lu, u)
    assert np.max(np.abs(x - x_lu)) <= 1e-9 * np.max(np.abs(x_lu))
    assert np.max(np.abs(y - y_lu)) <= 1e-9 * np.max(np.abs(y_lu))
    assert np.max(np.abs(s.residual(q, x, u))) <= 1e-9 * np.max(np.abs(bq @ u[..., None]))


def test_a_system_without_reuse_maps_solves_afresh(wing: tuple[object, np.ndarray]) -> None:
    p, q = wing
    s = dataclasses.replace(wing_system(p.model), reuse_maps=False)
    u = np.linspace(-1.0, 1.0, len(s.inputs))
    before = s.solve(q, u)
    s.output_maps(q)
    assert np.array_equal(s.solve(q, u), before)  # the same digits whatever was asked before


def test_pickled_without_the_kept_maps(wing: tuple[object, np.ndarray]) -> None:
    p, q = wing
    s = wing_system(p.model)
    s.output_maps(q)
    back = pickle.loads(pickle.dumps(s))
    assert not any(k.endswith("_memo") for k in back.__dict__)
    assert np.array_equal(back.output_maps(q[:4]).matrix, s.output_maps(q[:4]).matrix)


def test_regularity_from_the_pencil_still_finds_divergence(wing: tuple[object, np.ndarray]) -> None:
    p, _ = wing
    s = wing_system(p.model)
    qd = s.divergence_pressure()
    assert np.isfinite(qd)
    with pytest.raises(SingularSystemError):
        s.output_maps(np.array([0.5 * qd, qd]))
    # below divergence the pencil's determinant is the dense one (a regular point is not refused)
    q = np.array([0.1, 0.5, 0.9]) * qd
    kq = s.matrices(q)[0]
    scale = np.max(np.abs(kq), axis=2)
    dense = np.abs(np.linalg.det(kq / scale[:, :, None]))
    assert s._scaled_dets(q, kq, scale) == pytest.approx(dense, rel=1e-9)
    s.output_maps(q)


def test_a_call_that_fills_the_cap_keeps_the_rows_it_needs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Review finding: a call with new pressures that overflowed the cap cleared the kept rows it still needed
    (KeyError). With a cap of a few rows, every call still returns the fresh computation's rows."""
    from gearing_opt.system import linear

    monkeypatch.setattr(linear, "_MEMO_FLOATS", 6)
    calls: list[np.ndarray] = []

    def compute(q: np.ndarray) -> np.ndarray:
        calls.append(q)
        return np.stack([np.array([x, 2 * x]) for x in q])

    class Holder:  # _memo keeps its rows in the object's __dict__
        pass

    h = Holder()
    np.testing.assert_array_equal(linear._memo(h, "k", np.array([1.0, 2.0]), compute), [[1, 2], [2, 4]])
    out = linear._memo(h, "k", np.array([1.0, 2.0, 3.0, 4.0]), compute)
    np.testing.assert_array_equal(out, [[1, 2], [2, 4], [3, 6], [4, 8]])

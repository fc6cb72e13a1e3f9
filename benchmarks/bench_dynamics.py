"""Time the flutter search (200-point lambda grid) against a vectorised k-method, and a 5 s time simulation.

Run from the repository root: ``python benchmarks/bench_dynamics.py``. Targets: flutter search under 200 ms
(the flutter point at every damping scale: the package's batched k-method roots plus the exact refinement, model
assembly included; the p-k sweep of the V-g tables runs only when they are asked for, timed on its own line) and
within 2x the time of the k-method below on the same models (:func:`k_method`, written here as an independent
method: every reduced frequency of a 200-point grid at once, one stacked ``np.linalg.eigvals``, the lowest Re s = 0
crossing interpolated; its lambda_F is printed beside the search's); 5 s simulation under 1 s (exact exponential
propagation between stick-slip events, Jones-Wagner aerodynamics, Table 1 friction).
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from scipy.special import hankel2  # noqa: E402

from gearing_opt.dynamics import dynamic_model, flutter, incremental_steps, simulate  # noqa: E402
from gearing_opt.dynamics.flutter import DAMPING_SCALES, PkSystem, pk_system  # noqa: E402
from gearing_opt.files.section import load_problem  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FLUTTER_TARGET_MS = 200.0
SIM_TARGET_MS = 1000.0


def _median_ms(fn: object, repeats: int) -> tuple[float, float]:
    assert callable(fn)
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times), min(times)


def k_method(ps: PkSystem, lam_range: tuple[float, float], points: int = 200) -> float:
    """The lowest flutter lambda of ``ps`` on ``lam_range`` by the k-method (inf if none).

    At a reduced frequency k the flutter equation with U = omega b / k, q = rho b^2 omega^2 / (2 k^2) and s = i omega
    is the quadratic eigenproblem ``s^2 (M + rho b^2 A(k) / (2 k^2)) + s C + K = 0``; its companion matrices at
    every k of a geometric grid (covering the in-vacuo frequencies over the speeds of ``lam_range``) go to one
    ``eigvals``. The roots with Im s > 0, in order of frequency, are followed along k; a flutter point is a Re s
    sign change (stable at the higher k), interpolated linearly in k.
    """
    n = ps.mass.shape[0]
    b, rho = ps.semichord, ps.air_density
    w = np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(ps.mass, ps.stiffness))))
    k = np.geomspace(2.0 * w.max() * b / ps.velocity(lam_range[0]), 0.5 * w.min() * b / ps.velocity(lam_range[1]),
                     points)
    ik = (1j * k)[:, None, None]
    a = ps.res + ik * ps.b1 + ik * ik * ps.b2
    for r, c0, c1 in ps.lags:
        kr = k * r
        h1, h0 = hankel2(1, kr), hankel2(0, kr)
        a = a + (h1 / (h1 + 1j * h0))[:, None, None] * (c0 + ik * c1)
    mt = ps.mass + (rho * b * b / (2.0 * k * k))[:, None, None] * a
    comp = np.zeros((points, 2 * n, 2 * n), dtype=complex)
    comp[:, :n, n:] = np.eye(n)
    comp[:, n:, :n] = -np.linalg.solve(mt, np.broadcast_to(ps.stiffness, mt.shape))
    comp[:, n:, n:] = -np.linalg.solve(mt, np.broadcast_to(ps.damping.astype(complex), mt.shape))
    s = np.linalg.eigvals(comp)
    s = np.where(s.imag > 0, s, complex(math.nan, math.nan))
    s = np.take_along_axis(s, np.argsort(s.imag, axis=1), axis=1)[:, :n]  # NaN (Im s <= 0) sorts last
    best = math.inf
    for j in range(n):
        re = s[:, j].real
        hit = np.flatnonzero((re[:-1] < 0) & (re[1:] >= 0))
        for i in hit:
            t = -re[i] / (re[i + 1] - re[i])
            kf = k[i] + t * (k[i + 1] - k[i])
            om = abs(s[i, j].imag + t * (s[i + 1, j].imag - s[i, j].imag))
            lam = 0.5 * rho * (om * b / kf) ** 2 / ps.q_per_lambda
            if lam_range[0] <= lam <= lam_range[1]:
                best = min(best, lam)
    return best


def k_method_flutter(problem: object, lam_range: tuple[float, float]) -> float:
    """The k-method's lowest flutter lambda over the damping scales (as :func:`flutter` searches)."""
    m = dynamic_model(problem)  # type: ignore[arg-type]
    return min(k_method(pk_system(dataclasses.replace(m, damping=s * m.damping)), lam_range) for s in DAMPING_SCALES)


def main(repeats: int = 7) -> tuple[float, float]:
    p = load_problem(ROOT / "problems" / "flutter-paper-ec-m0.08595.toml")
    assert p.inertia is not None
    pc = dataclasses.replace(
        p, actuators=dataclasses.replace(p.actuators, te_stiffness=0.5, le_stiffness=1.2),
        inertia=dataclasses.replace(p.inertia, te_inertia=2e-4, le_inertia=1e-4))
    med = 0.0
    for label, prob in (("rigid servos (2 dof)", p), ("compliant servos (4 dof)", pc)):
        tp, lo = _median_ms(lambda: flutter(prob, (0.01, 3.0), points=200), repeats)
        tk, _ = _median_ms(lambda: k_method_flutter(prob, (0.01, 3.0)), repeats)
        tv, _ = _median_ms(lambda: flutter(prob, (0.01, 3.0), points=200).vg, repeats)
        lam_pk, lam_k = flutter(prob, (0.01, 3.0), points=200).limit_lambda, k_method_flutter(prob, (0.01, 3.0))
        med = med or tp
        print(f"flutter search, 200-point lambda grid, {label}: median {tp:.1f} ms, min {lo:.1f} ms "
              f"(target < {FLUTTER_TARGET_MS:.0f} ms); k-method {tk:.1f} ms; search / k-method {tp / tk:.2f} (target "
              f"<= 2); lambda_F search {lam_pk:.5f}, k-method {lam_k:.5f}; with the V-g tables (p-k sweep) {tv:.1f} ms")
    cmd = incremental_steps(math.radians(5.0), math.radians(-10.0), n_steps=5, hold_s=0.5)
    smed, slo = _median_ms(lambda: simulate(p, 0.8, cmd, 5.0, aero="wagner"), repeats)
    print(f"5 s simulation (Wagner, friction, 2 ms output, rigid servos): median {smed:.1f} ms, "
          f"min {slo:.1f} ms (target < {SIM_TARGET_MS:.0f} ms)")
    smed4, slo4 = _median_ms(lambda: simulate(pc, 0.8, cmd, 5.0, aero="wagner"), repeats)
    print(f"5 s simulation (Wagner, friction, compliant servos): median {smed4:.1f} ms, min {slo4:.1f} ms "
          f"(target < {SIM_TARGET_MS:.0f} ms)")
    return med, smed


if __name__ == "__main__":
    main()

"""Time response of the section: quasi-steady or Wagner (R.T. Jones) aerodynamics, viscous damping, Coulomb friction.

Equations (free coordinates ``x`` of :mod:`.model`: h UP [m], alpha, and the compliant surfaces [rad])::

    (M - A_M) x'' + (C - A_C) x' + (K - A_K) x = g Q_eff + k_s cmd + A_K,p x_p + f_friction

- ``A_K, A_C, A_M``: the non-lagged aerodynamic stiffness, damping (``ik -> (b/U) d/dt``) and apparent mass of
  ``G(k)`` (:class:`.model.DynamicModel`), ``g = q 4 b^2 s T r_p`` the circulatory load vector.
- ``Q_in = q_p . T x + (b/U) q1 . T x'``: Theodorsen's 3/4-chord downwash (per U). Quasi-steady: ``Q_eff = Q_in``
  (C = 1). Wagner: R.T. Jones' indicial approximation ``phi(s) = 1 - 0.165 e^{-0.0455 s} - 0.335 e^{-0.3 s}``
  as two lag states, ``Q_eff = (1 - A_1 - A_2) Q_in + A_1 z_1 + A_2 z_2``, ``z_i' = (U/b) b_i (Q_in - z_i)``, whose
  transfer function is Jones' approximation of C(k) (error against the exact C(k) <= 0.015, see
  ``tests/test_theodorsen.py``).
- Compliant servos: the spring ``k_s (delta - delta_cmd)`` (commands enter through it). Rigid servos: the surface
  follows its command ``x_p = cmd``; only the command's displacement loads enter (its rate and acceleration terms
  are dropped, which is exact for the held steps of :mod:`.commands` between switches).
- Coulomb friction on plunge and pitch: ``|f_h| <= mu_h N`` [N] and ``|f_alpha| <= mu_alpha N r`` [N m], by default
  ``N = m g`` (m the plunge mass, g = 9.80665 m/s^2) and ``r = b`` the semichord. The paper's Table 1 gives the
  dimensionless mu_h, mu_alpha without their normal loads, so these defaults are an assumption; both can be set
  (``friction_normal_N``, ``pitch_friction_radius_m``). With the defaults the band friction can hold is wide
  (several N of lift, about 2 deg of pitch on the NATA wing), wider than the paper's +/- 0.05 N/deg suggests. **Stick-slip is exact** (no regularisation):
  a sliding coordinate feels ``-F sign(v)``; when its velocity reaches zero (an integration event) it sticks if
  the holding force it then needs is at most F, else it reverses; a stuck coordinate is held (v = 0, its
  equation replaced by the constraint) until the holding force it needs exceeds F (another event).

The lift column ``lift_N = k_h h`` is the lift as the paper's experiment measures it (its Eqs. 1a and 22, from the
plunge displacement); it equals the aerodynamic lift only in a static state (and with friction it is off by the
friction force held, see :func:`friction_band`). ``lift_dynamic_N = k_h h + c_h h' + m h'' - S_alpha alpha''``
(+ the surfaces' inertial terms) is the plunge force balance: the aerodynamic plus friction force on the carriage
(accelerations by central differences of the output velocities, so accurate to O(dt^2)).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from ..options import DYNAMICS_AERO_MODELS as AERO_MODELS
from ..options import DynamicsAeroModel
from .commands import check_command
from .model import DynamicModel, dynamic_model
from .theodorsen import JONES_COEFFICIENTS

if TYPE_CHECKING:
    from ..files.spec import Problem

__all__ = ["simulate", "simulate_model", "friction_band", "FrictionBand", "AERO_MODELS", "MAX_SAMPLES"]

#: the most output samples (t_end / dt + 1) one simulation may produce: a bound on memory (~150 B a sample) and work
MAX_SAMPLES = 1_000_000

Commands = Callable[[float], tuple[float, float]]


class _System:
    """The affine equations of one (lambda, aero model) with every stick set's matrices cached."""

    def __init__(self, m: DynamicModel, lam: float, aero: str) -> None:
        if aero not in AERO_MODELS:
            raise ValueError(f"aero must be one of {', '.join(AERO_MODELS)}, got {aero!r}")
        self.m, self.f = m, list(m.free)
        f, n = self.f, len(self.f)
        self.pr, self.n = [i for i in (2, 3) if i not in f], n
        b, u, q = m.semichord, m.velocity(lam), m.dynamic_pressure(lam)
        sc = m.aero_scale()
        t = np.array([1.0 / b, 1.0, 1.0, 1.0])
        a_k = q * sc * m.residual
        a_c = q * sc * m.b1 * (b / u)
        a_m = q * sc * m.b2 * (b / u) ** 2
        g = q * 4.0 * b * b * m.span * t * m.r_p
        qd = m.q_p * t
        qv = (b / u) * m.q1 * t
        self.poles = [] if aero == "quasi-steady" else [(amp, (u / b) * pole) for amp, pole in JONES_COEFFICIENTS]
        a0 = 1.0 - sum(amp for amp, _ in self.poles)
        ix = np.ix_(f, f)
        self.mass = m.mass[ix] - a_m[ix]
        self.kd = m.stiffness[ix] - a_k[ix] - a0 * np.outer(g[f], qd[f])
        self.cd = m.damping[ix] - a_c[ix] - a0 * np.outer(g[f], qv[f])
        self.gz = np.array([g[f] * amp for amp, _ in self.poles]).T.reshape(n, len(self.poles))
        self.qd_f, self.qv_f, self.qd_p, self.g_f, self.a0 = qd[f], qv[f], qd[self.pr], g[f], a0
        self.a_kp = a_k[np.ix_(f, self.pr)]
        self.k_servo = np.array([m.stiffness[i, i] for i in f])
        self.friction = np.r_[m.plunge_friction_force, m.pitch_friction_moment, np.zeros(n - 2)]
        self.nz = len(self.poles)
        self._cache: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}

    def forcing(self, cmd: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
        """(w, zc): the constant load [N, N m] on the free rows and the lag states' constant input for commands."""
        cmd4 = np.array([0.0, 0.0, cmd[0], cmd[1]])
        w = np.array([self.k_servo[j] * cmd4[i] if i >= 2 else 0.0 for j, i in enumerate(self.f)])
        xp = cmd4[self.pr]
        if xp.size:
            w = w + self.a_kp @ xp + self.a0 * self.g_f * float(self.qd_p @ xp)
        zc = np.array([rate * float(self.qd_p @ xp) for _, rate in self.poles]) if xp.size else np.zeros(self.nz)
        return w, zc

    def matrices(self, stuck: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(A, P): y' = A y + P w + [0; 0; zc] with the coordinates in ``stuck`` held."""
        if stuck in self._cache:
            return self._cache[stuck]
        n, nz = self.n, self.nz
        free = [i for i in range(n) if i not in stuck]
        a = np.zeros((2 * n + nz, 2 * n + nz))
        p = np.zeros((2 * n + nz, n))
        a[:n, n:2 * n] = np.diag([0.0 if i in stuck else 1.0 for i in range(n)])
        minv = np.linalg.inv(self.mass[np.ix_(free, free)])
        rows = [n + i for i in free]
        a[np.ix_(rows, range(n))] = -minv @ self.kd[free, :]
        a[np.ix_(rows, range(n, 2 * n))] = -minv @ self.cd[free, :]
        if nz:
            a[np.ix_(rows, range(2 * n, 2 * n + nz))] = minv @ self.gz[free, :]
        p[np.ix_(rows, free)] = minv
        for j, (_, rate) in enumerate(self.poles):
            r = 2 * n + j
            a[r, :n] = rate * self.qd_f
            a[r, n:2 * n] = rate * self.qv_f
            a[r, r] = -rate
        self._cache[stuck] = (a, p)
        return a, p

    def generator(self, stuck: tuple[int, ...], wf: np.ndarray, zc: np.ndarray) -> np.ndarray:
        """Augmented generator [[A, c], [0, 0]] (y' = A y + c) with ``stuck`` held under the load ``wf``."""
        a, p = self.matrices(stuck)
        nn = a.shape[0]
        gen = np.zeros((nn + 1, nn + 1))
        gen[:nn, :nn] = a
        gen[:nn, nn] = p @ wf
        gen[2 * self.n:nn, nn] += zc
        return gen

    def hold_row(self, gen: np.ndarray, wf: np.ndarray, i: int) -> np.ndarray:
        """e with e . [y; 1] the friction force stuck coordinate i needs to stay put [N, N m]:
        M_i . acc - r_i, acc = (A y + c)[n:2n], r = -kd x - cd v + gz z + wf."""
        n = self.n
        e = self.mass[i] @ gen[n:2 * n, :]
        e[-1] -= wf[i]
        e[:n] += self.kd[i]
        e[n:2 * n] += self.cd[i]
        e[2 * n:-1] -= self.gz[i]
        return e


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of an order-18 Taylor polynomial (Moler & Van Loan's method 3).

    For the small (<= 13 x 13) generators here it is ~100x faster than ``scipy.linalg.expm`` and agrees with it
    to ~1e-12 relative (scaled so that ||a / 2^j||_inf <= 1/2, truncation < 1e-20).
    """
    norm = float(np.abs(a).sum(axis=1).max())
    j = max(0, int(math.ceil(math.log2(norm / 0.5)))) if norm > 0.5 else 0
    b = a / 2.0**j
    term = np.eye(a.shape[0])
    out = term.copy()
    for k in range(1, 19):
        term = term @ b / k
        out = out + term
    for _ in range(j):
        out = out @ out
    return out


def _local_flow(gen: np.ndarray, y0: np.ndarray, tau: float) -> Callable[[float], np.ndarray]:
    """s -> exp(gen s) y0 for 0 <= s <= tau, as a Taylor polynomial when ||A|| tau <= 1 (A the generator without
    its constant column; truncation at order 24 below 1e-16 relative), else by :func:`expm` at each s."""
    norm = float(np.abs(gen[:-1, :-1]).sum(axis=1).max()) * tau
    if norm > 1.0:
        return lambda s_: expm(gen * s_) @ y0
    terms = [y0]
    for k in range(1, 25):
        terms.append(gen @ terms[-1] / k)
    coef = np.array(terms)

    def flow(s_: float) -> np.ndarray:
        return np.asarray(np.polynomial.polynomial.polyval(s_, coef))

    return flow


def _friction_load(sys: _System, sliding: dict[int, int]) -> np.ndarray:
    out = np.zeros(sys.n)
    out[list(sliding)] = [-sys.friction[i] * s for i, s in sliding.items()]
    return out


class _StickSlip:
    """The stick/slide mode of the friction coordinates under the current commands.

    Holds which coordinates are stuck, which slide (and the sign of their velocity), the current constant load
    ``(w, zc)`` and the mode's augmented generator and event rows (:meth:`_update`).
    """

    def __init__(self, sys: _System, cmd: tuple[float, float]) -> None:
        self.sys, self.n, self.nn = sys, sys.n, 2 * sys.n + sys.nz
        self.stuck: tuple[int, ...] = ()
        self.sliding: dict[int, int] = {}
        self.w, self.zc = sys.forcing(cmd)
        self.gen = np.zeros((self.nn + 1, self.nn + 1))
        self.rows: list[tuple[np.ndarray, str, int]] = []

    def flags(self) -> tuple[bool, bool]:
        """(plunge stuck, pitch stuck)."""
        return (0 in self.stuck, 1 in self.stuck)

    def classify(self, y: np.ndarray, cands: list[int]) -> None:
        """Stick every coordinate of ``cands`` at rest whose holding force is within its limit, else slide."""
        sys, n, sliding = self.sys, self.n, self.sliding
        for i in cands:
            trial = tuple(sorted(set(self.stuck) | {i}))
            wf = self.w + _friction_load(sys, {j: s for j, s in sliding.items() if j != i})
            need = float(sys.hold_row(sys.generator(trial, wf, self.zc), wf, i) @ np.append(y, 1.0))
            if abs(need) <= sys.friction[i]:
                self.stuck = trial
                sliding.pop(i, None)
                y[n + i] = 0.0
            else:
                sliding[i] = -1 if need > 0 else 1

    def start(self, y: np.ndarray, fr: list[int]) -> None:
        """The initial mode: the friction coordinates ``fr`` at rest stick or slide, the moving ones slide."""
        n = self.n
        self.classify(y, [i for i in fr if y[n + i] == 0.0])
        for i in fr:
            if i not in self.stuck and i not in self.sliding:
                self.sliding[i] = 1 if y[n + i] > 0 else -1
        self._update()

    def on_event(self, j: int, yy: np.ndarray) -> np.ndarray:
        """Switch the mode at event row ``j`` reached at the augmented state ``yy``; the new augmented state."""
        _, kind, i = self.rows[j]
        y = yy[:self.nn]
        if kind == "rest":
            y[self.n + i] = 0.0
            self.sliding.pop(i)
            self.classify(y, [i])
        else:
            self.stuck = tuple(j for j in self.stuck if j != i)
            self.sliding[i] = -1 if kind == "break+" else 1
        self._update()
        return np.append(y, 1.0)

    def on_commands(self, cmd: tuple[float, float], yy: np.ndarray) -> np.ndarray:
        """New commands at the augmented state ``yy``: re-check the stuck coordinates; the new augmented state."""
        self.w, self.zc = self.sys.forcing(cmd)
        y = yy[:self.nn]
        for i in list(self.stuck):  # re-check the stuck coordinates under the new commands
            self.stuck = tuple(j for j in self.stuck if j != i)
            self.classify(y, [i])
        self._update()
        return np.append(y, 1.0)

    def _update(self) -> None:
        """Augmented generator [[A, c], [0, 0]] of the current stick/slide mode, and its event rows.

        Each event row e gives a value e . [y; 1] that is negative in the mode and crosses zero at the event.
        """
        sys, n, nn = self.sys, self.n, self.nn
        wf = self.w + _friction_load(sys, self.sliding)
        gen = sys.generator(self.stuck, wf, self.zc)
        rows: list[tuple[np.ndarray, str, int]] = []
        for i, sd in self.sliding.items():
            e = np.zeros(nn + 1)
            e[n + i] = -sd
            rows.append((e, "rest", i))
        for i in self.stuck:
            e = sys.hold_row(gen, wf, i)
            for sign in (1.0, -1.0):
                ee = sign * e
                ee[nn] -= sys.friction[i]
                rows.append((ee, "break+" if sign > 0 else "break-", i))
        self.gen, self.rows = gen, rows


def _check_run(lam: float, t_end: float, dt: float | None, commands: Commands) -> float:
    """Check lambda, t_end, dt, the sample count and the commands at 0 and their switches; the step dt [s]."""
    if not (lam > 0 and math.isfinite(lam)):
        raise ValueError(f"lambda must be > 0, got {lam!r}")
    if not (t_end > 0 and math.isfinite(t_end)):
        raise ValueError(f"t_end must be > 0 [s], got {t_end!r}")
    dt = 2e-3 if dt is None else float(dt)
    if not dt > 0:
        raise ValueError(f"dt must be > 0 [s], got {dt!r}")
    samples = t_end / dt + 1.0
    if samples > MAX_SAMPLES:
        raise ValueError(f"t_end / dt + 1 = {samples:.4g} output samples (t_end = {t_end:g} s, dt = {dt:g} s): at "
                         f"most {MAX_SAMPLES} are allowed (largest t_end at this dt: {(MAX_SAMPLES - 1) * dt:g} s)")
    for t_c in (0.0, *[float(t) for t in getattr(commands, "breakpoints", ()) if 0.0 <= float(t) <= t_end]):
        beta_c, gamma_c = commands(t_c)
        check_command("beta_cmd", beta_c)
        check_command("gamma_cmd", gamma_c)
    return dt


def _initial_state(m: DynamicModel, sys: _System, commands: Commands, x0: dict[str, float] | None) -> np.ndarray:
    """The state [x, v, z] at t = 0: the displacements of ``x0``, at rest, lag states steady."""
    n, nz = sys.n, sys.nz
    names = m.dof_names
    y = np.zeros(2 * n + nz)
    for key, val in (x0 or {}).items():
        if key not in names:
            raise ValueError(f"x0 keys must be among {', '.join(names)}, got {key!r}")
        y[names.index(key)] = val
    # lag states start in their steady state for the initial displacement (and the rigid surfaces' commands)
    y[2 * n:] = float(sys.qd_f @ y[:n] + sys.qd_p @ np.array(commands(0.0))[[i - 2 for i in sys.pr]])
    return y


def _advance(gen: np.ndarray, yy: np.ndarray, tau: float, step_cache: dict[float, np.ndarray]) -> np.ndarray:
    """exp(gen tau) yy, the step matrices cached by tau in ``step_cache`` (emptied when it holds more than 8)."""
    if not tau > 0:
        return yy
    tkey = round(tau, 15)
    if tkey not in step_cache or len(step_cache) > 8:
        if len(step_cache) > 8:
            step_cache.clear()
        step_cache[tkey] = expm(gen * tau)
    return step_cache[tkey] @ yy


def _first_event(gen: np.ndarray, yy: np.ndarray, tau: float,
                 hit: list[tuple[int, np.ndarray]]) -> tuple[float, int, np.ndarray]:
    """(time after the step's start, event row, augmented state) of the earliest of the event rows ``hit``."""
    flow = _local_flow(gen, yy, tau)
    best_tau, best_j = tau, -1
    for j, e in hit:
        tj = brentq(lambda s_: float(e @ flow(s_)), 0.0, tau, xtol=1e-13)
        if tj < best_tau or best_j < 0:
            best_tau, best_j = tj, j
    return best_tau, best_j, flow(best_tau)


def _march(sys: _System, commands: Commands, y: np.ndarray, fr: list[int], breaks: list[float],
           t_grid: np.ndarray, t_end: float, max_events: int) -> tuple[np.ndarray, np.ndarray]:
    """States and (plunge, pitch) stuck flags at the times ``t_grid``, exact stick-slip from the state ``y``."""
    nn = y.size
    out_y = np.empty((t_grid.size, nn))
    out_flag = np.zeros((t_grid.size, 2), dtype=bool)
    bk, t_cur, events_done, k = [b for b in breaks if b < t_end], 0.0, 0, 1
    mode = _StickSlip(sys, commands(0.0))
    mode.start(y, fr)
    yy = np.append(y, 1.0)
    out_y[0], out_flag[0] = y, mode.flags()
    step_cache: dict[float, np.ndarray] = {}
    while k < t_grid.size:
        target = float(t_grid[k])
        brk = bk[0] if bk and bk[0] <= target else None
        if brk is not None:
            target = brk
        tau = target - t_cur
        y_new = _advance(mode.gen, yy, tau, step_cache)
        hit = [(j, e) for j, (e, _, _) in enumerate(mode.rows) if e @ y_new >= 0.0 and e @ yy < 0.0]
        if hit:
            best_tau, best_j, yy = _first_event(mode.gen, yy, tau, hit)
            t_cur += best_tau
            events_done += 1
            if events_done > max_events:
                raise RuntimeError(f"more than {max_events} stick-slip events before t = {t_cur:.6g} s")
            yy = mode.on_event(best_j, yy)
            step_cache.clear()
            continue
        yy = y_new
        t_cur = target
        if brk is not None:
            bk.pop(0)
            yy = mode.on_commands(commands(t_cur + 1e-12), yy)
            step_cache.clear()
            if target < float(t_grid[k]):
                continue
        out_y[k] = yy[:nn]
        out_flag[k] = mode.flags()
        k += 1
    return out_y, out_flag


def simulate_model(m: DynamicModel, lam: float, commands: Commands, t_end: float, dt: float | None = None,
                   aero: DynamicsAeroModel = "quasi-steady", friction: bool = True,
                   x0: dict[str, float] | None = None, max_events: int = 20000) -> pd.DataFrame:
    """:func:`simulate` on a :class:`DynamicModel` (see there)."""
    dt = _check_run(lam, t_end, dt, commands)
    sys = _System(m, lam, aero)
    y = _initial_state(m, sys, commands, x0)
    fr = [i for i in (0, 1) if friction and sys.friction[i] > 0]
    breaks = sorted({float(t) for t in getattr(commands, "breakpoints", ()) if 0.0 < float(t) < t_end} | {t_end})
    t_grid = np.arange(0.0, t_end + 0.5 * dt, dt)
    out_y, out_flag = _march(sys, commands, y, fr, breaks, t_grid, t_end, max_events)
    return _table(m, sys, t_grid, out_y, out_flag, commands)


def _table(m: DynamicModel, sys: _System, t: np.ndarray, y: np.ndarray, flags: np.ndarray,
           commands: Commands) -> pd.DataFrame:
    n = sys.n
    cmd = np.array([commands(float(tt)) for tt in t]).reshape(-1, 2)
    for col, name in ((0, "beta_cmd"), (1, "gamma_cmd")):  # a command function that leaves the range on the way
        worst = int(np.argmax(np.where(np.isfinite(cmd[:, col]), np.abs(cmd[:, col]), np.inf)))
        check_command(name, float(cmd[worst, col]))
    x4, v4 = np.zeros((t.size, 4)), np.zeros((t.size, 4))
    x4[:, sys.f] = y[:, :n]
    v4[:, sys.f] = y[:, n:2 * n]
    for i in sys.pr:
        x4[:, i] = cmd[:, i - 2]
    acc = np.gradient(v4, t, axis=0) if t.size > 2 else np.zeros_like(v4)
    k_h = m.stiffness[0, 0]
    lift_dyn = k_h * x4[:, 0] + m.damping[0, 0] * v4[:, 0] + acc @ m.mass[0]
    out = {"time_s": t, "alpha_rad": x4[:, 1], "plunge_m": x4[:, 0], "beta_rad": x4[:, 2], "gamma_rad": x4[:, 3],
           "beta_cmd_rad": cmd[:, 0], "gamma_cmd_rad": cmd[:, 1], "lift_N": k_h * x4[:, 0],
           "lift_dynamic_N": lift_dyn, "alpha_deg": np.degrees(x4[:, 1]), "beta_deg": np.degrees(x4[:, 2]),
           "gamma_deg": np.degrees(x4[:, 3]), "plunge_stuck": flags[:, 0].astype(bool),
           "pitch_stuck": flags[:, 1].astype(bool)}
    return pd.DataFrame(out)


def simulate(problem: "Problem", lam: float, commands: Commands, t_end: float, dt: float | None = None,
             aero: DynamicsAeroModel = "quasi-steady", friction: bool = True,
             x0: dict[str, float] | None = None, friction_normal_N: float | None = None,
             pitch_friction_radius_m: float | None = None) -> pd.DataFrame:
    """Integrate the section's equations of motion at a fixed lambda for servo commands given in time.

    Parameters
    ----------
    problem : Problem
        Needs ``[inertia]`` (masses, Table 1 damping and friction); compliant servos make their surfaces
        degrees of freedom.
    lam : float
        lambda = q S c / k_alpha [-] (the speed is held).
    commands : callable
        ``t [s] -> (beta_cmd, gamma_cmd) [rad]``; a ``breakpoints`` attribute (as on
        :class:`.commands.StepCommands`) lists the jumps, where the integrator restarts.
    t_end : float
        Duration [s], from rest at ``x0`` (default: all zero).
    dt : float, optional
        Output interval [s] (default 2 ms); the integrator chooses its own steps (RK45, rtol 1e-9).
    aero : {"quasi-steady", "wagner"}
        C(k) = 1, or R.T. Jones' approximation of Wagner's function (two lag states).
    friction : bool
        Coulomb friction on (Table 1 mu_h, mu_alpha) or off.
    x0 : dict, optional
        Initial displacements by degree of freedom (``plunge`` [m], ``alpha``, ``beta``, ``gamma`` [rad]).
    friction_normal_N, pitch_friction_radius_m : float, optional
        Normal load [N] and pitch arm [m] of the Coulomb friction (defaults m g and b; see
        :func:`.model.dynamic_model`).

    Returns
    -------
    pandas.DataFrame
        ``time_s, alpha_rad, plunge_m (UP positive), beta_rad, gamma_rad (actual), beta_cmd_rad, gamma_cmd_rad,
        lift_N (= k_h h, as measured), lift_dynamic_N, alpha_deg, beta_deg, gamma_deg, plunge_stuck, pitch_stuck``.
    """
    m = dynamic_model(problem, friction_normal_N=friction_normal_N, pitch_friction_radius_m=pitch_friction_radius_m)
    return simulate_model(m, lam, commands, t_end, dt, aero, friction, x0)


@dataclass(frozen=True)
class FrictionBand:
    """The static states friction can hold at one lambda and one set of commands (Coulomb limits as in
    :mod:`.simulate`).

    Attributes
    ----------
    alpha_rad, plunge_m, lift_N : (float, float)   ranges (min, max) of pitch [rad], plunge [m] (UP) and of the
                                                   measured lift k_h h [N]
    alpha_static_rad, plunge_static_m, lift_static_N : float   the frictionless equilibrium
    """

    alpha_rad: tuple[float, float]
    plunge_m: tuple[float, float]
    lift_N: tuple[float, float]
    alpha_static_rad: float
    plunge_static_m: float
    lift_static_N: float

    @property
    def lift_hidden_N(self) -> float:
        """Half-width of the measured-lift band [N]: lift changes smaller than this can hide in friction."""
        return 0.5 * (self.lift_N[1] - self.lift_N[0])


def friction_band(problem: "Problem", lam: float, commands: tuple[float, float],
                  friction_normal_N: float | None = None, pitch_friction_radius_m: float | None = None) -> FrictionBand:
    """Range of static plunge and pitch that Coulomb friction can hold at lambda for constant commands.

    Static equilibrium with friction: ``(K - q A(0)) x = w(commands) + E f`` with ``|f_h| <= mu_h m g`` and
    ``|f_alpha| <= mu_alpha m g b``, the surfaces (no friction) in equilibrium. Every such x lies in a
    parallelogram around the frictionless state; the ranges are its extremes, exactly
    ``x_static_i +/- sum_j |(K - qA)^-1_ij| F_j``.

    Parameters
    ----------
    problem : Problem    with ``[inertia]``
    lam : float          [-]
    commands : (float, float)   (beta_cmd, gamma_cmd) [rad]
    friction_normal_N, pitch_friction_radius_m : float, optional   as in :func:`simulate`

    The band's widths do not depend on the commands (the system is linear); only its centre does.
    """
    m = dynamic_model(problem, friction_normal_N=friction_normal_N, pitch_friction_radius_m=pitch_friction_radius_m)
    sys = _System(m, lam, "quasi-steady")
    w, _ = sys.forcing((float(commands[0]), float(commands[1])))
    kinv = np.linalg.inv(sys.kd)
    x = kinv @ w
    spread = np.abs(kinv[:, :2]) @ np.array([m.plunge_friction_force, m.pitch_friction_moment])
    k_h = m.stiffness[0, 0]
    h0, a0 = float(x[0]), float(x[1])
    return FrictionBand(alpha_rad=(a0 - float(spread[1]), a0 + float(spread[1])),
                        plunge_m=(h0 - float(spread[0]), h0 + float(spread[0])),
                        lift_N=(k_h * (h0 - float(spread[0])), k_h * (h0 + float(spread[0]))),
                        alpha_static_rad=a0, plunge_static_m=h0, lift_static_N=k_h * h0)

"""Schedules of a flexible wing's gearing vector against dynamic pressure (issue 12), and baselines.

:func:`solve_wing` builds the wing's :class:`LinearAeroelasticSystem` once and solves every point:

- ``max-roll``: maximise ``roll_moment`` with every command free (:func:`solve_system_lp`, ``max-output``);
- ``max-lift``: maximise ``lift`` likewise;
- ``min-effort``: hold the reference surface at ``held`` and minimise the sum of |delta| of the others
  subject to ``roll_moment >= target`` (``min-effort``);
- ``min-load``: minimise |root_bending| subject to ``roll_moment >= target`` and every limit, all
  commands free: one HiGHS LP per point (``scipy.optimize.linprog``), in variables (u, t):
  min t, -t <= M_bend u <= t, -M_roll u <= -target, |M_k u| <= b_k; certified like the others
  (:mod:`gearing_opt.optimise.wing.min_load`).

Continuity (:func:`wing_continuity`, docs/wing.md "Continuity"): the schedule is piecewise linear in q; with
``between_points`` (default) the limits hold at sampled interior points of every interval, with
``deflection_rate_deg_per_kPa`` every surface's actual deflection moves at most that much per kPa (min-effort's
held reference excluded), with ``q_margin`` every limit also holds at q (1 +/- q_margin). The points are then one
LP (``solve_system_lp(..., continuity=...)``; min-load: :mod:`gearing_opt.optimise.wing.min_load`).

``target`` is ``[schedule] roll_target_Nm`` or, by default, the rigid wing's roll of the reference surface
alone at ``held`` (q times its rigid map): the roll power the flexible wing is asked to keep.

Baselines: fixed gearing vectors g (each surface alone, the reversal-free gearing of every surface,
the user's ``[compare]`` sets), scaled at each q to the largest multiple t g that satisfies every
limit, t = min_k b_k / |M_k g|, with the sign giving positive roll; their roll is |t M_roll g|.
All results are SI; every point returned is re-evaluated with the system's own solve.

Flutter (a wing with ``[wing]`` inertia keys, :func:`gearing_opt.wing.flutter.wing_flutter`): the points with
q (1 + q_margin) > (1 - flutter_margin) q_F are ``excluded-flutter`` (the section's rule,
:func:`~gearing_opt.optimise.margin.exclusion_status`); the schedule and the baselines are solved on the others.

Refined mesh: the schedule's commands are also checked on the wing rebuilt with twice the stations
(:mod:`gearing_opt.optimise.wing.refined`), reported apart from the model's own dense check.

One solve builds the wing system once (shared by the schedule, its certification, the baselines and their
reversal pressures; the baselines' responses are kept for the report), the rigid reference once and the refined
wing once, all with one BLAS thread (:func:`gearing_opt.blas.single_blas_thread`: the same digits in any process).
The system keeps its maps per q (``reuse_maps``): the schedule's pressures are factorised once, and the baselines and
their certification are products with the kept maps.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ...blas import single_blas_thread
from ...system.limits import OutputLimit
from ...system.linear import LinearAeroelasticSystem, OutputMaps
from ...wing.analysis import gearing_vector, reversal_free_gearing, reversal_pressure
from ...wing.builder import rigid_wing_system, wing_system
from ...files.wing import WingProblem
from ...wing.flutter import wing_flutter
from ...dynamics.flutter import FlutterResult
from ..margin import exclusion_status, included_points
from ..pair_rows import pairs_of
from ..continuity import SystemContinuity, default_spacing, sample_count, system_dense_check
from .min_load import min_load_continuous, min_load_schedule
from .check import wing_warnings  # its old place, still importable
from ..fixed_gearing import UNBOUNDED, BaselineGrid, FixedGearing, baseline_grid, fixed_gearing_baseline
from .refined import RefinedCheck, refined_mesh_check
from ..section.shorthand import with_other_backend
from ..pointwise import Status, SystemLPResult, SystemObjective, solve_system_lp

#: reference deflection at rest [rad] without a deflection limit (the section's BETA_AT_REST); with one,
#: GEARING_AT_REST_FRACTION of that limit
GEARING_AT_REST = 1e-8
GEARING_AT_REST_FRACTION = 1e-6

__all__ = ["GEARING_AT_REST", "GEARING_AT_REST_FRACTION", "Baseline", "WingResult", "solve_wing", "wing_target", "baseline_gearings", "fixed_gearing", "min_load_schedule", "wing_warnings",
           "solve_wing_lp", "wing_continuity"]


@dataclass(frozen=True)
class Baseline:
    """A fixed gearing vector, scaled at each q to the limits.

    Attributes
    ----------
    label : str
    gearing : mapping str -> float   ratios to the reference [-] (the commands per unit scale)
    scale : ndarray (nq,)            largest admissible multiple t [rad of reference command]; NaN excluded
    roll : ndarray (nq,)             roll moment at t g [N m] (>= 0)
    binding : tuple[str, ...]        the limit that fixes t at each point ("" where none)
    reversal_pressure : float        roll reversal of the gearing [Pa], inf if none below divergence
    sign : ndarray (nq,)             +1 where t g gives positive roll, -1 where -t g does; NaN excluded
    stick : ndarray (nq,)            sign relative to the rigid wing's: -1 where the stick is flown reversed
                                     (past the gearing's reversal), +1 otherwise; NaN excluded
    values : ndarray (nq, p) or None   every output of the system at the commands (its own solve, the
                                     certification's); NaN where excluded or unbounded
    """

    label: str
    gearing: Mapping[str, float]
    scale: np.ndarray
    roll: np.ndarray
    binding: tuple[str, ...]
    reversal_pressure: float
    sign: np.ndarray
    stick: np.ndarray
    values: np.ndarray | None = None

    @property
    def command(self) -> np.ndarray:
        """Signed reference command at each point [rad]: ``sign * scale`` (the commands are command * g)."""
        return np.asarray(self.sign * self.scale)


@dataclass(frozen=True)
class WingResult:
    """A solved wing schedule (SI).

    Attributes
    ----------
    problem : WingProblem
    system : LinearAeroelasticSystem
    schedule : SystemLPResult        per point statuses, commands, every output, prices, active limits
    target : ndarray or None         roll target per point [N m] (min-effort, min-load)
    baselines : tuple[Baseline, ...]
    divergence_pressure : float      [Pa], inf if none
    rigid_roll : ndarray (m,)        the rigid wing's roll per unit q per rad of each surface [N m/(Pa rad)]
    solve_time : float               [s]
    pointwise : ndarray (nq,) or None   with a deflection rate: the objective of the same schedule without the
                                     rate rows (``schedule.objective``'s units; NaN where not solved)
    flutter : FlutterResult or None  the wing's flutter point (lambda = q [Pa]); None without inertia keys
    refined : RefinedCheck or None   the schedule's limits on the wing with twice the stations
                                     (:mod:`~gearing_opt.optimise.wing.refined`)
    """

    problem: WingProblem
    system: LinearAeroelasticSystem
    schedule: SystemLPResult
    target: np.ndarray | None
    baselines: tuple[Baseline, ...]
    divergence_pressure: float
    rigid_roll: np.ndarray
    solve_time: float
    pointwise: np.ndarray | None = None
    refined: RefinedCheck | None = None
    flutter: FlutterResult | None = None

    @property
    def flutter_pressure(self) -> float:
        """q_F [Pa] of the schedule's flutter limit (inf: none known)."""
        return math.inf if self.flutter is None else float(self.flutter.limit_lambda)

    def gearing(self, name: str) -> np.ndarray:
        """Actual deflection of ``name`` over the reference's at each point [-]; NaN where the reference is at
        rest: ``|delta_ref| <= max(GEARING_AT_REST, GEARING_AT_REST_FRACTION * its deflection limit)`` [rad]
        (solver noise of ~1e-11 rad gave gearings of 1e9)."""
        p = self.problem
        ref = self.schedule.output(p.reference)
        val = self.schedule.output(name)
        lim = [b.bound for b in p.limits if b.output == p.reference]
        rest = max([GEARING_AT_REST] + [GEARING_AT_REST_FRACTION * b for b in lim])
        with np.errstate(all="ignore"):
            return np.where(np.abs(ref) > rest, val / np.where(ref == 0, 1.0, ref), np.nan)


def wing_target(problem: WingProblem, rigid_roll: np.ndarray) -> np.ndarray:
    """The roll target at each point [N m] (module docstring)."""
    if problem.roll_target is not None:
        return np.full(problem.q.shape, problem.roll_target)
    held = problem.held if problem.held is not None else math.radians(1.0)
    j = problem.model.names.index(problem.reference)
    return np.asarray(problem.q * rigid_roll[j] * held)


def baseline_gearings(problem: WingProblem, system: LinearAeroelasticSystem | None = None
                      ) -> tuple[tuple[str, dict[str, float]], ...]:
    """(label, gearing) of each baseline: every surface alone, reversal-free, then ``[compare]``.

    The least-squares moment-cancelling gearing is labelled "reversal-free" only where
    :func:`reversal_pressure` finds no reversal below divergence; otherwise "least-moment (reverses)".
    ``system``: the problem's wing system if already built."""
    out: list[tuple[str, dict[str, float]]] = [(f"{n} alone", {n: 1.0}) for n in problem.model.names]
    if len(problem.model.names) > 1:
        free = reversal_free_gearing(problem)
        # least squares need not cancel the moment (TE surfaces on disjoint spans): check it does not reverse
        rev = reversal_pressure(problem, free, "roll", system)
        out.append(("reversal-free" if math.isinf(rev) else "least-moment (reverses)", free))
    for k, g in enumerate(problem.compare):
        out.append((f"compare {k + 1}", {problem.reference: 1.0, **dict(g)}))
    return tuple(out)


def fixed_gearing(system: LinearAeroelasticSystem, q: np.ndarray, limits: tuple[OutputLimit, ...],
                  u: np.ndarray, included: np.ndarray, maps: OutputMaps | None = None,
                  grid: BaselineGrid | None = None) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Largest admissible multiple of commands ``u`` at each q, its roll [N m] and binding limit.

    A thin wrapper of :func:`gearing_opt.optimise.fixed_gearing.fixed_gearing_baseline` with a command
    direction (``kind="command"``: the wing's gearings are commands) and ``roll_moment`` as the objective;
    ``roll`` is ``|roll_moment|`` at the largest multiple (inf where no limit sees ``u`` and it rolls), the binding
    limit the first of the baseline's ("" where none). ``maps``: the system's output maps at ``q[included]`` if
    already computed (shared by the baselines); ``grid``: the shared :func:`baseline_grid` (with the schedule's
    q margin and between-point samples; it replaces ``limits``, ``included`` and ``maps``)."""
    if grid is None:
        grid = baseline_grid(system, q, limits, included, maps=maps if np.any(included) else None)
    return _scaled(fixed_gearing_baseline(grid, u, objective="roll_moment", kind="command"))


def _scaled(base: FixedGearing) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """(scale, roll, binding) of :func:`fixed_gearing` from the baseline."""
    roll = np.where(np.isfinite(base.magnitude), np.abs(base.objective), base.objective)
    binding = tuple(b[0] if b and b[0] != UNBOUNDED else "" for b in base.binding)
    return base.magnitude, roll, binding


def solve_wing_lp(system: LinearAeroelasticSystem, q: np.ndarray, limits: tuple[OutputLimit, ...],
                  objective: SystemObjective, *, output: str, reference: str | None = None, held: float | None = None,
                  target: np.ndarray | None = None, divergence_margin: float = 0.2,
                  continuity: SystemContinuity | None = None) -> SystemLPResult:
    """:func:`solve_system_lp` with Clarabel, retried with the cvxpy backend where Clarabel stops short
    (``AlmostSolved``: seen on 2 of 10 random 2-6-surface wings of the tests, which have many near-parallel
    strip-incidence rows; the retry is certified the same way). ``continuity``: the coupling of the points
    (:func:`wing_continuity`; None: pointwise)."""
    return with_other_backend(lambda b: solve_system_lp(
        system, q, limits, objective, output=output, reference=reference, held=held, target=target,
        divergence_margin=divergence_margin, continuity=continuity, backend=b), "clarabel")


def wing_continuity(problem: WingProblem) -> SystemContinuity:
    """The coupling of the wing schedule's points (schedule variable q [Pa]): every surface's actual deflection
    rated at ``deflection_rate`` [rad per Pa] (not min-effort's held reference: it is constant), the limits
    between points (``between_points``, samples spaced as :class:`SystemContinuity`'s default) and at
    q (1 +/- q_margin)."""
    rate = problem.deflection_rate
    held = problem.objective == "min-effort"
    rates = {} if rate is None else {s: rate for s in problem.model.names if not (held and s == problem.reference)}
    return SystemContinuity(rates=rates, between=problem.between_points, q_margin=problem.q_margin,
                            tie_break=problem.tie_break)


def _schedule(problem: WingProblem, system: LinearAeroelasticSystem, target: np.ndarray,
              cont: SystemContinuity | None) -> SystemLPResult:
    q, lims, margin = problem.q, problem.limits, problem.divergence_margin
    if problem.objective != "min-load":
        held = problem.objective == "min-effort"  # max-roll, max-lift: every command free
        return solve_wing_lp(system, q, lims, "min-effort" if held else "max-output",
                             output="lift" if problem.objective == "max-lift" else "roll_moment",
                             reference=problem.reference if held else None, held=problem.held if held else None,
                             target=target if held else None, divergence_margin=margin, continuity=cont)
    pointwise = min_load_schedule(system, q, lims, target, margin, 0.0 if cont is None else cont.q_margin)
    if cont is None:
        return pointwise
    if not cont.coupled:  # pointwise: the dense check still says what the grid-point-only limits leave
        ok = np.flatnonzero([s is Status.OPTIMAL for s in pointwise.status])
        chk = system_dense_check(system, q, q, np.where(np.isin(np.arange(q.size), ok)[:, None], pointwise.commands,
                                                        np.nan), pairs_of(ok), lims)
        return dataclasses.replace(pointwise, between_max_violation=chk.max_violation, between_check=chk.as_dict())
    return min_load_continuous(pointwise, system, lims, target, cont)


def wing_baseline_grid(problem: WingProblem, system: LinearAeroelasticSystem, cont: SystemContinuity,
                       included: np.ndarray) -> BaselineGrid:
    """The baselines' shared maps under the schedule's own limits: at the grid points, at q (1 + s q_margin)
    and, with ``between_points``, at as many interior samples per interval as the schedule's rows use (the
    baselines' commands interpolated linearly in q, as the schedule's), so a baseline is held to what the
    schedule is held to (fair comparison)."""
    idx = np.flatnonzero(included)
    pairs = pairs_of(idx)
    k = sample_count(cont, problem.q[idx], pairs, default_spacing(cont, system, problem.q)) if cont.between else 0
    return baseline_grid(system, problem.q, problem.limits, included, q_margin=problem.q_margin, between_samples=k)


@single_blas_thread()
def solve_wing(problem: WingProblem) -> WingResult:
    """The wing's schedule and baselines (module docstring).

    Returns
    -------
    WingResult
        certified: every limit holds to 1e-7 relative at every returned point (the system's own solve);
        ``refined``: the schedule's largest violation on the wing with twice the stations.
    """
    t0 = time.perf_counter()
    system = wing_system(problem.model)
    rigid = rigid_wing_system(problem.model)
    rigid_roll = np.asarray(rigid.D1[rigid.find_output("roll_moment")]).copy()
    target = wing_target(problem, rigid_roll)
    cont = wing_continuity(problem)
    qd = system.divergence_pressure()
    flut = wing_flutter(problem) if problem.inertia is not None else None
    keep = _below_flutter(problem, qd, math.inf if flut is None else flut.limit_lambda)
    sub = problem if keep.all() else dataclasses.replace(problem, q=problem.q[keep])
    sched = _padded(_schedule(sub, system, target[keep], cont) if keep.any() else _empty(system, problem), keep,
                    problem.q)
    pointwise = None  # what the rate rows cost: the same schedule without them
    if cont.rates:
        pointwise = np.full(problem.q.shape, np.nan)
        if keep.any():
            pointwise[keep] = _schedule(sub, system, target[keep], dataclasses.replace(cont, rates={})).objective
    inc = included_points(problem.q, qd, problem.divergence_margin, problem.q_margin) & keep
    baselines = []
    grid = wing_baseline_grid(problem, system, cont, inc)
    for label, g in baseline_gearings(problem, system):
        ref = problem.reference if problem.reference in g else next(iter(g))
        u = gearing_vector(problem.model, g, ref)
        base = fixed_gearing_baseline(grid, u, objective="roll_moment", kind="command",
                                      orientation=float(rigid_roll @ u))
        scale, roll, binding = _scaled(base)
        baselines.append(Baseline(label=label, gearing=dict(zip(problem.model.names, u.tolist())), scale=scale,
                                  roll=roll, binding=binding, sign=base.sign, stick=base.stick, values=base.values,
                                  reversal_pressure=reversal_pressure(problem.model, dict(zip(problem.model.names, u)),
                                                                      "roll", system)))
    refined = refined_mesh_check(problem.model, problem.q, problem.limits, sched, problem.q_margin)
    return WingResult(problem=problem, system=system, schedule=sched,
                      target=target if problem.objective in ("min-effort", "min-load") else None,
                      baselines=tuple(baselines), divergence_pressure=qd, rigid_roll=rigid_roll,
                      solve_time=time.perf_counter() - t0, pointwise=pointwise, flutter=flut, refined=refined)


def _below_flutter(problem: WingProblem, q_d: float, q_f: float) -> np.ndarray:
    """Mask of the points not ``excluded-flutter`` (module docstring)."""
    status = exclusion_status(problem.q, q_d, problem.divergence_margin, q_f, problem.flutter_margin, problem.q_margin)
    return np.array([s != Status.EXCLUDED_FLUTTER for s in status], dtype=bool)


def _empty(system: LinearAeroelasticSystem, problem: WingProblem) -> SystemLPResult:
    """A schedule of no points (every point is excluded-flutter)."""
    m, p, nl = len(system.inputs), len(system.outputs), len(problem.limits)
    return SystemLPResult(q=problem.q[:0], status=(), inputs=system.inputs, outputs=system.outputs,
                          limits=tuple(lim.output for lim in problem.limits), commands=np.zeros((0, m)),
                          values=np.zeros((0, p)), objective=np.zeros(0), prices=np.zeros((0, nl)), active=(),
                          solver_status="not solved", iterations=0, solve_time=0.0)


def _padded(res: SystemLPResult, keep: np.ndarray, q: np.ndarray) -> SystemLPResult:
    """``res`` (solved at ``q[keep]``) on the whole grid: the other points ``excluded-flutter``, NaN."""
    if keep.all():
        return res
    idx = np.flatnonzero(keep)

    def put(a: np.ndarray) -> np.ndarray:
        out = np.full((q.shape[0],) + a.shape[1:], np.nan)
        out[idx] = a
        return out

    status: list[Status] = [Status.EXCLUDED_FLUTTER] * q.shape[0]
    active: list[tuple[str, ...]] = [()] * q.shape[0]
    for j, i in enumerate(idx):
        status[i], active[i] = res.status[j], res.active[j]
    k = res.continuity_shortfall_index
    return dataclasses.replace(res, q=q, status=tuple(status), commands=put(res.commands), values=put(res.values),
                               objective=put(res.objective), prices=put(res.prices), active=tuple(active),
                               pointwise_objective=None if res.pointwise_objective is None
                               else put(res.pointwise_objective),
                               continuity_shortfall_index=None if k is None else int(idx[k]),
                               degenerate=None if res.degenerate is None else np.isin(np.arange(q.shape[0]),
                                                                                       idx[res.degenerate]))

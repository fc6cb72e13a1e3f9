"""The Python API's load, solve and result: ``go.load(path)`` (any kind of problem file) and
``go.solve(problem, ...)`` -> :class:`Solution` (``go.Solution``) for every kind of problem (te/le section,
``[[surface]]`` file, ``[wing]`` file) and every solver. ``go.Result``, ``go.SurfacesSolution`` and
``go.WingSolution`` are the same class (aliases kept for scripts; ``Solution.kind`` tells the kinds apart).

The optimisers return plain data (:class:`gearing_opt.optimise.result.Result`, ``SurfacesResult``,
``WingResult``); a :class:`Solution` wraps one for a user: the result folder's tables as DataFrames (built by the
functions the writers use, :func:`gearing_opt.shell.dispatch.tables_any`), ``summary.json``'s dict, the shadow prices
as one table, figures as matplotlib objects (new, or drawn into a given Axes) and writing the result folder
(:func:`gearing_opt.shell.dispatch.write_any`). A te/le schedule frame carries a ``lam`` alias of the ``lambda`` column
(``lambda`` is a Python keyword, so ``res.schedule.query("lambda < 1")`` cannot work; ``res.schedule.query("lam <
1")`` does); the alias is in the API's frame only, never in ``schedule.csv``.

Everything heavy (pandas, the optimisers, matplotlib) is imported when first used, so ``import
gearing_opt`` stays cheap.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Mapping, cast, overload

from ..files.kind import ProblemKind
from ..options import BACKENDS, SOLVERS, WARM_STARTS, Backend, Solver, WarmStart

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .dispatch import AnyResult
    from ..dynamics.flutter import FlutterResult
    from ..optimise.result import Result as SolvedSchedule
    from ..optimise.surfaces.schedule import SurfacesResult
    from ..optimise.wing.schedule import WingResult
    from ..files.section import Problem
    from ..files.surfaces import SurfacesProblem
    from ..files.wing import WingProblem

__all__ = ["Solution", "Result", "SurfacesSolution", "WingSolution", "load", "solve", "flutter", "SOLVERS", "SOLVER_OPTIONS",
           "KIND_OPTIONS", "PLOT_OPTIONS", "LAMBDA_ALIAS", "SHADOW_PRICE_COLUMNS"]

#: the options of ``go.solve`` and the solver each one belongs to
SOLVER_OPTIONS: dict[str, str] = {"backend": "convex", "multistart": "nonlinear", "seed": "nonlinear",
                                  "warm_start": "nonlinear"}
#: the ``go.solve`` options each kind of problem takes (``solver`` only ``"convex"`` for the n-surface and wing
#: kinds: their schedules are LPs); any other option given for that kind is a ValueError
KIND_OPTIONS: dict[str, tuple[str, ...]] = {"section": ("solver", "backend", "multistart", "seed", "warm_start"),
                                            "surfaces": ("solver", "backend"), "wing": ("solver",)}
#: the options of ``Solution.plot`` each kind takes (besides ``ax``)
PLOT_OPTIONS: dict[str, tuple[str, ...]] = {"section": ("x",), "surfaces": (), "wing": ()}
#: the schedule frame's alias of ``lambda`` (a Python keyword) for ``DataFrame.query`` and attribute access
LAMBDA_ALIAS = "lam"
#: columns of :attr:`Solution.shadow_prices`, every kind
SHADOW_PRICE_COLUMNS: tuple[str, ...] = ("lambda", "limit", "price", "unit", "dynamic_pressure_Pa")
#: the objective's unit of the n-surface and wing objectives, by the output maximised (``"deg"``: an effort in
#: degrees of deflection, the LP's radians converted)
_OBJECTIVE_OUTPUT: dict[str, str] = {"max-lift": "lift", "max-control-power": "lift", "robust-max-lift": "lift",
                                     "max-roll": "roll_moment", "min-load": "root_bending", "min-effort": ""}


def plot_kinds(kind: str) -> tuple[str, ...]:
    """The figure kinds :meth:`Solution.plot` draws for a solution of ``kind`` (``"section"``, ``"surfaces"``,
    ``"wing"``): the report layer's ``FIGURE_KINDS``, ``SURFACES_FIGURE_KINDS``, ``WING_FIGURE_KINDS``."""
    if kind == "section":
        from ..report.figures.section import FIGURE_KINDS

        return FIGURE_KINDS
    if kind == "surfaces":
        from ..report.figures.section import SURFACES_FIGURE_KINDS

        return SURFACES_FIGURE_KINDS
    from ..report.figures.wing import WING_FIGURE_KINDS

    return WING_FIGURE_KINDS


class _PlotKinds:
    """``Solution.PLOT_KINDS``: kind -> :func:`plot_kinds` (the report modules imported on first access)."""

    def __get__(self, obj: object, owner: type | None = None) -> dict[str, tuple[str, ...]]:
        return {k: plot_kinds(k) for k in KIND_OPTIONS}


@dataclass(frozen=True, eq=False)  # holds DataFrames
class Solution:
    """A solved schedule of any kind (what :func:`gearing_opt.solve` returns); ``go.Result``,
    ``go.SurfacesSolution`` and ``go.WingSolution`` are this class.

    Attributes
    ----------
    problem : Problem | SurfacesProblem | WingProblem
    kind : "section" | "surfaces" | "wing"
    schedule : DataFrame     one row per point: ``schedule.csv``'s columns and values (full precision); te/le:
                             the solver's schedule (``schedule.csv`` without the per-surface ``te_*``/``le_*``
                             columns) then ``lam`` (= ``lambda``, for ``schedule.query("lam < 1")``)
    baselines : DataFrame    ``baselines.csv``'s; empty (no columns) where the folder has none
    scenarios : DataFrame or None   ``scenarios.csv``'s (robust-max-lift); None where not robust
    summary : dict           what ``summary.json`` holds (non-finite floats as floats)
    tables : mapping         every CSV of the result folder, file name -> DataFrame, exactly its columns and values
    result : the optimiser's plain result (``optimise.result.Result``, ``SurfacesResult``, ``WingResult``)
    """

    problem: "Problem | SurfacesProblem | WingProblem"
    kind: ProblemKind
    schedule: "pd.DataFrame"
    baselines: "pd.DataFrame"
    scenarios: "pd.DataFrame | None"
    summary: dict[str, Any]
    tables: Mapping[str, "pd.DataFrame"]
    result: "AnyResult"

    #: kind -> the figure kinds :meth:`plot` draws (:func:`plot_kinds`)
    PLOT_KINDS = _PlotKinds()

    @classmethod
    def from_solved(cls, solved: "AnyResult") -> "Solution":
        """The user's solution of an optimiser's plain result (any kind)."""
        import pandas as pd

        from .dispatch import kind_of, summary_any, tables_any

        tables = tables_any(solved)
        summary = summary_any(solved)
        kind = kind_of(solved) or "surfaces"
        if kind == "section":
            solved = cast("SolvedSchedule", solved)
            sched = solved.schedule
            if LAMBDA_ALIAS not in sched.columns and "lambda" in sched.columns:
                sched = sched.assign(**{LAMBDA_ALIAS: sched["lambda"].to_numpy()})
            return cls(problem=solved.problem, kind="section", schedule=sched, baselines=solved.baselines,
                       scenarios=solved.scenarios, summary=summary, tables=tables, result=solved)
        return cls(problem=solved.problem, kind=kind, schedule=tables["schedule.csv"],
                   baselines=tables.get("baselines.csv", pd.DataFrame()), scenarios=tables.get("scenarios.csv"),
                   summary=summary, tables=tables, result=solved)

    def solved(self) -> "AnyResult":
        """The optimiser's plain result (``.result``; te/le: the contract's tables exactly, without ``lam``)."""
        return self.result

    def write(self, out_dir: str | Path, figures: bool = True) -> Path:
        """Write ``out_dir/<name>/`` whole or not at all, the folder ``gearing-opt solve`` writes (tables, summary,
        report; figures unless ``figures=False``; ``.inputs-hash`` when the problem's file is still there).

        Returns
        -------
        Path   ``out_dir/<name>``
        """
        from .dispatch import write_any

        return write_any(self.result, out_dir, figures=figures)

    def plot(self, kind: str, ax: "Axes | None" = None, **opts: Any) -> "Figure":
        """One of the report's figures as a matplotlib ``Figure`` (restyle it, ``fig.savefig(...)``).

        Parameters
        ----------
        kind : one of ``Solution.PLOT_KINDS[self.kind]`` (te/le e.g. ``"schedule"``; ``[[surface]]`` e.g.
               ``"surfaces_lift"``, or the stem of its file in the result folder, ``"lift"``; wing e.g. ``"roll"``)
        ax : matplotlib Axes, optional
            Draw into this Axes and return its figure (not resized or re-laid out); None: a new Figure each call.
            Of a two-panel figure (te/le ``schedule``, ``limits``; ``surfaces_limits``; wing ``gearing``,
            ``spanwise``) only the main, upper panel is drawn into ``ax``.
        opts : ``PLOT_OPTIONS[self.kind]``: te/le ``x``, the horizontal axis (``"lambda"``, the default,
               ``"velocity_m_s"``, ``"dynamic_pressure_Pa"``); none for the other kinds

        Raises
        ------
        ValueError   an unknown ``kind``, option or ``x`` (one line naming the valid ones)
        TypeError    ``ax`` is not a matplotlib Axes
        """
        allowed = plot_kinds(self.kind)
        stems: dict[str, str] = {}
        if self.kind == "surfaces":
            from ..report.figures.section import SURFACES_FIGURES

            stems = {name.rsplit(".", 1)[0]: k for name, (k, _) in SURFACES_FIGURES.items()}
        kind = stems.get(kind, kind)
        if kind not in allowed:
            raise ValueError(f"kind must be one of {', '.join(allowed)}, got {kind!r}")
        bad = [k for k in opts if k not in PLOT_OPTIONS[self.kind]]
        if bad:
            raise ValueError(f"plot option {bad[0]}={opts[bad[0]]!r} does not apply to a {self.kind} solution (its "
                             f"options: {', '.join(('ax',) + PLOT_OPTIONS[self.kind])})")
        if ax is not None:
            from matplotlib.axes import Axes

            if not isinstance(ax, Axes):
                raise TypeError(f"ax must be a matplotlib Axes, got {type(ax).__name__} {ax!r} (give x= by keyword)")
        fig: Figure
        if self.kind == "section":
            from ..report.figures.section import make_figure

            plain = cast("SolvedSchedule", self.result)
            x = opts.get("x")
            fig = make_figure(kind, plain.problem, self.schedule, self.baselines, self.summary,
                              scenarios=self.scenarios, x="lambda" if x is None else x, ax=ax)
        elif self.kind == "surfaces":
            from ..report.figures.section import make_surfaces_figure
            from ..report.surfaces import surfaces_landmarks

            surf = cast("SurfacesResult", self.result)
            fig = make_surfaces_figure(kind, surf.problem, self.schedule, surfaces_landmarks(surf),
                                       self.tables.get("baselines.csv"), ax=ax)
        else:
            from ..report.figures.wing import make_wing_figure

            fig = make_wing_figure(kind, cast("WingResult", self.result), ax=ax)
        return fig

    @property
    def shadow_prices(self) -> "pd.DataFrame":
        """The shadow prices of the binding limits as one long table, the same columns for every kind
        (:data:`SHADOW_PRICE_COLUMNS`): ``lambda`` (NaN for a wing, whose schedule variable is q),
        ``limit``, ``price``, ``unit``, ``dynamic_pressure_Pa``; one row per (limit, point) where the limit binds,
        sorted by limit then q.

        ``price`` is the objective gained per unit increase of the limit's bound, in ``unit``: per degree of an
        angle limit, per N m of a torque or moment limit, per unit of a dimensionless one (``cl_max``); the
        objective in its own unit (lift N, roll moment N m) or, for min-effort, the effort saved in degrees.
        te/le: from ``summary["shadow_prices"]``; ``[[surface]]`` and wing: the duals the system LP returns
        (``SystemLPResult.prices``; robust-max-lift: each scenario's limit, named ``<limit>@<scenario>`` as in
        ``active_constraints``). Empty (with those columns) where no limit binds or the solver reports no dual
        values (te/le min-effort and nonlinear; points not solved)."""
        import pandas as pd

        rows = self._section_prices() if self.kind == "section" else self._system_prices()
        frame = pd.DataFrame(rows, columns=list(SHADOW_PRICE_COLUMNS))
        frame = frame.astype({"lambda": float, "price": float, "dynamic_pressure_Pa": float})
        return frame.sort_values(["limit", "dynamic_pressure_Pa"], kind="stable", ignore_index=True)

    def _section_prices(self) -> list[tuple[float, str, float, str, float]]:
        lam = self.schedule["lambda"].to_numpy(dtype=float)
        q = (self.schedule["dynamic_pressure_Pa"].to_numpy(dtype=float) if "dynamic_pressure_Pa" in self.schedule
             else lam * math.nan)
        rows: list[tuple[float, str, float, str, float]] = []
        prices = self.summary.get("shadow_prices") or {}
        for limit, entry in prices.items():
            if not isinstance(entry, dict):
                continue
            unit = str(entry.get("unit", ""))
            values = entry.get("values")
            for i, v in enumerate([] if values is None else values):
                if i < len(lam) and v is not None and isinstance(v, (int, float)) and not math.isnan(v):
                    rows.append((float(lam[i]), str(limit), float(v), unit, float(q[i])))
        return rows

    def _system_prices(self) -> list[tuple[float, str, float, str, float]]:
        from ..system.stack import SEPARATOR

        res = cast("SurfacesResult | WingResult", self.result)
        lp = cast("WingResult", res).schedule if self.kind == "wing" else cast("SurfacesResult", res).lp
        if lp is None:
            return []
        problem = res.problem
        grid_lam = getattr(problem, "lambdas", None)
        output = _OBJECTIVE_OUTPUT[problem.objective]
        objective_unit = res.system.output_unit(output) if output else "deg"
        rows: list[tuple[float, str, float, str, float]] = []
        for k, name in enumerate(lp.limits):
            scenario, _, out = name.rpartition(SEPARATOR)
            unit = res.system.output_unit(out)
            label = f"{out}@{scenario}" if scenario else out
            scale = (math.pi / 180.0 if unit == "rad" else 1.0) * (180.0 / math.pi if not output else 1.0)
            per = "deg" if unit == "rad" else (f"unit of {out}" if unit == "-" else unit)
            for j, qv in enumerate(lp.q):
                v = float(lp.prices[j, k])
                if name in lp.active[j] and math.isfinite(v):
                    i = int(abs(problem.q - qv).argmin())
                    lam = float(grid_lam[i]) if grid_lam is not None else math.nan
                    rows.append((lam, label, v * scale, f"{objective_unit} per {per}", float(qv)))
        return rows

    def __repr__(self) -> str:
        counts = self._status_counts()
        statuses = ", ".join(f"{k} {v}" for k, v in counts.items())
        return (f"<Solution {self.kind} {self.problem.name!r}: {len(self.schedule)} points, objective "
                f"{self._objective()}, {statuses}>")

    def _repr_html_(self) -> str:
        rows = [("kind", self.kind), ("name", self.problem.name), ("objective", self._objective()),
                ("points", str(len(self.schedule))),
                ("statuses", ", ".join(f"{k} {v}" for k, v in self._status_counts().items()))]
        for key, value in self.summary.items():  # the headline numbers: the summary's top-level scalars
            if isinstance(value, (int, float)) and not isinstance(value, bool) and len(rows) < 16:
                rows.append((key, f"{value:.6g}"))
        body = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                       for k, v in rows)
        return f"<table>{body}</table>"

    def _objective(self) -> str:
        return str(self.summary.get("objective", ""))

    def _status_counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for s in self.schedule["status"].astype(str):
            counts[s] = counts.get(s, 0) + 1
        return counts


#: the names of the former per-kind classes, kept for scripts: one class (tell the kinds apart by ``.kind``)
Result = Solution
SurfacesSolution = Solution
WingSolution = Solution


def load(path: str | Path) -> "Problem | SurfacesProblem | WingProblem":
    """A problem of any kind from its file, by its tables: ``[[surface]]`` tables -> ``SurfacesProblem``,
    ``[wing]`` -> ``WingProblem``, otherwise the te/le section -> ``Problem`` (as :func:`load_problem`).

    Raises
    ------
    ProblemError   a bad file (one line naming the file, table, key and value)
    """
    from .dispatch import load_any

    return load_any(path)


def flutter(problem: "Problem | WingProblem", lam_range: tuple[float, float] | None = None, points: int = 200,
            **options: Any) -> "FlutterResult":
    """``go.flutter``: the lowest flutter point of a te/le section with ``[inertia]``
    (:func:`gearing_opt.dynamics.flutter.flutter`; ``undamped=``) or of a wing with ``[wing]`` inertia keys
    (:func:`gearing_opt.wing.flutter.wing_flutter`; ``lam_range`` is then a q range [Pa], ``modes=`` the natural
    modes kept). Both return :class:`~gearing_opt.dynamics.flutter.FlutterResult`."""
    from ..files.wing import WingProblem

    if isinstance(problem, WingProblem):
        from ..wing.flutter import wing_flutter

        return wing_flutter(problem, lam_range, points, **options)
    from ..dynamics.flutter import flutter as section_flutter

    return section_flutter(problem, lam_range, points, **options)


def _check_choice(name: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(repr(a) for a in allowed)}, got {value!r}")


@overload
def solve(problem: "Problem", solver: Solver | None = None, *, backend: Backend | None = None,
          multistart: int | None = None, seed: int | None = None,
          warm_start: WarmStart | None = None) -> Solution: ...


@overload
def solve(problem: "SurfacesProblem", solver: Literal["convex"] | None = None, *, backend: Backend | None = None,
          multistart: None = None, seed: None = None, warm_start: None = None) -> Solution: ...


@overload
def solve(problem: "WingProblem", solver: Literal["convex"] | None = None, *, backend: None = None,
          multistart: None = None, seed: None = None, warm_start: None = None) -> Solution: ...


def solve(problem: "Problem | SurfacesProblem | WingProblem", solver: Solver | None = None, *,
          backend: Backend | None = None, multistart: int | None = None, seed: int | None = None,
          warm_start: WarmStart | None = None) -> Solution:
    """Optimise a problem's schedule.

    Parameters
    ----------
    problem : Problem | SurfacesProblem | WingProblem
        A te/le section takes every option below; an n-surface problem ``solver="convex"`` and ``backend``; a
        wing ``solver="convex"`` only (:data:`KIND_OPTIONS`).
    solver : "convex" | "nonlinear", optional
        Overrides ``[schedule] solver``. ``"convex"``: LPs on the linear model (Clarabel); needs
        ``[aero] lift_model = "linear"``. ``"nonlinear"``: CasADi + IPOPT, any lift model.
    backend : "clarabel" | "cvxpy", optional
        Convex only. ``"clarabel"`` (default): Clarabel's own API on one sparse block LP; ``"cvxpy"``:
        the same LPs through cvxpy with Clarabel.
    multistart : int, optional
        Nonlinear only. Extra starts per lambda point (>= 0); default ``[schedule] multistart``, else 0
        (more for a table lift model).
    seed : int, optional
        Nonlinear only. Seed of the random starts (default 0).
    warm_start : "convex" | "zero", optional
        Nonlinear only. Start from the convex solution of the linearised problem (default) or from zero
        commands.

    Returns
    -------
    Solution   every kind: ``.kind``, ``.schedule``, ``.baselines``, ``.scenarios``, ``.tables`` (DataFrames),
               ``.summary`` (dict), ``.shadow_prices``, ``.write(out_dir)``, ``.plot(kind, ax=None)``

    Raises
    ------
    ValueError   an unknown solver or option value, or an option of the other solver (the message
                 says which solver the option belongs to), or an option the problem's kind does not take
                 (the message names the option and the kind); an unknown keyword is Python's ``TypeError``
    TypeError    ``problem`` is none of the three kinds
    """
    from .dispatch import kind_of

    kind = kind_of(problem) if type(problem).__name__.endswith("Problem") else None
    if kind is None:
        raise TypeError(f"solve takes a Problem, SurfacesProblem or WingProblem (go.load), got {type(problem).__name__}")
    given = {"solver": solver, "backend": backend, "multistart": multistart, "seed": seed, "warm_start": warm_start}
    options = _checked_options(kind, given, problem)
    if kind == "section":
        from ..optimise.solve import solve as solve_schedule

        return Solution.from_solved(solve_schedule(cast("Problem", problem), options.pop("solver"), **options))
    if kind == "wing":
        from ..optimise.wing.schedule import solve_wing

        return Solution.from_solved(solve_wing(cast("WingProblem", problem)))
    from ..optimise.surfaces.schedule import solve_surfaces

    return Solution.from_solved(solve_surfaces(cast("SurfacesProblem", problem), backend=backend or "clarabel"))


def _checked_options(kind: str, given: Mapping[str, Any], problem: Any) -> dict[str, Any]:
    """The options given (not None), after a one-line ValueError for an option ``kind`` does not take, an option of
    the other solver or a value not allowed; a section's gain its ``solver`` (``[schedule] solver`` if not given)."""
    options = {k: v for k, v in given.items() if v is not None}
    allowed = KIND_OPTIONS[kind]
    for name, value in options.items():
        if name not in allowed:
            raise ValueError(f"solve option {name}={value!r} does not apply to a {kind} problem (its options: "
                             f"{', '.join(allowed)})")
    if kind != "section" and options.get("solver", "convex") != "convex":
        raise ValueError(f"solve option solver={options['solver']!r} does not apply to a {kind} problem (its "
                         "schedule is an LP: solver='convex' or none)")
    if kind == "section":
        chosen = options.setdefault("solver", problem.schedule.solver)
        _check_choice("solver", chosen, SOLVERS)
        for k in options:
            if k != "solver" and SOLVER_OPTIONS[k] != chosen:
                raise ValueError(f"solve option {k}={options[k]!r} belongs to solver {SOLVER_OPTIONS[k]!r}; this "
                                 f"solve uses solver {chosen!r} (set solver={SOLVER_OPTIONS[k]!r} or drop {k})")
    for name, values in (("backend", BACKENDS), ("warm_start", WARM_STARTS)):
        if name in options:
            _check_choice(name, options[name], values)
    for k in ("multistart", "seed"):
        v = options.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
            raise ValueError(f"{k} must be an integer >= 0, got {v!r}")
    return options

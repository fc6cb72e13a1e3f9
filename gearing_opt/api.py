"""The Python API's load, solve and results: ``go.load(path)`` (any kind of problem file) and
``go.solve(problem, ...)`` -> ``go.Result`` (te/le section), ``go.SurfacesSolution`` (``[[surface]]`` file) or
``go.WingSolution`` (``[wing]`` file).

The optimisers return plain data (:class:`gearing_opt.optimise.result.Result`: the problem, the
contract's tables and the summary); this module wraps it for a user: writing the result folder,
figures as matplotlib objects, the shadow prices as a table, and a ``lam`` alias of the ``lambda``
column (``lambda`` is a Python keyword, so ``res.schedule.query("lambda < 1")`` cannot work;
``res.schedule.query("lam < 1")`` does). The alias is in the API's frame only, never in
``schedule.csv``.

The n-surface and wing results hold the tables of their result folder as DataFrames built by the functions
the command line writes them with (:func:`gearing_opt.dispatch.tables_any`), write the same folder
(:func:`gearing_opt.dispatch.write_any`) and draw the report's figures as matplotlib objects.

Everything heavy (pandas, the optimisers, matplotlib) is imported when first used, so ``import
gearing_opt`` stays cheap.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Mapping, overload

from .options import BACKENDS, SOLVERS, WARM_STARTS, Backend, Solver, WarmStart

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from .optimise.result import Result as SolvedSchedule
    from .optimise.surfaces_schedule import SurfacesResult
    from .optimise.wing_schedule import WingResult
    from .problem import Problem
    from .surfaces_problem import SurfacesProblem
    from .wing.problem import WingProblem

__all__ = ["Result", "SurfacesSolution", "WingSolution", "load", "solve", "SOLVERS", "SOLVER_OPTIONS",
           "KIND_OPTIONS", "LAMBDA_ALIAS"]

#: the options of ``go.solve`` and the solver each one belongs to
SOLVER_OPTIONS: dict[str, str] = {"backend": "convex", "multistart": "nonlinear", "seed": "nonlinear",
                                  "warm_start": "nonlinear"}
#: the ``go.solve`` options each kind of problem takes (``solver`` only ``"convex"`` for the n-surface and wing
#: kinds: their schedules are LPs); any other option given for that kind is a ValueError
KIND_OPTIONS: dict[str, tuple[str, ...]] = {"section": ("solver", "backend", "multistart", "seed", "warm_start"),
                                            "surfaces": ("solver", "backend"), "wing": ("solver",)}
#: the schedule frame's alias of ``lambda`` (a Python keyword) for ``DataFrame.query`` and attribute access
LAMBDA_ALIAS = "lam"
#: columns of :attr:`Result.shadow_prices`
SHADOW_PRICE_COLUMNS: tuple[str, ...] = ("lambda", "limit", "price", "unit")


@dataclass(frozen=True)
class Result:
    """A solved schedule (what :func:`gearing_opt.solve` returns).

    Attributes
    ----------
    problem : Problem
    schedule : DataFrame        one row per lambda: the contract's ``schedule.csv`` columns, then ``lam``
                                (the same values as ``lambda``, for ``schedule.query("lam < 1")``)
    baselines : DataFrame       long format, the contract's ``baselines.csv`` columns
    scenarios : DataFrame or None   robust-max-lift only: schedule columns plus ``scenario``
    summary : dict              what ``summary.json`` holds (floats; inf and NaN as floats)
    """

    problem: "Problem"
    schedule: "pd.DataFrame"
    baselines: "pd.DataFrame"
    scenarios: "pd.DataFrame | None"
    summary: dict[str, Any]

    @classmethod
    def from_solved(cls, solved: "SolvedSchedule") -> "Result":
        """The user's result of an optimiser's plain one (adds the ``lam`` column to a copy of the schedule)."""
        sched = solved.schedule
        if LAMBDA_ALIAS not in sched.columns and "lambda" in sched.columns:
            sched = sched.assign(**{LAMBDA_ALIAS: sched["lambda"].to_numpy()})
        return cls(problem=solved.problem, schedule=sched, baselines=solved.baselines, scenarios=solved.scenarios,
                   summary=solved.summary)

    def solved(self) -> "SolvedSchedule":
        """The optimiser's plain result: the contract's tables exactly, without the ``lam`` alias."""
        from .optimise.result import Result as SolvedSchedule

        sched = self.schedule.drop(columns=[LAMBDA_ALIAS]) if LAMBDA_ALIAS in self.schedule.columns else self.schedule
        return SolvedSchedule(problem=self.problem, schedule=sched, baselines=self.baselines,
                              scenarios=self.scenarios, summary=self.summary)

    def write(self, out_dir: str | Path, figures: bool = True) -> Path:
        """Write ``out_dir/<name>/`` whole or not at all (tables, summary, report; figures unless
        ``figures=False``), as ``gearing-opt solve`` does, with ``.inputs-hash`` when the problem came
        from a file.

        Returns
        -------
        Path   ``out_dir/<name>``
        """
        from .output import write_result

        return write_result(self.solved(), out_dir, figures=figures)

    def plot(self, kind: str, x: str | None = None) -> "Figure":
        """One of the report's figures as a matplotlib ``Figure`` (restyle it, ``fig.savefig(...)``).

        Parameters
        ----------
        kind : one of ``gearing_opt.report.figures.FIGURE_KINDS`` (e.g. ``"schedule"``)
        x : the horizontal axis, ``"lambda"`` (the figures' default), or another the report layer offers
            (velocity, dynamic pressure); None: the default

        Raises
        ------
        ValueError   an unknown ``kind`` or ``x`` (the message lists the valid ones)
        """
        figures = importlib.import_module("gearing_opt.report.figures")
        make_figure = getattr(figures, "make_figure", None)
        if make_figure is None:
            raise NotImplementedError("Result.plot needs gearing_opt.report.figures.make_figure, which this "
                                      "version of the report layer does not have")
        solved = self.solved()
        kwargs: dict[str, Any] = {"scenarios": solved.scenarios}
        if x is not None:
            kwargs["x"] = x
        fig: Figure = make_figure(kind, solved.problem, solved.schedule, solved.baselines, solved.summary, **kwargs)
        return fig

    @property
    def shadow_prices(self) -> "pd.DataFrame":
        """The shadow prices of the binding limits as a long table: one row per (limit, lambda) where the
        limit binds, columns ``lambda, limit, price, unit`` (``price`` in ``unit``: the objective's
        gain per degree of an angle limit, per N m of a torque limit, per unit of ``cl_max``; from
        ``summary["shadow_prices"]``). Empty (with those columns) when no limit binds or the solver
        reports no dual values (min-effort, nonlinear)."""
        import math

        import pandas as pd

        lam = self.schedule["lambda"].to_numpy(dtype=float)
        rows: list[tuple[float, str, float, str]] = []
        prices = self.summary.get("shadow_prices") or {}
        for limit, entry in prices.items():
            if not isinstance(entry, dict):
                continue
            unit = str(entry.get("unit", ""))
            values = entry.get("values") or []
            for i, v in enumerate(values):
                if i < len(lam) and v is not None and isinstance(v, (int, float)) and not math.isnan(v):
                    rows.append((float(lam[i]), str(limit), float(v), unit))
        frame = pd.DataFrame(rows, columns=list(SHADOW_PRICE_COLUMNS))
        return frame.sort_values(["limit", "lambda"], kind="stable", ignore_index=True)


@dataclass(frozen=True, eq=False)  # holds DataFrames
class _FolderSolution:
    """The shared part of :class:`SurfacesSolution` and :class:`WingSolution`."""

    schedule: "pd.DataFrame"
    baselines: "pd.DataFrame"
    tables: Mapping[str, "pd.DataFrame"]
    summary: dict[str, Any]

    @staticmethod
    def _parts(solved: "SurfacesResult | WingResult") -> dict[str, Any]:
        import pandas as pd

        from .dispatch import summary_any, tables_any

        tables = tables_any(solved)
        empty = pd.DataFrame()
        return {"schedule": tables["schedule.csv"], "baselines": tables.get("baselines.csv", empty),
                "tables": tables, "summary": summary_any(solved)}

    def _solved(self) -> "SurfacesResult | WingResult":
        raise NotImplementedError

    def write(self, out_dir: str | Path, figures: bool = True) -> Path:
        """Write ``out_dir/<name>/`` whole or not at all, the folder ``gearing-opt solve`` writes (tables, summary,
        report; figures unless ``figures=False``; ``.inputs-hash`` when the problem's file is still there).

        Returns
        -------
        Path   ``out_dir/<name>``
        """
        from .dispatch import write_any

        return write_any(self._solved(), out_dir, figures=figures)


@dataclass(frozen=True, eq=False)
class SurfacesSolution(_FolderSolution):
    """A solved n-surface (``[[surface]]``) schedule (what :func:`gearing_opt.solve` returns for one).

    Attributes
    ----------
    problem : SurfacesProblem
    schedule : DataFrame     ``schedule.csv``'s columns and values (full precision), one row per lambda
    baselines : DataFrame    ``baselines.csv``'s; empty (no columns) when the folder has no baselines.csv
    tables : mapping         every CSV of the result folder, file name -> DataFrame (``.scenarios``:
                             ``scenarios.csv``, None when absent)
    summary : dict           what ``summary.json`` holds (non-finite floats as floats)
    result : SurfacesResult  the optimiser's result (arrays in SI units, the system, the LP's status)
    """

    problem: "SurfacesProblem"
    result: "SurfacesResult"

    @classmethod
    def from_solved(cls, solved: "SurfacesResult") -> "SurfacesSolution":
        """The user's result of the optimiser's."""
        return cls(problem=solved.problem, result=solved, **cls._parts(solved))

    def _solved(self) -> "SurfacesResult":
        return self.result

    @property
    def scenarios(self) -> "pd.DataFrame | None":
        """``scenarios.csv`` of a robust result (``tables["scenarios.csv"]``); None when the folder has none."""
        return self.tables.get("scenarios.csv")

    def plot(self, kind: str) -> "Figure":
        """One of the report's figures as a new matplotlib ``Figure``.

        Parameters
        ----------
        kind : one of ``gearing_opt.report.figures.SURFACES_FIGURE_KINDS`` (e.g. ``"surfaces_lift"``), or the
               stem of the figure's file in the result folder (``"lift"``, ``"deflections"``, ``"gearings"``,
               ``"limits"``), as the te/le and wing results take them

        Raises
        ------
        ValueError   an unknown ``kind`` (the message lists the valid ones)
        """
        from .report.figures import SURFACES_FIGURES, make_surfaces_figure
        from .report.surfaces_report import surfaces_landmarks

        stems = {name.rsplit(".", 1)[0]: k for name, (k, _) in SURFACES_FIGURES.items()}
        return make_surfaces_figure(stems.get(kind, kind), self.problem, self.schedule, surfaces_landmarks(self.result),
                                    self.tables.get("baselines.csv"))


@dataclass(frozen=True, eq=False)
class WingSolution(_FolderSolution):
    """A solved wing (``[wing]``) schedule (what :func:`gearing_opt.solve` returns for one).

    Attributes
    ----------
    problem : WingProblem
    schedule : DataFrame     ``schedule.csv``'s columns and values (full precision), one row per dynamic pressure
    baselines : DataFrame    ``baselines.csv``'s (long format)
    tables : mapping         every CSV of the result folder (``gains.csv`` too), file name -> DataFrame
    summary : dict           what ``summary.json`` holds (non-finite floats as floats)
    result : WingResult      the optimiser's result (the system, the baselines' arrays)
    """

    problem: "WingProblem"
    result: "WingResult"

    @classmethod
    def from_solved(cls, solved: "WingResult") -> "WingSolution":
        """The user's result of the optimiser's."""
        return cls(problem=solved.problem, result=solved, **cls._parts(solved))

    def _solved(self) -> "WingResult":
        return self.result

    def plot(self, kind: str) -> "Figure":
        """One of the report's figures as a new matplotlib ``Figure``.

        Parameters
        ----------
        kind : one of ``gearing_opt.report.wing_figures.WING_FIGURE_KINDS`` (e.g. ``"roll"``)

        Raises
        ------
        ValueError   an unknown ``kind`` (the message lists the valid ones)
        """
        from .report.wing_figures import make_wing_figure

        return make_wing_figure(kind, self.result)


def load(path: str | Path) -> "Problem | SurfacesProblem | WingProblem":
    """A problem of any kind from its file, by its tables: ``[[surface]]`` tables -> ``SurfacesProblem``,
    ``[wing]`` -> ``WingProblem``, otherwise the te/le section -> ``Problem`` (as :func:`load_problem`).

    Raises
    ------
    ProblemError   a bad file (one line naming the file, table, key and value)
    """
    from .dispatch import load_any

    return load_any(path)


def _check_choice(name: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(repr(a) for a in allowed)}, got {value!r}")


@overload
def solve(problem: "Problem", solver: Solver | None = None, *, backend: Backend | None = None,
          multistart: int | None = None, seed: int | None = None,
          warm_start: WarmStart | None = None) -> Result: ...


@overload
def solve(problem: "SurfacesProblem", solver: Literal["convex"] | None = None, *, backend: Backend | None = None,
          multistart: None = None, seed: None = None, warm_start: None = None) -> SurfacesSolution: ...


@overload
def solve(problem: "WingProblem", solver: Literal["convex"] | None = None, *, backend: None = None,
          multistart: None = None, seed: None = None, warm_start: None = None) -> WingSolution: ...


def solve(problem: "Problem | SurfacesProblem | WingProblem", solver: Solver | None = None, *,
          backend: Backend | None = None, multistart: int | None = None, seed: int | None = None,
          warm_start: WarmStart | None = None) -> Result | SurfacesSolution | WingSolution:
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
    Result            te/le section: ``.schedule``, ``.baselines`` (DataFrames), ``.summary`` (dict),
                      ``.write(out_dir)``, ``.plot(kind)``, ``.shadow_prices``
    SurfacesSolution  n-surface problem; WingSolution: wing. ``.schedule``, ``.baselines``, ``.tables``
                      (DataFrames), ``.summary`` (dict), ``.write(out_dir)``, ``.plot(kind)``

    Raises
    ------
    ValueError   an unknown solver or option value, or an option of the other solver (the message
                 says which solver the option belongs to), or an option the problem's kind does not take
                 (the message names the option and the kind); an unknown keyword is Python's ``TypeError``
    TypeError    ``problem`` is none of the three kinds
    """
    from .spec import Problem

    given = {"solver": solver, "backend": backend, "multistart": multistart, "seed": seed, "warm_start": warm_start}
    if isinstance(problem, Problem):
        return _solve_section(problem, solver, backend=backend, multistart=multistart, seed=seed,
                              warm_start=warm_start)
    from .surfaces_problem import SurfacesProblem
    from .wing.problem import WingProblem

    if isinstance(problem, WingProblem):
        _check_kind_options("wing", given)
        from .optimise.wing_schedule import solve_wing

        return WingSolution.from_solved(solve_wing(problem))
    if isinstance(problem, SurfacesProblem):
        _check_kind_options("surfaces", given)
        from .optimise.surfaces_schedule import solve_surfaces

        return SurfacesSolution.from_solved(solve_surfaces(problem, backend=backend or "clarabel"))
    raise TypeError(f"solve takes a Problem, SurfacesProblem or WingProblem (go.load), got {type(problem).__name__}")


def _check_kind_options(kind: str, given: Mapping[str, Any]) -> None:
    """A one-line ValueError for an option ``kind`` does not take, or a value it does not allow."""
    allowed = KIND_OPTIONS[kind]
    for name, value in given.items():
        if value is None:
            continue
        if name not in allowed:
            raise ValueError(f"solve option {name}={value!r} does not apply to a {kind} problem (its options: "
                             f"{', '.join(allowed)})")
    if given.get("solver") not in (None, "convex"):
        raise ValueError(f"solve option solver={given['solver']!r} does not apply to a {kind} problem (its "
                         "schedule is an LP: solver='convex' or none)")
    if given.get("backend") is not None:
        _check_choice("backend", given["backend"], BACKENDS)


def _solve_section(problem: "Problem", solver: Solver | None, *, backend: Backend | None,
                   multistart: int | None, seed: int | None, warm_start: WarmStart | None) -> Result:
    from .optimise.solve import solve as solve_schedule

    chosen = solver if solver is not None else problem.schedule.solver
    _check_choice("solver", chosen, SOLVERS)
    given = {"backend": backend, "multistart": multistart, "seed": seed, "warm_start": warm_start}
    options = {k: v for k, v in given.items() if v is not None}
    for k in options:
        if SOLVER_OPTIONS[k] != chosen:
            raise ValueError(f"solve option {k}={options[k]!r} belongs to solver {SOLVER_OPTIONS[k]!r}; this "
                             f"solve uses solver {chosen!r} (set solver={SOLVER_OPTIONS[k]!r} or drop {k})")
    if backend is not None:
        _check_choice("backend", backend, BACKENDS)
    if warm_start is not None:
        _check_choice("warm_start", warm_start, WARM_STARTS)
    for k in ("multistart", "seed"):
        v = options.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
            raise ValueError(f"{k} must be an integer >= 0, got {v!r}")
    return Result.from_solved(solve_schedule(problem, chosen, **options))

"""The shell's view of a problem file: a typical section with the te/le keys, a section with any number of
``[[surface]]`` tables, or a flexible wing (``[wing]``).

``load_any`` hands a file to the loader of its kind (:func:`gearing_opt.files.kind.problem_kind`); ``solve_any``
and ``render_any`` do the same for the solvers and the writers, so the command line and the batch treat every
kind alike. Each kind's modules are imported only when a file of that kind is met (``check`` of a te/le file
stays light).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

from ..files.kind import ProblemKind, problem_kind

if TYPE_CHECKING:
    import pandas as pd

    from ..optimise.result import Result
    from ..optimise.surfaces.schedule import SurfacesResult
    from ..optimise.wing.schedule import WingResult
    from ..files.spec import Problem
    from ..files.surfaces import SurfacesProblem
    from ..files.wing import WingProblem

__all__ = ["AnyProblem", "AnyResult", "KIND_OF_CLASS", "kind_of", "load_any", "solve_any", "render_any", "describe",
           "warnings_any", "tables_any", "summary_any", "write_any"]

AnyProblem = Union["Problem", "SurfacesProblem", "WingProblem"]
AnyResult = Union["Result", "SurfacesResult", "WingResult"]


#: the class of each kind's problem and result -> its kind (told by name: no kind's modules are imported to tell)
KIND_OF_CLASS: dict[str, ProblemKind] = {"Problem": "section", "SurfacesProblem": "surfaces", "WingProblem": "wing",
                                         "Result": "section", "SurfacesResult": "surfaces", "WingResult": "wing"}


def kind_of(obj: object) -> ProblemKind | None:
    """The kind of a loaded problem or of a solved result (None for anything else)."""
    return KIND_OF_CLASS.get(type(obj).__name__)


def load_any(path: str | Path) -> AnyProblem:
    """A problem of any kind from its file; :class:`~gearing_opt.files.schema.ProblemError` on a bad file."""
    kind = problem_kind(path)
    if kind == "wing":
        from ..files.wing import load_wing_problem

        return load_wing_problem(path)
    if kind == "surfaces":
        from ..files.surfaces import load_surfaces_problem

        return load_surfaces_problem(path)
    from ..files.section import load_problem

    return load_problem(path)


def describe(problem: Any) -> str:
    """One line on what a loaded problem asks for (``gearing-opt check`` prints it)."""
    kind = kind_of(problem)
    if kind == "section":
        sch = problem.schedule
        return (f"{problem.name}: {sch.objective}, {sch.points} points, {sch.variable} {sch.low:g}..{sch.high:g}, "
                f"solver {sch.solver}")
    if kind == "wing":
        return (f"{problem.name}: wing, {problem.objective}, {problem.q.size} points, dynamic_pressure_Pa "
                f"{problem.q[0]:g}..{problem.q[-1]:g}, surfaces {', '.join(problem.model.names)}")
    return f"{problem.name}: {problem.objective}, {len(problem.q)} points, surfaces {', '.join(problem.names)}"


def warnings_any(problem: Any) -> list[str]:
    """The warnings ``gearing-opt check`` prints for a loaded problem of any kind (printed, never a failure)."""
    kind = kind_of(problem)
    if kind == "section":
        from ..files.section import problem_warnings

        return list(problem_warnings(problem))
    if kind == "wing":
        from ..optimise.wing.check import wing_warnings

        return list(wing_warnings(problem))
    from ..optimise.surfaces.check import surfaces_warnings

    return list(surfaces_warnings(problem))


def solve_any(problem: Any) -> AnyResult:
    """The schedule of any kind of problem (a te/le section by its ``[schedule] solver``)."""
    kind = kind_of(problem)
    if kind == "section":
        from ..optimise.solve import solve

        return solve(problem)
    if kind == "wing":
        from ..optimise.wing.schedule import solve_wing

        return solve_wing(problem)
    from ..optimise.surfaces.schedule import solve_surfaces

    return solve_surfaces(problem)


def render_any(result: Any, figures: bool = True, timings: dict[str, float] | None = None) -> dict[str, bytes]:
    """The files of a result folder, relative path -> bytes (placed by :func:`gearing_opt.shell.output.place_files`)."""
    kind = kind_of(result)
    if kind == "section":
        from .output import render_result

        return render_result(result, figures=figures, timings=timings)
    if kind == "wing":
        from ..report.wing import render_wing_result

        return render_wing_result(result, figures)
    from .output import render_surfaces_result

    return render_surfaces_result(result, figures=figures)


def tables_any(result: Any) -> dict[str, "pd.DataFrame"]:
    """The CSV tables of any result folder, file name -> frame, as :func:`render_any` writes them (the same
    functions build both; a te/le result's :class:`~gearing_opt.table.Table` s as DataFrames)."""
    kind = kind_of(result)
    if kind == "section":
        from .output import result_tables

        return {name: t.frame() for name, t in result_tables(result).items()}
    if kind == "wing":
        from ..report.wing import wing_tables

        return wing_tables(result)
    from .output import surfaces_tables

    return surfaces_tables(result)


def summary_any(result: Any) -> dict[str, Any]:
    """What ``summary.json`` of any result holds (non-finite floats as floats)."""
    kind = kind_of(result)
    if kind == "section":
        from .output import result_summary

        return result_summary(result)
    if kind == "wing":
        from ..report.wing import wing_summary

        return wing_summary(result)
    from .output import surfaces_summary_dict

    return surfaces_summary_dict(result)


def write_any(result: AnyResult, out_dir: str | Path, figures: bool = True) -> Path:
    """Write ``out_dir/<name>/`` of any result whole or not at all, as ``gearing-opt solve`` does (the files of
    :func:`render_any`, placed by :func:`gearing_opt.shell.output.place_files`), with ``.inputs-hash`` when the
    problem's file is still there.

    Returns
    -------
    Path   ``out_dir/<name>``
    """
    from .output import place_result

    return place_result(render_any(result, figures=figures), result.problem, out_dir, figures)

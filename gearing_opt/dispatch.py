"""The shell's view of a problem file: a typical section with the te/le keys, a section with any number of
``[[surface]]`` tables, or a flexible wing (``[wing]``).

``load_any`` hands a file to the loader of its kind (:func:`gearing_opt.file_kind.problem_kind`); ``solve_any``
and ``render_any`` do the same for the solvers and the writers, so the command line and the batch treat every
kind alike. Each kind's modules are imported only when a file of that kind is met (``check`` of a te/le file
stays light).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

from .file_kind import problem_kind

if TYPE_CHECKING:
    import pandas as pd

    from .optimise.result import Result
    from .optimise.surfaces_schedule import SurfacesResult
    from .optimise.wing_schedule import WingResult
    from .spec import Problem
    from .surfaces_problem import SurfacesProblem
    from .wing.problem import WingProblem

__all__ = ["AnyProblem", "AnyResult", "load_any", "solve_any", "render_any", "describe", "tables_any", "summary_any",
           "write_any"]

AnyProblem = Union["Problem", "SurfacesProblem", "WingProblem"]
AnyResult = Union["Result", "SurfacesResult", "WingResult"]


def load_any(path: str | Path) -> AnyProblem:
    """A problem of any kind from its file; :class:`~gearing_opt.schema.ProblemError` on a bad file."""
    kind = problem_kind(path)
    if kind == "wing":
        from .wing.problem import load_wing_problem

        return load_wing_problem(path)
    if kind == "surfaces":
        from .surfaces_problem import load_surfaces_problem

        return load_surfaces_problem(path)
    from .problem import load_problem

    return load_problem(path)


def describe(problem: AnyProblem) -> str:
    """One line on what a loaded problem asks for (``gearing-opt check`` prints it)."""
    from .spec import Problem

    if isinstance(problem, Problem):
        sch = problem.schedule
        return (f"{problem.name}: {sch.objective}, {sch.points} points, {sch.variable} {sch.low:g}..{sch.high:g}, "
                f"solver {sch.solver}")
    from .wing.problem import WingProblem

    if isinstance(problem, WingProblem):
        return (f"{problem.name}: wing, {problem.objective}, {problem.q.size} points, dynamic_pressure_Pa "
                f"{problem.q[0]:g}..{problem.q[-1]:g}, surfaces {', '.join(problem.model.names)}")
    return f"{problem.name}: {problem.objective}, {len(problem.q)} points, surfaces {', '.join(problem.names)}"


def solve_any(problem: AnyProblem) -> AnyResult:
    """The schedule of any kind of problem (a te/le section by its ``[schedule] solver``)."""
    from .spec import Problem

    if isinstance(problem, Problem):
        from .optimise.solve import solve

        return solve(problem)
    from .wing.problem import WingProblem

    if isinstance(problem, WingProblem):
        from .optimise.wing_schedule import solve_wing

        return solve_wing(problem)
    from .optimise.surfaces_schedule import solve_surfaces

    return solve_surfaces(problem)


def render_any(result: AnyResult, figures: bool = True, timings: dict[str, float] | None = None) -> dict[str, bytes]:
    """The files of a result folder, relative path -> bytes (placed by :func:`gearing_opt.output.place_files`)."""
    from .optimise.result import Result

    if isinstance(result, Result):
        from .output import render_result

        return render_result(result, figures=figures, timings=timings)
    from .optimise.wing_schedule import WingResult

    if isinstance(result, WingResult):
        from .report.wing_report import render_wing_result

        return render_wing_result(result, figures)
    from .output import render_surfaces_result

    return render_surfaces_result(result, figures=figures)


def tables_any(result: AnyResult) -> dict[str, "pd.DataFrame"]:
    """The CSV tables of any result folder, file name -> frame, as :func:`render_any` writes them (the same
    functions build both)."""
    from .optimise.result import Result

    if isinstance(result, Result):
        from .output import result_tables

        return result_tables(result)
    from .optimise.wing_schedule import WingResult

    if isinstance(result, WingResult):
        from .report.wing_report import wing_tables

        return wing_tables(result)
    from .output import surfaces_tables

    return surfaces_tables(result)


def summary_any(result: AnyResult) -> dict[str, Any]:
    """What ``summary.json`` of any result holds (non-finite floats as floats)."""
    from .optimise.result import Result

    if isinstance(result, Result):
        from .output import result_summary

        return result_summary(result)
    from .optimise.wing_schedule import WingResult

    if isinstance(result, WingResult):
        from .report.wing_report import wing_summary

        return wing_summary(result)
    from .output import surfaces_summary_dict

    return surfaces_summary_dict(result)


def write_any(result: AnyResult, out_dir: str | Path, figures: bool = True) -> Path:
    """Write ``out_dir/<name>/`` of any result whole or not at all, as ``gearing-opt solve`` does (the files of
    :func:`render_any`, placed by :func:`gearing_opt.output.place_files`), with ``.inputs-hash`` when the
    problem's file is still there.

    Returns
    -------
    Path   ``out_dir/<name>``
    """
    from .inputs import inputs_hash
    from .output import HASH_FILE, hash_record, place_files

    problem = result.problem
    files = render_any(result, figures=figures)
    source = getattr(problem, "path", None) or getattr(problem, "file", None)
    if source is not None and Path(source).is_file():
        files[HASH_FILE] = hash_record(inputs_hash(source), figures)
    return place_files(files, out_dir, problem.name)

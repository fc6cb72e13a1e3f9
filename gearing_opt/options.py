"""Every option list of the package, defined once, and the one vocabulary of per-point statuses.

Each tuple holds the values one option allows, named by what it belongs to: ``SECTION_`` (a te/le section
file, :mod:`gearing_opt.files.section`), ``SURFACES_`` (a ``[[surface]]`` file), ``WING_`` (a ``[wing]`` file),
``SYSTEM_LP_`` (the optimiser over named variables, :mod:`gearing_opt.optimise.pointwise`); an option
without a prefix means the same everywhere it applies. Where one option allows different values in
different kinds of file, each kind has its tuple and the comment says why. A ``Literal`` next to a tuple is
its type for mypy; ``tests/test_options_registry.py`` checks that the two hold the same values. The table
of ``docs/contract.md`` ("Options") lists them. Standard library only: importing this module imports
nothing else.
"""

from __future__ import annotations

import enum
from typing import Literal

__all__ = [
    "SECTION_OBJECTIVES", "SECTION_HELD_OBJECTIVES", "SYSTEM_LP_OBJECTIVE_OF", "SURFACES_OBJECTIVES", "SURFACES_FREE_OBJECTIVES",
    "WING_OBJECTIVES", "SYSTEM_LP_OBJECTIVES", "SOLVERS", "BACKENDS", "WARM_STARTS",
    "SECTION_AERO_SOURCES", "SURFACES_AERO_SOURCES", "WING_AERO_SOURCES", "PAPER_SOURCES", "AERO_METHODS",
    "SECTION_SCENARIO_SOURCES", "SECTION_HINGE_SOURCES", "AERO_HINGE_SOURCES", "SURFACES_HINGE_SOURCES",
    "WING_HINGE_SOURCES", "LIFT_MODELS", "DEFLECTION_MODELS", "TRAILING_EDGES", "SURFACE_EDGES",
    "WING_AERODYNAMICS", "WING_LIFT_SLOPES", "NAMED_GEARINGS", "INIT_KINDS", "DYNAMICS_AERO_MODELS", "Status", "EXCLUDED_STATUSES", "SOLVED_STATUSES",
    "SectionObjective", "SystemObjective", "Solver", "Backend", "WarmStart", "PaperSource", "AeroMethod",
    "SectionHingeSource", "AeroHingeSource", "LiftModelKind", "DeflectionModel", "TrailingEdge", "SurfaceEdge",
    "DynamicsAeroModel", "TIE_BREAKS", "TieBreak",
]

# ---- objectives ---------------------------------------------------------------------------------
#: ``[schedule] objective`` of a te/le file
SECTION_OBJECTIVES: tuple[str, ...] = ("max-lift", "max-control-power", "min-effort", "robust-max-lift")
SectionObjective = Literal["max-lift", "max-control-power", "min-effort", "robust-max-lift"]
#: the te/le objectives that hold the trailing edge at ``te_deflection_deg``
SECTION_HELD_OBJECTIVES: tuple[str, ...] = ("max-control-power", "min-effort")
#: ``[schedule] objective`` of a ``[[surface]]`` file: the te/le file's four, the reference surface in the TE's role
SURFACES_OBJECTIVES = SECTION_OBJECTIVES
#: the ``[[surface]]`` objectives with every surface free (the others hold the reference)
SURFACES_FREE_OBJECTIVES: tuple[str, ...] = ("max-lift", "robust-max-lift")
#: ``[schedule] objective`` of a wing file: roll is a wing's output (a section has none); min-load needs a span
WING_OBJECTIVES: tuple[str, ...] = ("max-roll", "max-lift", "min-effort", "min-load")
#: ``solve_system_lp(objective=...)``: the file objectives in terms of named outputs
SYSTEM_LP_OBJECTIVES: tuple[str, ...] = ("max-output", "max-output-held", "min-effort", "max-min-output")
SystemObjective = Literal["max-output", "max-output-held", "min-effort", "max-min-output"]
#: the objective of a te/le or ``[[surface]]`` file -> the objective of ``solve_system_lp`` that solves it
SYSTEM_LP_OBJECTIVE_OF: dict[str, SystemObjective] = {
    "max-lift": "max-output", "max-control-power": "max-output-held", "min-effort": "min-effort",
    "robust-max-lift": "max-min-output"}

#: ``[schedule] tie_break`` of every kind: among equal optima the smallest deflections per point (default) or the
#: smoothest schedule (least total variation of the surfaces' deflections, every point's objective kept)
TIE_BREAKS: tuple[str, ...] = ("smallest", "smoothest")
TieBreak = Literal["smallest", "smoothest"]

# ---- solvers ------------------------------------------------------------------------------------
#: ``[schedule] solver`` of a te/le file and ``go.solve(solver=...)`` (the other kinds: "convex" only)
SOLVERS: tuple[str, ...] = ("convex", "nonlinear")
Solver = Literal["convex", "nonlinear"]
#: ``go.solve(backend=...)``: the convex solver's LP interface
BACKENDS: tuple[str, ...] = ("clarabel", "cvxpy")
Backend = Literal["clarabel", "cvxpy"]
#: ``go.solve(warm_start=...)``: the nonlinear solver's start
WARM_STARTS: tuple[str, ...] = ("convex", "zero")
WarmStart = Literal["convex", "zero"]

# ---- aerodynamic derivatives --------------------------------------------------------------------
#: ``[aero] source`` of a te/le file: the paper's sets and the section methods (panel, neuralfoil) need the
#: te/le NACA section
SECTION_AERO_SOURCES: tuple[str, ...] = ("paper-numerical", "paper-experimental", "thin-airfoil", "panel",
                                         "neuralfoil", "table")
#: ``[aero] source`` of a ``[[surface]]`` file: thin-airfoil theory is the one method for any set of surfaces
SURFACES_AERO_SOURCES: tuple[str, ...] = ("thin-airfoil", "table")
#: ``[aero] source`` of a wing file (the strips' sections: as a ``[[surface]]`` file)
WING_AERO_SOURCES = SURFACES_AERO_SOURCES
#: the paper's derivative columns (Table 2)
PAPER_SOURCES: tuple[str, ...] = ("paper-numerical", "paper-experimental")
PaperSource = Literal["paper-numerical", "paper-experimental"]
#: ``aero.provider.derivatives(method=...)``: the computed sets
AERO_METHODS: tuple[str, ...] = ("thin-airfoil", "panel", "neuralfoil")
AeroMethod = Literal["thin-airfoil", "panel", "neuralfoil"]
#: a te/le file's named robust scenarios (``[schedule] scenarios``, a scenario table's ``source``)
SECTION_SCENARIO_SOURCES: tuple[str, ...] = ("paper-numerical", "paper-experimental", "thin-airfoil", "panel")

# ---- hinge-moment coefficients ------------------------------------------------------------------
#: ``[aero] hinge_source`` of a te/le file (and of its scenario tables): no "none", the servos' compliance and
#: torque limits need the hinge moments; the panel method computes them on the file's NACA section
SECTION_HINGE_SOURCES: tuple[str, ...] = ("thin-airfoil", "panel")
SectionHingeSource = Literal["thin-airfoil", "panel"]
#: ``aero.provider.derivatives(hinge_source=...)``: the te/le choices and "none" (derivatives without hinge
#: moments, for a caller that needs none)
AERO_HINGE_SOURCES: tuple[str, ...] = ("thin-airfoil", "panel", "none")
AeroHingeSource = Literal["thin-airfoil", "panel", "none"]
#: ``[aero] hinge_source`` of a ``[[surface]]`` file: no panel method for any set of surfaces; "none": hinge
#: slopes only from the ``ch_*`` overrides
SURFACES_HINGE_SOURCES: tuple[str, ...] = ("thin-airfoil", "none")
#: ``[aero] hinge_source`` of a wing file (as a ``[[surface]]`` file)
WING_HINGE_SOURCES = SURFACES_HINGE_SOURCES

# ---- models -------------------------------------------------------------------------------------
#: ``[aero] lift_model`` of a te/le file
LIFT_MODELS: tuple[str, ...] = ("linear", "saturating", "table")
LiftModelKind = Literal["linear", "saturating", "table"]
#: ``[aero] deflection_model``: how the panel and neuralfoil methods deflect a surface
DEFLECTION_MODELS: tuple[str, ...] = ("rotate", "shear")
DeflectionModel = Literal["rotate", "shear"]
#: ``[aero] trailing_edge`` of the NACA section
TRAILING_EDGES: tuple[str, ...] = ("closed", "open")
TrailingEdge = Literal["closed", "open"]
#: a surface's ``edge``
SURFACE_EDGES: tuple[str, ...] = ("trailing", "leading")
SurfaceEdge = Literal["trailing", "leading"]
#: ``[wing] aerodynamics``
WING_AERODYNAMICS: tuple[str, ...] = ("strip", "vlm")
#: strip theory's lift slope on a wing: the sections' (``"2d"``) or Helmbold's finite-aspect-ratio correction
WING_LIFT_SLOPES: tuple[str, ...] = ("2d", "helmbold")
#: ``[compare] gearing`` names of a te/le file
NAMED_GEARINGS: tuple[str, ...] = ("reversal-free", "rigid")
#: ``gearing-opt init KIND``: the kinds of problem file
INIT_KINDS: tuple[str, ...] = ("section", "surfaces", "wing")
#: ``dynamics.simulate(aero=...)``
DYNAMICS_AERO_MODELS: tuple[str, ...] = ("quasi-steady", "wagner")
DynamicsAeroModel = Literal["quasi-steady", "wagner"]


class Status(enum.StrEnum):
    """Per-point status of a schedule, every kind of problem (the solver's own words stay in ``solver_status``).

    A ``StrEnum``: ``str()``, ``format()``, JSON and CSV give the plain value, and a member equals its string.
    """

    OPTIMAL = "optimal"
    EXCLUDED_DIVERGENCE = "excluded-divergence"
    EXCLUDED_FLUTTER = "excluded-flutter"
    TARGET_UNREACHABLE = "target-unreachable"
    INFEASIBLE = "infeasible"
    SOLVER_FAILED = "solver-failed"
    UNBOUNDED = "unbounded"


#: the statuses of points the optimisers do not solve (past a margin)
EXCLUDED_STATUSES: tuple[Status, ...] = (Status.EXCLUDED_DIVERGENCE, Status.EXCLUDED_FLUTTER)
#: the statuses of points with commands (min-effort short of its target still has the largest lift's commands)
SOLVED_STATUSES: tuple[Status, ...] = (Status.OPTIMAL, Status.TARGET_UNREACHABLE)

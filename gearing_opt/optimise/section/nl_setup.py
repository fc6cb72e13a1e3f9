"""What the nonlinear optimiser's per-point and joint (rate-limited) solves share: the setup of a problem,
one point's outcome, and the stage-2 floor (one module both :mod:`~gearing_opt.optimise.section.nonlinear` and
:mod:`~gearing_opt.optimise.section.nl_joint` import, so neither imports the other's internals)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...model.equilibrium import SectionModel
from ...model.lift_factory import lift_model_for
from ...options import SECTION_HELD_OBJECTIVES as HELD
from ..formulate import FLOOR_REL
from .nl_check import PointCheck

if TYPE_CHECKING:
    from ...files.spec import Problem

__all__ = ["PointOutcome", "Setup", "make_setup", "stage_floor", "HELD"]



@dataclass
class PointOutcome:
    """One solved point: commands [rad], each scenario's check, contract status and IPOPT's."""

    w: np.ndarray | None
    status: str
    ipopt_status: str
    notes: list[str] = field(default_factory=list)
    checks: list[PointCheck] = field(default_factory=list)
    iterations: int = 0
    best_t: float = math.nan  # stage 1's largest C_L (worst scenario's) without the rate limit


@dataclass(frozen=True)
class Setup:
    problem: "Problem"
    names: tuple[str, ...]
    models: tuple[SectionModel, ...]
    linear: tuple[SectionModel, ...]
    b_held: float | None
    target_cl: float | None


def make_setup(problem: "Problem") -> Setup:
    obj = problem.schedule.objective
    scen = problem.scenario_derivatives if obj == "robust-max-lift" else (("nominal", problem.derivatives),)
    models = tuple(SectionModel.from_problem(problem, d, lift_model_for(problem, d)) for _, d in scen)
    linear = tuple(SectionModel.from_problem(problem, d) for _, d in scen)
    b_held = problem.schedule.held_te_deflection() if obj in HELD else None
    # min-effort is a held objective, so b_held is set; the None test only narrows the Optional
    target = ((problem.schedule.target * problem.derivatives.cl_beta * b_held)
              if obj == "min-effort" and b_held is not None else None)
    return Setup(problem, tuple(n for n, _ in scen), models, linear, b_held, target)


def stage_floor(best: float) -> float:
    """The stage-2 floor on an objective (C_L) that reached ``best``: best - FLOOR_REL max(|best|, 1e-6)."""
    return best - FLOOR_REL * max(abs(best), 1e-6)

"""The wing schedule's limits on a finer discretisation of the same wing (issue 20 item 5).

The schedule is certified on the model's own mesh (its dense check, :func:`~.continuity.system_dense_check`);
:func:`refined_mesh_check` evaluates the same commands, on the same check grid (the grid points, the interior
samples of every interval between solved neighbours and the samples across q (1 +/- q_margin)), on the wing
rebuilt with twice the stations (:func:`refined_model`): what the mesh leaves out of the certificate.

- The refined wing: ``stations`` doubled; a stiffness given per element (``stiffness_csv``) is held on each
  coarse element's two halves (the piecewise-constant wing the model describes); the lattice keeps its chordwise
  panels (doubling them too costs five times the refined lattice's build, measured at 80 x 16 against 80 x 8).
- Limits named per strip (``incidence_<k>``, ``<name>_incidence_<k>``) do not map one to one onto the finer mesh:
  each refined strip takes the limit of the coarse strip containing its middle (that strip's bound); a refined
  strip of a leading-edge surface whose containing coarse strip has no ``<name>_incidence_<k>`` (its middle lies
  outside the surface's span on the coarse mesh) takes none. Every other limit keeps its name and bound.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ...options import SOLVED_STATUSES
from ...system.limits import OutputLimit
from ...system.linear import LinearAeroelasticSystem
from ...wing.builder import wing_system
from ...wing.geometry import WingModel, le_incidence_strips
from ..continuity import system_dense_check
from ..pointwise import SystemLPResult

__all__ = ["REFINEMENT", "RefinedCheck", "refined_model", "refined_limits", "refined_mesh_check"]

#: the refined wing's stations per coarse station
REFINEMENT = 2


@dataclass(frozen=True)
class RefinedCheck:
    """The schedule's largest limit violation on the refined wing (module docstring).

    Attributes
    ----------
    max_violation : float     max over limits and check points of (|y| / bound - 1), clipped at 0 [-]
    q : float or None         where it occurs [Pa] (None when no limit is exceeded)
    limit : str               the refined mesh's output there ("" when none)
    points : int              check points evaluated
    stations : int            the refined wing's stations
    chordwise_panels : int or None   its lattice's chordwise panels (None: strip theory)
    """

    max_violation: float
    q: float | None
    limit: str
    points: int
    stations: int
    chordwise_panels: int | None

    def as_dict(self) -> dict[str, object]:
        return {"dynamic_pressure_Pa": self.q, "limit": self.limit, "points": self.points}


def refined_model(model: WingModel, factor: int = REFINEMENT) -> WingModel:
    """``model`` with ``factor`` times the stations (module docstring)."""
    def per_element(v: float | tuple[float, ...]) -> float | tuple[float, ...]:
        return v if isinstance(v, (int, float)) else tuple(x for x in v for _ in range(factor))

    return dataclasses.replace(model, stations=factor * model.stations, ei=per_element(model.ei),
                               gj=per_element(model.gj))


def _coarse_strip(k: int, fine: int, coarse: int) -> int:
    """The coarse strip (from 0) containing the middle of fine strip ``k`` (from 0)."""
    return min(int((k + 0.5) * coarse // fine), coarse - 1)


def refined_limits(coarse: WingModel, fine: WingModel, limits: tuple[OutputLimit, ...]) -> tuple[OutputLimit, ...]:
    """The limits of the refined wing ``fine`` (module docstring): per-strip limits by the coarse strip containing
    each refined strip's middle, every other limit as it is."""
    bound = {lim.output: lim.bound for lim in limits}
    per_strip = {f"incidence_{k + 1}" for k in range(coarse.stations)} | {n for _, _, n in le_incidence_strips(coarse)}
    out = [lim for lim in limits if lim.output not in per_strip]
    for k in range(fine.stations):
        b = bound.get(f"incidence_{_coarse_strip(k, fine.stations, coarse.stations) + 1}")
        if b is not None:
            out.append(OutputLimit(f"incidence_{k + 1}", b))
    for j, k, name in le_incidence_strips(fine):
        b = bound.get(f"{fine.names[j]}_incidence_{_coarse_strip(k, fine.stations, coarse.stations) + 1}")
        if b is not None:
            out.append(OutputLimit(name, b))
    return tuple(out)


def refined_mesh_check(model: WingModel, q: np.ndarray, limits: tuple[OutputLimit, ...], schedule: SystemLPResult,
                       q_margin: float, system: LinearAeroelasticSystem | None = None) -> RefinedCheck:
    """The schedule's commands on the refined wing's own solve (module docstring); ``system``: the refined wing's
    :func:`wing_system` if already built."""
    fine = refined_model(model)
    system = wing_system(fine, symmetric_divergence=False) if system is None else system  # outputs only
    ok = np.array([s in SOLVED_STATUSES for s in schedule.status], dtype=bool) & \
        np.all(np.isfinite(schedule.commands), axis=1)
    u = np.where(ok[:, None], schedule.commands, np.nan)
    pairs = np.flatnonzero(ok[:-1] & ok[1:])
    chk = system_dense_check(system, q, q, u, pairs, refined_limits(model, fine, limits), q_margin)
    return RefinedCheck(max_violation=chk.max_violation, q=chk.q, limit=chk.limit, points=chk.points,
                        stations=fine.stations, chordwise_panels=fine.chordwise_panels
                        if fine.aerodynamics == "vlm" else None)

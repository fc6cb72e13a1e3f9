"""A flexible wing with spanwise control surfaces as a linear aeroelastic system (model level, issue 12).

A cantilever bending-torsion beam along a straight, possibly swept elastic axis (``beam.py``), strip-
theory section loads (``strip.py``) or a vortex lattice (``vlm.py``), assembled into a :class:`~gearing_opt.system.LinearAeroelasticSystem`
(``builder.py``); analysis at fixed gearing (``analysis.py``); the problem-file loader (``files/wing.py``).
Imports ``aero``, ``model``, ``schema``, ``system`` only, never ``optimise``, ``report`` or ``cli``.
See docs/wing.md.
"""

from typing import TYPE_CHECKING, Any

from .analysis import control_effectiveness, divergence_pressure, reversal_free_gearing, reversal_pressure
from .beam import Beam, assemble_beam, modal_beam
from .builder import rigid_wing_system, wing_system
from .geometry import WingGeometry, WingModel, WingSurface
from .vlm import lattice

if TYPE_CHECKING:
    from ..files.wing import WingProblem, is_wing_file, load_wing_problem, wing_problem_from_dict

#: the wing's problem file (``files/wing.py``), re-exported on first use: it imports ``wing.geometry``, so an eager
#: import here would start it half-way through this package's own start-up (PEP 562)
_FILE_NAMES = frozenset({"WingProblem", "is_wing_file", "load_wing_problem", "wing_problem_from_dict"})


def __getattr__(name: str) -> Any:
    if name in _FILE_NAMES:
        from ..files.wing import WingProblem, is_wing_file, load_wing_problem, wing_problem_from_dict

        return {"WingProblem": WingProblem, "is_wing_file": is_wing_file, "load_wing_problem": load_wing_problem,
                "wing_problem_from_dict": wing_problem_from_dict}[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "Beam", "assemble_beam", "modal_beam",
    "WingGeometry", "WingSurface", "WingModel",
    "wing_system", "rigid_wing_system",
    "divergence_pressure", "control_effectiveness", "reversal_pressure", "reversal_free_gearing",
    "WingProblem", "load_wing_problem", "wing_problem_from_dict", "is_wing_file", "lattice",
]

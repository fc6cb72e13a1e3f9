"""Physical keys a problem file leaves out, and what their absence means (one definition for the three kinds of
file; ``docs/contract.md``, "Keys not given").

No physical property of the hardware is inherited silently from the paper: a servo stiffness not given is a
rigid servo, a torque limit not given is no torque limit, a flutter point not given (nor ``[inertia]``) is no
flutter limit. ``gearing-opt check`` warns of each (:func:`unstated_warnings`), naming the key and its meaning.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["RIGID", "NOT_LIMITED", "NO_FLUTTER", "NO_GIVEN_FLUTTER", "NO_WING_FLUTTER", "absent_stiffness", "unstated_warnings", "surface_label"]

RIGID = "taken as rigid (hinge moments do not deflect the surface)"
NOT_LIMITED = "hinge moments are not limited"
NO_FLUTTER = ("the schedule is not limited by flutter, which a static model cannot see (give the flutter point, "
              "or [inertia] to compute it; docs/dynamics.md)")


NO_GIVEN_FLUTTER = ("the schedule is not limited by flutter, which a static model cannot see (give the flutter "
                    "point from a flutter analysis; docs/dynamics.md)")
NO_WING_FLUTTER = ("the schedule is bounded by divergence only, not by flutter, which a static model cannot see "
                   "(give the three to compute the wing's bending-torsion flutter; docs/dynamics.md)")


def absent_stiffness(tables: Iterable[Any], key: str = "stiffness_Nm_per_rad") -> tuple[str, ...]:
    """The names of the ``[[surface]]`` tables (parsed TOML) that do not give ``key``."""
    return tuple(str(t.get("name")) for t in tables if isinstance(t, Mapping) and key not in t)


def surface_label(key: str, names: Sequence[str]) -> str:
    """``'torque_limit_Nm on [[surface]] "te", "tab"'``."""
    return f"{key} on [[surface]] " + ", ".join(f'"{n}"' for n in names)


def unstated_warnings(file: str, absent: Sequence[tuple[str, str]]) -> list[str]:
    """One ``check`` warning line per ``(key label, meaning)``: ``<file>: warning: no <label>: <meaning>``."""
    return [f"{file}: warning: no {label}: {meaning}" for label, meaning in absent]

"""The work a problem file may ask for: the maxima of its size keys and one estimate of its time and memory.

Every loader (te/le section, ``[[surface]]`` section, wing) refuses a key above its maximum (:data:`MAXIMA`) and
then a problem whose :func:`estimate` exceeds :data:`MAX_SECONDS` or :data:`MAX_BYTES`, before anything large is
built, so ``check`` accepts exactly what ``solve`` can run (docs/contract.md, "Limits"). The estimate is
``points x scenarios x surfaces x stations x panels x gearings`` priced by terms measured on the 2-core
development machine (shared, so it errs long; issue 21):

- pointwise LPs, certification and baselines: 1e-4 s and 8 kB per point x scenario x surface (robust-box,
  625 points x 32 scenarios: 5.1 s, 258 MB);
- the joint LP of a continuous schedule (rate rows, limits between points): 1.75e-5 s x (points x surfaces)^1.5
  per scenario (``[[surface]]`` 3 surfaces: 2,000 points 8.9 s, 5,000 points 35.6 s);
- a wing's structural system at every point: 2.6e-7 s x points x stations^3 and 60 bytes x points x stations^2
  (40 points x 200 stations: 88 s; 2,000 points x 40 stations: 41 s, 317 MB);
- a vortex lattice: 4e-6 s and 100 bytes per panel pair (100 x 32 panels: 42 s, 1.0 GB);
- each ``[compare]`` gearing adds a tenth of the pointwise and structural terms.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

from .schema import ProblemError

__all__ = ["MAXIMA", "MAX_SECONDS", "MAX_BYTES", "MAX_NAME_LENGTH", "MAX_SURFACES", "MAX_SCENARIOS",
           "MAX_GEARINGS", "MAX_STATIONS", "MAX_POINTS", "Work", "estimate", "check_work"]

MAX_POINTS = 100_000
MAX_SURFACES = 32
MAX_SCENARIOS = 32  # with the nominal one; "box" is 32
MAX_GEARINGS = 100
MAX_STATIONS = 500
MAX_NAME_LENGTH = 255
#: every size key's maximum (docs/contract.md lists them in one table)
MAXIMA: Mapping[str, int] = MappingProxyType({
    "points": MAX_POINTS, "surfaces": MAX_SURFACES, "scenarios": MAX_SCENARIOS, "gearings": MAX_GEARINGS,
    "stations": MAX_STATIONS, "chordwise_panels": 64, "name": MAX_NAME_LENGTH, "spanwise_q_Pa": 32})
#: the estimated time and memory one problem may use
MAX_SECONDS = 60.0
MAX_BYTES = 2.0e9
_BASE_BYTES = 1.0e8


@dataclass(frozen=True)
class Work:
    """An estimate of one problem's work: ``seconds`` and ``bytes``, and ``driver``, the size key whose term
    is the largest (the one to reduce)."""

    seconds: float
    bytes: float
    driver: str

    @property
    def fits(self) -> bool:
        return self.seconds <= MAX_SECONDS and self.bytes <= MAX_BYTES


def estimate(points: int, *, scenarios: int = 1, surfaces: int = 2, stations: int = 1, panels: int = 0,
             gearings: int = 0, continuous: bool = False) -> Work:
    """The estimated time [s] and memory [bytes] of a problem (module docstring). ``stations`` = 1 for a
    section; ``panels`` the chordwise panels of a vortex lattice (0: strip theory)."""
    n = points * scenarios
    extra = 1.0 + gearings / 10.0
    terms = {  # key to reduce -> (seconds, bytes)
        "points": (1e-4 * n * surfaces * extra + (1.75e-5 * (points * surfaces) ** 1.5 * scenarios
                                                 if continuous else 0.0), 8e3 * n * surfaces),
        "stations": (2.6e-7 * n * stations ** 3 * extra if stations > 1 else 0.0,
                     60.0 * n * stations ** 2 if stations > 1 else 0.0),
        "chordwise_panels": (4e-6 * (stations * panels) ** 2, 100.0 * (stations * panels) ** 2),
    }
    seconds = sum(t for t, _ in terms.values())
    memory = _BASE_BYTES + sum(b for _, b in terms.values())
    driver = max(terms, key=lambda k: terms[k][0] / MAX_SECONDS + terms[k][1] / MAX_BYTES)
    return Work(seconds, memory, driver)


def check_work(work: Work, *, file: str, values: Mapping[str, int], tables: Mapping[str, str]) -> None:
    """Raise a one-line :class:`ProblemError` naming ``work.driver`` (its value from ``values``, its table from
    ``tables``, default ``schedule``) when the estimate exceeds the bound; ``values`` are the sizes shown."""
    if work.fits:
        return
    sizes = " x ".join(f"{k} {v}" for k, v in values.items())
    key = work.driver if work.driver in values else "points"
    table = tables.get(key, "schedule")
    raise ProblemError(
        f"{file}: [{table}] {key} = {values[key]}: the work asked for ({sizes}) is estimated at "
        f"{work.seconds:.3g} s and {work.bytes / 1e9:.3g} GB, more than the {MAX_SECONDS:g} s and "
        f"{MAX_BYTES / 1e9:g} GB one problem may use (docs/contract.md, Limits); reduce {key}",
        file=file, table=table, key=key)

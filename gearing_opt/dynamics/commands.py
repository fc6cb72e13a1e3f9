"""Servo command histories for :func:`gearing_opt.dynamics.simulate` (callables t -> (beta_cmd, gamma_cmd) [rad]).

The paper approaches its test deflections "in small increments ... to minimize any initial oscillations resulting
from step commands" (paper, Experiment Hardware); :func:`incremental_steps` is that command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["StepCommands", "step_command", "incremental_steps", "MAX_COMMAND", "check_command"]

#: the largest servo command accepted [rad], pi/2 (90 deg), as :func:`gearing_opt.static_response` (no flap
#: deflects further; the small-angle model is meaningless long before)
MAX_COMMAND = 0.5 * math.pi


def check_command(name: str, value: float) -> None:
    """ValueError unless ``value`` [rad] is finite with |value| <= pi/2."""
    v = float(value)
    if not (math.isfinite(v) and abs(v) <= MAX_COMMAND):
        raise ValueError(f"{name} = {v:g} rad ({math.degrees(v):.4g} deg): must be finite with |{name}| <= pi/2 rad "
                         "(90 deg)")


@dataclass(frozen=True)
class StepCommands:
    """Piecewise-constant servo commands.

    Attributes
    ----------
    times : tuple[float, ...]      switching times [s], increasing; before the first the commands are ``initial``
    beta_cmd, gamma_cmd : tuple[float, ...]  TE and LE commands [rad] held from each switching time
    initial : tuple[float, float]  (beta_cmd, gamma_cmd) before the first switch [rad]
    """

    times: tuple[float, ...]
    beta_cmd: tuple[float, ...]
    gamma_cmd: tuple[float, ...]
    initial: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if not (len(self.times) == len(self.beta_cmd) == len(self.gamma_cmd)):
            raise ValueError("times, beta_cmd and gamma_cmd must have the same length")
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError(f"switching times must increase, got {self.times!r}")
        for name, values in (("beta_cmd", self.beta_cmd), ("gamma_cmd", self.gamma_cmd),
                             ("beta_cmd", self.initial[:1]), ("gamma_cmd", self.initial[1:])):
            for v in values:
                check_command(name, v)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Where the commands jump [s] (the integrator restarts there)."""
        return self.times

    def __call__(self, t: float) -> tuple[float, float]:
        i = int(np.searchsorted(np.asarray(self.times), t, side="right")) - 1
        return self.initial if i < 0 else (self.beta_cmd[i], self.gamma_cmd[i])


def step_command(beta_cmd: float, gamma_cmd: float, t_step: float = 0.0) -> StepCommands:
    """A single step to (beta_cmd, gamma_cmd) [rad] at ``t_step`` [s] from zero."""
    return StepCommands(times=(float(t_step),), beta_cmd=(float(beta_cmd),), gamma_cmd=(float(gamma_cmd),))


def incremental_steps(beta_final: float, gamma_final: float, n_steps: int = 5, hold_s: float = 1.0,
                      t_start: float = 0.0) -> StepCommands:
    """The paper's incremental approach: ``n_steps`` equal steps to (beta_final, gamma_final) [rad], each held
    ``hold_s`` [s], starting at ``t_start`` [s]."""
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps!r}")
    if hold_s <= 0:
        raise ValueError(f"hold_s must be > 0, got {hold_s!r}")
    frac = np.arange(1, n_steps + 1) / n_steps
    return StepCommands(times=tuple(float(t_start + i * hold_s) for i in range(n_steps)),
                        beta_cmd=tuple(float(beta_final * f) for f in frac),
                        gamma_cmd=tuple(float(gamma_final * f) for f in frac))

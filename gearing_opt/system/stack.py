"""Several systems driven by the same commands as one system: robust design over scenarios (issue 10).

Each scenario is its own :class:`LinearAeroelasticSystem` (another derivative set, servo stiffness ...) with
the same inputs. Stacked, with ``x = (x_1, ..., x_k)``::

    K = blockdiag(K_i), A = blockdiag(A_i), B0 = [B0_1; ...; B0_k], B1 = [B1_1; ...]
    C0 = blockdiag(C0_i), C1 = blockdiag(C1_i), D0 = [D0_1; ...], D1 = [D1_1; ...]

so that ``(K - q A) x = B(q) u`` is the k scenarios' equations side by side and the outputs are every
scenario's outputs, named ``<scenario>:<output>`` (states likewise ``<scenario>:<state>``). A limit on every
scenario's alpha is ``OutputLimit("<scenario>:alpha", bound)`` for each scenario, and any optimiser over one
system (``solve_system_lp``) is then robust: its commands satisfy every scenario at once. The pencil
``(K, A)`` is block diagonal, so the divergence pressures are the union of the scenarios' and the smallest is
the smallest scenario's.

References
----------
issue 10 ("every objective ... robust"); docs/system.md ("Stacking scenarios").
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np

from .linear import PREFIX_PATTERN, LinearAeroelasticSystem

__all__ = ["stack_systems", "with_aliases", "scenario_output", "SEPARATOR"]

#: between a scenario's name and its state or output names
SEPARATOR = ":"


def scenario_output(scenario: str, output: str) -> str:
    """The stacked name of ``output`` of ``scenario``: ``"<scenario>:<output>"``."""
    return f"{scenario}{SEPARATOR}{output}"


def _check(systems: Mapping[str, LinearAeroelasticSystem]) -> tuple[str, ...]:
    if not systems:
        raise ValueError("stack_systems needs at least one system")
    for name, sys in systems.items():
        if not isinstance(name, str) or re.fullmatch(PREFIX_PATTERN, name) is None:
            raise ValueError(f"scenario name {name!r} must match {PREFIX_PATTERN} (lower-case letters, digits, '_', '-')")
        if not isinstance(sys, LinearAeroelasticSystem):
            raise TypeError(f"scenario {name!r}: not a LinearAeroelasticSystem ({type(sys).__name__})")
    first_name, first = next(iter(systems.items()))
    inputs = first.inputs
    for name, sys in systems.items():
        if sorted(sys.inputs) != sorted(inputs):
            raise ValueError(f"scenario {name!r} has inputs ({', '.join(sys.inputs)}), scenario {first_name!r} has "
                             f"({', '.join(inputs)}): the stacked scenarios share their commands, the names must match")
    return inputs


def _columns(sys: LinearAeroelasticSystem, inputs: tuple[str, ...]) -> list[int]:
    """Column order that puts ``sys``'s inputs in the order ``inputs``."""
    return [sys.find_input(n) for n in inputs]


def _block_diagonal(blocks: list[np.ndarray]) -> np.ndarray:
    """The blocks on the diagonal of one matrix (any block may have zero rows or columns)."""
    out = np.zeros((sum(b.shape[0] for b in blocks), sum(b.shape[1] for b in blocks)))
    r = k = 0
    for b in blocks:
        out[r:r + b.shape[0], k:k + b.shape[1]] = b
        r, k = r + b.shape[0], k + b.shape[1]
    return out


def stack_systems(systems: Mapping[str, LinearAeroelasticSystem]) -> LinearAeroelasticSystem:
    """One system of every scenario in ``systems`` (name -> system), driven by the same commands.

    Parameters
    ----------
    systems : mapping str -> LinearAeroelasticSystem
        Scenario names (:data:`~gearing_opt.system.linear.PREFIX_PATTERN`), in the order of the stacked states
        and outputs; every system has the same input names (in any order: the first system's order is kept).

    Returns
    -------
    LinearAeroelasticSystem
        inputs of the first system; states ``<scenario>:<state>`` and outputs ``<scenario>:<output>`` (with
        their units), scenario by scenario. Its ``response(q, u)`` is every scenario's ``response(q, u)``
        side by side; its divergence pressures are the union of the scenarios'.
    """
    inputs = _check(systems)
    items = list(systems.items())
    cols = [_columns(sys, inputs) for _, sys in items]
    K, A = _block_diagonal([sys.K for _, sys in items]), _block_diagonal([sys.A for _, sys in items])
    n, m = K.shape[0], len(inputs)
    B0 = np.vstack([sys.B0[:, c] for (_, sys), c in zip(items, cols)]).reshape(n, m)
    B1 = np.vstack([sys.B1[:, c] for (_, sys), c in zip(items, cols)]).reshape(n, m)
    D0 = np.vstack([sys.D0[:, c] for (_, sys), c in zip(items, cols)])
    D1 = np.vstack([sys.D1[:, c] for (_, sys), c in zip(items, cols)])
    C0, C1 = _block_diagonal([sys.C0 for _, sys in items]), _block_diagonal([sys.C1 for _, sys in items])
    return LinearAeroelasticSystem(
        K=K, A=A, B0=B0, B1=B1, C0=C0, C1=C1, D0=D0, D1=D1, inputs=inputs,
        states=tuple(scenario_output(name, s) for name, sys in items for s in sys.states),
        outputs=tuple(scenario_output(name, o) for name, sys in items for o in sys.outputs),
        output_units=tuple(u for _, sys in items for u in sys.output_units))


def with_aliases(system: LinearAeroelasticSystem, aliases: Mapping[str, str]) -> LinearAeroelasticSystem:
    """``system`` with extra outputs, ``new`` repeating the row of the existing output ``aliases[new]``.

    The optimiser's convention is that input ``s``'s actual deflection is the output named ``s`` (its
    tie-break and min-effort sum ``|delta_s|``); a stack has only ``<scenario>:s``, so
    ``with_aliases(stack, {s: "nominal:s" for s in stack.inputs})`` makes the first scenario's deflections
    the ones those stages use (as the te/le robust path, which tie-breaks on the first scenario's).
    """
    rows = [system.find_output(old) for old in aliases.values()]
    return LinearAeroelasticSystem(
        K=system.K, A=system.A, B0=system.B0, B1=system.B1, C0=np.vstack([system.C0, system.C0[rows]]),
        C1=np.vstack([system.C1, system.C1[rows]]), D0=np.vstack([system.D0, system.D0[rows]]),
        D1=np.vstack([system.D1, system.D1[rows]]), states=system.states, inputs=system.inputs,
        outputs=system.outputs + tuple(aliases),
        output_units=system.output_units + tuple(system.output_units[r] for r in rows))

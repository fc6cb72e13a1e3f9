"""A linear static aeroelastic system with named states, inputs and outputs.

The system, at dynamic pressure ``q`` [Pa], is

    (K - q A) x = (B0 + q B1) u
            y   = (C0 + q C1) x + (D0 + q D1) u

with ``x`` the structural and compliant-actuator states (pitch, twist, the actual deflections of
the surfaces driven through a servo spring), ``u`` the surface commands [rad] and ``y`` the named
outputs that limits and objectives use (lift, C_L, pitch, each surface's actual deflection, command
and hinge moment, local incidences ...). ``K`` is the structural stiffness (plus the servo springs),
``A`` the aerodynamic stiffness per unit ``q``; ``B0`` carries the commands into the servo springs
(``k_s u_s``), ``B1`` the aerodynamic loads of rigidly driven surfaces (a rigid surface is no state;
its deflection is its command). Every output is affine in ``q``: hinge moments and lift are
proportional to ``q``, deflections and pitch are states or commands.

Divergence is the generalised eigenproblem ``K v = q A v``: the static system is singular at its
real positive eigenvalues. Everything an optimiser needs follows from :meth:`output_maps`: each
output as a linear map of the commands at each ``q``.

This is the model of python-control's ``StateSpace`` with named signals (shape checks at
construction, ``find_output``); a static system has no ``A, B`` dynamics, only the pencil ``(K, A)``.

References
----------
issue 10 ("One core abstraction"); docs/physics.md (signs and units).
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["LinearAeroelasticSystem", "OutputMaps", "SingularSystemError", "NAME_PATTERN", "PREFIX_PATTERN",
           "QUALIFIED_PATTERN", "DIVERGENCE_NOISE"]

#: divergence pressures above this multiple of ||K|| / ||A|| are rounding noise (divergence_pressures)
DIVERGENCE_NOISE = 1e6

#: names of states, inputs and outputs: lower-case letters, digits and '_', starting with a letter
NAME_PATTERN = r"[a-z][a-z0-9_]*"
#: a prefix of a stacked system's states and outputs (a scenario name, :mod:`gearing_opt.system.stack`)
PREFIX_PATTERN = r"[a-z0-9][a-z0-9_-]*"
#: names of states and outputs: a name, optionally after ``<prefix>:`` prefixes (``"nominal:lift"``);
#: inputs are always plain names
QUALIFIED_PATTERN = rf"(?:{PREFIX_PATTERN}:)*{NAME_PATTERN}"

#: a point is singular when |det| of the row-scaled system is below this (as model/equilibrium.py)
_SINGULAR_REL = 1e-13


class SingularSystemError(ValueError):
    """The static system has no unique equilibrium at some ``q`` (at a divergence pressure)."""


def _names(kind: str, names: tuple[str, ...], size: int, pattern: str = NAME_PATTERN) -> tuple[str, ...]:
    names = tuple(names)
    if len(names) != size:
        raise ValueError(f"{kind} names: need {size}, got {len(names)} ({names!r})")
    for n in names:
        if not isinstance(n, str) or re.fullmatch(pattern, n) is None:
            raise ValueError(f"{kind} name {n!r} must match {pattern} (lower-case letters, digits, '_'"
                             + (", after optional '<prefix>:' prefixes)" if pattern != NAME_PATTERN else ")"))
    dup = sorted(n for n, k in Counter(names).items() if k > 1)
    if dup:
        raise ValueError(f"{kind} names must be unique, repeated: {', '.join(dup)}")
    return names


def _matrix(label: str, value: ArrayLike, shape: tuple[int, int]) -> np.ndarray:
    arr = np.array(value, dtype=float, copy=True)
    if arr.ndim != 2 or arr.shape != shape:
        raise ValueError(f"{label} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{label} must be finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality, hashable
class OutputMaps:
    """Every output as a linear map of the commands at each ``q``: ``y = matrix[i] @ u``.

    Attributes
    ----------
    q : ndarray (nq,)                  dynamic pressures [Pa]
    matrix : ndarray (nq, p, m)        [output unit per rad of command]
    outputs, inputs : tuple[str, ...]  names of the p outputs and m inputs
    """

    q: np.ndarray
    matrix: np.ndarray
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]

    def __post_init__(self) -> None:
        if self.matrix.shape != (self.q.shape[0], len(self.outputs), len(self.inputs)):
            raise ValueError(f"matrix must have shape {(self.q.shape[0], len(self.outputs), len(self.inputs))}, "
                             f"got {self.matrix.shape}")

    def __getitem__(self, name: str) -> np.ndarray:
        """The map of output ``name``, shape (nq, m) [unit/rad]."""
        return self.matrix[:, _index(self.outputs, name, "output"), :]


def _index(names: tuple[str, ...], name: str, kind: str) -> int:
    try:
        return names.index(name)
    except ValueError:
        raise KeyError(f"no {kind} named {name!r}; the {kind}s are: {', '.join(names)}") from None


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality, hashable
class LinearAeroelasticSystem:
    """``(K - q A) x = (B0 + q B1) u``, ``y = (C0 + q C1) x + (D0 + q D1) u`` (module docstring).

    Parameters
    ----------
    K : (n, n)    stiffness [load per unit state], e.g. [N m/rad]
    A : (n, n)    aerodynamic stiffness per unit dynamic pressure [load / (Pa unit state)]
    B0 : (n, m)   command loads at q = 0 [load/rad] (servo springs k_s)
    B1 : (n, m)   command loads per unit q [load/(Pa rad)] (aerodynamics of rigidly driven surfaces)
    C0, C1 : (p, n)   outputs per unit state, at q = 0 and per unit q [unit / state unit, unit/(Pa ...)]
    D0, D1 : (p, m)   outputs per unit command, at q = 0 and per unit q
    states, inputs, outputs : tuple[str, ...]   names, unique within each: inputs :data:`NAME_PATTERN`, states and
                                                outputs :data:`QUALIFIED_PATTERN` (``"nominal:lift"`` in a stack)
    output_units : tuple[str, ...]              unit of each output ("rad", "-", "N", "N m", "m")
    other_divergence : tuple[float, ...]        divergence pressures [Pa] of the structure in a load case these
                                                matrices do not hold (a roll lattice's symmetric case, built by the
                                                wing builder): :meth:`divergence_pressures` includes them, so every
                                                exclusion and report sees the lowest; () by default
    reuse_maps : bool                           :meth:`solve` and :meth:`response` at pressures whose maps are
                                                kept (:meth:`state_maps`, :meth:`output_maps`) are products with
                                                them, the same numbers to rounding (the wing: its baselines are
                                                certified at the schedule's pressures); False: every call solves
                                                afresh (the digits of a solve do not depend on earlier calls)

    ``n`` may be 0 (every surface rigid and no structural state), in which case outputs are ``D u``.
    """

    K: np.ndarray
    A: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    C0: np.ndarray
    C1: np.ndarray
    D0: np.ndarray
    D1: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    output_units: tuple[str, ...]
    reuse_maps: bool = False
    other_divergence: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        n, m, p = len(self.states), len(self.inputs), len(self.outputs)
        setattr_ = object.__setattr__
        setattr_(self, "states", _names("state", self.states, n, QUALIFIED_PATTERN))
        setattr_(self, "inputs", _names("input", self.inputs, m))
        setattr_(self, "outputs", _names("output", self.outputs, p, QUALIFIED_PATTERN))
        if len(self.output_units) != p:
            raise ValueError(f"output_units: need {p}, got {len(self.output_units)}")
        setattr_(self, "output_units", tuple(self.output_units))
        for label, shape in (("K", (n, n)), ("A", (n, n)), ("B0", (n, m)), ("B1", (n, m)),
                             ("C0", (p, n)), ("C1", (p, n)), ("D0", (p, m)), ("D1", (p, m))):
            setattr_(self, label, _matrix(label, getattr(self, label), shape))

    def __getstate__(self) -> dict[str, object]:
        """Pickled without the memos of maps (:func:`_memo`): they are recomputed where needed."""
        return {k: v for k, v in self.__dict__.items() if k not in _MEMOS}

    # -- names -------------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int, int]:
        """(number of states, inputs, outputs)."""
        return len(self.states), len(self.inputs), len(self.outputs)

    def find_output(self, name: str) -> int:
        """Index of output ``name``; ``KeyError`` listing the outputs if there is none."""
        return _index(self.outputs, name, "output")

    def find_input(self, name: str) -> int:
        """Index of input ``name``; ``KeyError`` listing the inputs if there is none."""
        return _index(self.inputs, name, "input")

    def find_state(self, name: str) -> int:
        """Index of state ``name``; ``KeyError`` listing the states if there is none."""
        return _index(self.states, name, "state")

    def output_unit(self, name: str) -> str:
        """The unit of output ``name``."""
        return self.output_units[self.find_output(name)]

    # -- matrices at q -----------------------------------------------------------------------------
    def matrices(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``K - q A`` (nq, n, n), ``B(q)`` (nq, n, m), ``C(q)`` (nq, p, n), ``D(q)`` (nq, p, m)."""
        qv = _pressures(q)
        return self._state_matrices(qv) + self._output_matrices(qv)

    def _state_matrices(self, qv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``K - q A``, ``B(q)`` at checked pressures ``qv`` (the solve needs no C, D: forming all four on every
        call cost half the wing solve)."""
        q3 = qv[:, None, None]
        return self.K - q3 * self.A, self.B0 + q3 * self.B1

    def _output_matrices(self, qv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``C(q)``, ``D(q)`` at checked pressures ``qv``."""
        q3 = qv[:, None, None]
        return self.C0 + q3 * self.C1, self.D0 + q3 * self.D1

    def _check_regular(self, q: np.ndarray, kq: np.ndarray) -> None:
        """:class:`SingularSystemError` where ``K - q A`` is singular; pressures found regular before are not
        tested again (the matrices are fixed; the baselines and the certification solve at the same q)."""
        if kq.shape[-1] == 0:
            return
        seen = self.__dict__.get("_regular_q")
        new = np.ones(q.shape, dtype=bool) if seen is None else ~np.isin(q, seen)
        if not np.any(new):
            return
        kn = kq if np.all(new) else kq[new]
        scale = np.max(np.abs(kn), axis=2)
        scale = np.where(scale > 0, scale, 1.0)
        bad = ~(self._scaled_dets(q[new], kn, scale) > _SINGULAR_REL)
        if np.any(bad):  # a small determinant of many states (a stack of scenarios) may still be well conditioned
            bad[bad] = ~(np.linalg.cond(kn[bad] / scale[bad][:, :, None]) < 1.0 / _SINGULAR_REL)
        if np.any(bad):
            raise SingularSystemError(f"the static system is singular at q = {q[new][bad][0]:.6g} Pa: at a divergence "
                                      "pressure, or too ill-conditioned to solve (no static equilibrium)")
        found = np.unique(q[new]) if seen is None else np.union1d(seen, q[new])
        self.__dict__["_regular_q"] = found  # frozen dataclass: the cache bypasses __setattr__

    def _scaled_dets(self, q: np.ndarray, kq: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """|det| of each ``K - q A`` (``kq``) with its rows divided by ``scale`` (their largest entries): where the
        pencil's eigenvalues mu are known (:meth:`divergence_pressures`) and K is regular,
        ``|det K| prod |1 - q / mu|`` over the scales' product (no factorisation per q), else by LU."""
        pencil = self.__dict__.get("_pencil")
        if pencil is None or not math.isfinite(pencil[0]):
            return np.abs(np.linalg.det(kq / scale[:, :, None]))
        log_det_k, mu = pencil
        with np.errstate(divide="ignore"):
            return np.exp(log_det_k + np.sum(np.log(np.abs(1.0 - q[:, None] / mu[None, :])), axis=1)
                          - np.sum(np.log(scale), axis=1))

    def state_maps(self, q: ArrayLike) -> np.ndarray:
        """``G(q) = (K - q A)^-1 B(q)``, (nq, n, m): the states per unit command [state unit/rad]."""
        return _memo(self, "_state_memo", _pressures(q), self._solve_state_maps)

    def _solve_state_maps(self, qv: np.ndarray) -> np.ndarray:
        kq, bq = self._state_matrices(qv)
        self._check_regular(qv, kq)
        if kq.shape[-1] == 0:
            return np.zeros((qv.shape[0], 0, len(self.inputs)))
        return np.linalg.solve(kq, bq)

    def output_maps(self, q: ArrayLike) -> OutputMaps:
        """Each output as a linear map of the commands, ``C(q) G(q) + D(q)``, at each ``q`` [Pa] (1-D).

        The maps at each q are kept (:func:`_memo`): the schedule, its certification and the baselines ask for
        the same pressures (with ``reuse_maps``, :meth:`solve` and :meth:`response` there are products with them)."""
        qv = _pressures(q)
        return OutputMaps(q=qv, matrix=_memo(self, "_output_memo", qv, self._output_map_matrices),
                          outputs=self.outputs, inputs=self.inputs)

    def _output_map_matrices(self, qv: np.ndarray) -> np.ndarray:
        cq, dq = self._output_matrices(qv)
        return cq @ self.state_maps(qv) + dq

    # -- evaluation --------------------------------------------------------------------------------
    def solve(self, q: ArrayLike, u: ArrayLike) -> np.ndarray:
        """The states ``x`` (nq, n) at ``q`` (nq,) [Pa] for commands ``u`` (nq, m) or (m,) [rad].

        Solves ``(K - q A) x = B(q) u`` point by point (vectorised); :class:`SingularSystemError`
        where the system is singular.
        """
        qv = _pressures(q)
        uv = self._commands(qv, u)
        known = _memo_hit(self, "_state_memo", qv) if self.reuse_maps else None
        if known is not None:  # the state maps at every q are known: x = G(q) u
            return np.einsum("knm,km->kn", known, uv)
        kq, bq = self._state_matrices(qv)
        self._check_regular(qv, kq)
        if kq.shape[-1] == 0:
            return np.zeros((qv.shape[0], 0))
        return np.linalg.solve(kq, (bq @ uv[..., None]))[..., 0]

    def evaluate(self, q: ArrayLike, x: ArrayLike, u: ArrayLike) -> np.ndarray:
        """The outputs ``y = C(q) x + D(q) u`` (nq, p) for states ``x`` (nq, n) and commands ``u``."""
        qv = _pressures(q)
        uv = self._commands(qv, u)
        xv = np.asarray(x, dtype=float).reshape(qv.shape[0], len(self.states))
        cq, dq = self._output_matrices(qv)
        return (cq @ xv[..., None])[..., 0] + (dq @ uv[..., None])[..., 0]

    def response(self, q: ArrayLike, u: ArrayLike) -> np.ndarray:
        """The outputs (nq, p) at ``q`` [Pa] for commands ``u`` [rad]: :meth:`solve` then :meth:`evaluate`, or
        (``reuse_maps``) ``M(q) u`` where the output maps at every q are kept."""
        qv = _pressures(q)
        known = _memo_hit(self, "_output_memo", qv) if self.reuse_maps else None
        if known is not None:
            return np.einsum("kpm,km->kp", known, self._commands(qv, u))
        return self.evaluate(qv, self.solve(qv, u), u)

    def residual(self, q: ArrayLike, x: ArrayLike, u: ArrayLike) -> np.ndarray:
        """``(K - q A) x - B(q) u`` (nq, n) [load]; zero at equilibrium."""
        qv = _pressures(q)
        uv = self._commands(qv, u)
        xv = np.asarray(x, dtype=float).reshape(qv.shape[0], len(self.states))
        kq, bq = self._state_matrices(qv)
        return (kq @ xv[..., None])[..., 0] - (bq @ uv[..., None])[..., 0]

    def _commands(self, q: np.ndarray, u: ArrayLike) -> np.ndarray:
        uv = np.asarray(u, dtype=float)
        m = len(self.inputs)
        if uv.shape == (m,):
            uv = np.broadcast_to(uv, (q.shape[0], m))
        if uv.shape != (q.shape[0], m):
            raise ValueError(f"commands must have shape ({m},) or ({q.shape[0]}, {m}), got {uv.shape}")
        return uv

    # -- divergence --------------------------------------------------------------------------------
    def divergence_pressures(self) -> np.ndarray:
        """Real positive ``q`` [Pa] where ``K - q A`` is singular, smallest first (generalised eigenproblem), and
        :attr:`other_divergence`.

        The eigenvalues of the pencil ``(K, A)``; infinite ones (``A`` singular: states the air does not
        load) and complex ones (relative imaginary part above 1e-9) are dropped, and so are those above
        ``DIVERGENCE_NOISE * ||K|| / ||A||`` (2-norms): rounding noise of a nearly singular ``A`` (a 30 deg
        aft-swept strip wing gave 1.08e15 Pa for ||K|| / ||A|| = 1.2e5 Pa).
        """
        if not self.states:
            return np.zeros(0)
        cached = self.__dict__.get("_divergence_pressures")  # computed once per system (its matrices are fixed)
        if cached is not None:
            return cached.copy()
        if self.K.shape[0] == 1:  # one state: the pencil's eigenvalue is K / A (correctly rounded; no scipy import)
            with np.errstate(divide="ignore", invalid="ignore"):
                w = (self.K[0] / self.A[0]).astype(complex)
        else:
            import scipy.linalg  # here only: the load-time checks build systems without it (``check`` stays light)

            w = scipy.linalg.eigvals(self.K, self.A)
        w = w[np.isfinite(w)]
        self.__dict__["_pencil"] = (float(np.linalg.slogdet(self.K)[1]), w)  # the determinants of _check_regular
        real = w[np.abs(w.imag) <= 1e-9 * np.maximum(np.abs(w), 1e-300)].real
        norm_a = float(np.linalg.norm(self.A, 2))
        cap = DIVERGENCE_NOISE * float(np.linalg.norm(self.K, 2)) / norm_a if norm_a > 0 else math.inf
        out = np.sort(np.r_[real[(real > 0) & (real <= cap)], np.asarray(self.other_divergence, dtype=float)])
        self.__dict__["_divergence_pressures"] = out  # frozen dataclass: the cache bypasses __setattr__
        return out.copy()

    def divergence_pressure(self) -> float:
        """The smallest real positive divergence pressure [Pa], inf if there is none."""
        qs = self.divergence_pressures()
        return float(qs[0]) if qs.size else math.inf


#: most floats a system keeps per memo of maps (:func:`_memo`; 32 MB): past it the memo starts again
_MEMO_FLOATS = 1 << 22
#: the memos' keys in a system's ``__dict__``: the state maps, the output maps
_MEMOS = ("_state_memo", "_output_memo")


def _memo(system: LinearAeroelasticSystem, key: str, qv: np.ndarray, compute: Callable[[np.ndarray], np.ndarray]
          ) -> np.ndarray:
    """``compute(qv)`` (nq, ...), per pressure computed once per system (its matrices are fixed): the rows at the
    pressures not seen before are computed together (each pressure's solve is its own: the digits do not depend on
    which pressures share a call) and kept in ``system.__dict__[key]`` (q -> read-only row), at most
    :data:`_MEMO_FLOATS` floats (a call of more is not kept)."""
    memo: dict[float, np.ndarray] = system.__dict__.setdefault(key, {})  # frozen dataclass: bypasses __setattr__
    if qv.size == 0:
        return compute(qv)
    new = np.unique(np.array([x for x in qv.tolist() if x not in memo], dtype=float))
    rows = memo
    if new.size:
        block = compute(new)
        block.setflags(write=False)
        if block.size > _MEMO_FLOATS:
            rows = {**memo, **dict(zip(new.tolist(), block))}
        else:
            if (len(memo) + new.size) * block[0].size > _MEMO_FLOATS:
                rows = {**memo, **dict(zip(new.tolist(), block))}  # this call still needs the rows it clears
                memo.clear()
            memo.update(zip(new.tolist(), block))
    return np.stack([rows[x] for x in qv.tolist()])


def _memo_hit(system: LinearAeroelasticSystem, key: str, qv: np.ndarray) -> np.ndarray | None:
    """The kept rows of :func:`_memo` at every pressure of ``qv``, None unless all are kept."""
    memo = system.__dict__.get(key)
    if not memo or qv.size == 0 or any(x not in memo for x in qv.tolist()):
        return None
    return np.stack([memo[x] for x in qv.tolist()])


def _pressures(q: ArrayLike) -> np.ndarray:
    qv = np.atleast_1d(np.asarray(q, dtype=float))
    if qv.ndim != 1:
        raise ValueError(f"q must be a scalar or 1-D array of dynamic pressures [Pa], got shape {qv.shape}")
    if not np.all(np.isfinite(qv) & (qv >= 0)):
        bad = qv[~(np.isfinite(qv) & (qv >= 0))][0]
        raise ValueError(f"q must be finite and >= 0 [Pa], got {bad:g}")
    return qv

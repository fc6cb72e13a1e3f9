"""Which schedule points the static model may be used at: the divergence margin and the flutter margin.

One rule for every optimiser (convex, robust, nonlinear) and check:

- ``excluded-divergence``: lambda (1 + q_margin) > (1 - max(divergence_margin, MIN_MARGIN)) lambda_DIV,eff
  (the compliant system's divergence lambda);
- ``excluded-flutter``: otherwise, lambda (1 + q_margin) > (1 - flutter_margin) lambda_F, with lambda_F from
  :func:`flutter_limit` (the static model cannot see flutter; the point is known from elsewhere).

With ``[limits] q_margin = m`` the limits must hold up to lambda (1 + m), so the margins are applied there.

Model level (numpy only): the problem loader (:mod:`gearing_opt.files.section`) uses it without importing
``optimise``; :mod:`gearing_opt.optimise.margin` re-exports every name for the optimisers.
"""

from __future__ import annotations

import math
import weakref
from typing import Any, Protocol, Sequence

import numpy as np

from ..options import EXCLUDED_STATUSES as EXCLUDED
from ..options import Status

__all__ = ["included_points", "MIN_MARGIN", "flutter_limit", "flutter_basis", "exclusion_status", "exclusion_warnings",
           "valid_range", "EXCLUDED", "GIVEN_BASES"]

#: points closer than this (relative) to the compliant divergence pressure are always excluded, whatever
#: ``divergence_margin`` says: the static system is singular to working precision there (a response
#: amplified 1e4-fold and an LP too ill-conditioned to name its binding limits)
MIN_MARGIN = 1e-4


#: ``summary["flutter"]["basis"]`` when lambda_F is not computed: ``given`` ([limits] flutter_lambda), ``none`` (no
#: flutter point known); a computed one is one of :data:`gearing_opt.dynamics.flutter.FLUTTER_BASES`
GIVEN_BASES = ("given", "none")


def included_points(lam: np.ndarray, lam_div_eff: float, margin: float, q_margin: float = 0.0) -> np.ndarray:
    """Mask of the points inside the divergence margin:
    lambda (1 + q_margin) <= (1 - max(margin, MIN_MARGIN)) lambda_DIV,eff."""
    if not np.isfinite(lam_div_eff):
        return np.ones(np.shape(lam), dtype=bool)
    return np.asarray(lam) * (1.0 + q_margin) <= (1.0 - max(margin, MIN_MARGIN)) * lam_div_eff


def exclusion_warnings(file: str, lam: np.ndarray, lam_div_eff: float, divergence_margin: float, div_label: str,
                       lam_flutter: float, flutter_margin: float, flutter_source: str = "", q_margin: float = 0.0,
                       variable: str = "lambda", unit: str = "") -> list[str]:
    """The check's warnings for the points :func:`exclusion_status` excludes, one line per kind: how many, their
    range, and the threshold on the schedule variable itself (the margins and ``q_margin`` included), so the
    counted points are exactly those above it. ``div_label`` names the divergence value ("lambda_DIV,eff", "q_D"),
    ``flutter_source`` where lambda_F comes from ("[limits] flutter_lambda"; "" for none); ``variable`` and
    ``unit`` name the grid ("lambda", ""; a wing: "q", " Pa")."""
    lam = np.asarray(lam, dtype=float)
    status = np.array(exclusion_status(lam, lam_div_eff, divergence_margin, lam_flutter, flutter_margin, q_margin))
    qm = f" / (1 + q_margin {q_margin:g})" if q_margin > 0 else ""
    m_d = max(divergence_margin, MIN_MARGIN)
    kinds = ((Status.EXCLUDED_DIVERGENCE, "divergence", (1.0 - m_d) * lam_div_eff / (1.0 + q_margin),
              f"(1 - {m_d:g}) x {div_label} {lam_div_eff:.4g}{unit}{qm}"),
             (Status.EXCLUDED_FLUTTER, "flutter", (1.0 - flutter_margin) * lam_flutter / (1.0 + q_margin),
              f"(1 - {flutter_margin:g}) x {'q_F' if variable == 'q' else 'lambda_F'} {lam_flutter:.4g}{unit}"
              + (f", {flutter_source}" if flutter_source else "") + qm))
    out = []
    for kind, what, edge, formula in kinds:
        hit = status == kind
        if np.any(hit):
            out.append(f"{file}: warning: [schedule] {int(hit.sum())} of {lam.size} points ({variable} "
                       f"{lam[hit].min():.4g}..{lam[hit].max():.4g}{unit}) lie past the {what} margin ({variable} > "
                       f"{edge:.4g}{unit} = {formula}); they will be reported as {kind}")
    return out


class _FlutterLimits(Protocol):
    @property
    def flutter_lambda(self) -> float | None: ...


class _HasLimits(Protocol):
    """What :func:`flutter_limit` reads of a :class:`~gearing_opt.files.section.Problem` (a protocol, so that this
    module, which files/section.py imports, does not import files/section.py)."""

    @property
    def limits(self) -> _FlutterLimits: ...


def flutter_limit(problem: _HasLimits) -> tuple[float, str]:
    """The flutter lambda the schedule must stay below, and where it comes from.

    The only reader of ``[limits] flutter_lambda``. When the problem has an ``[inertia]`` table the
    flutter point computed from it (Theodorsen aerodynamics, p-k; :func:`gearing_opt.dynamics.flutter`; its
    ``limit_lambda``: the lowest over 0..1 x the stated damping unless ``flutter_with_damping``) replaces
    ``flutter_lambda`` (issue 11); it is computed once per problem object (with :func:`flutter_basis`).

    Returns
    -------
    (lambda_F [-], source) : (float, str)
        ``(inf, "")`` when no flutter point is known.
    """
    if getattr(problem, "inertia", None) is not None:
        lam_f, src, _ = _computed(problem)
        return lam_f, src
    lf = problem.limits.flutter_lambda
    if lf is None:
        return math.inf, ""
    return float(lf), "[limits] flutter_lambda"


def flutter_basis(problem: _HasLimits) -> dict[str, Any]:
    """``summary["flutter"]``: what the flutter limit in force rests on (docs/contract.md).

    ``basis`` (``lowest-over-damping`` | ``damped`` | ``no-damping-stated`` for a computed point, ``given`` |
    ``none`` otherwise), ``lambda_in_force`` (= ``lambda_flutter``), ``scale_in_force`` (the damping multiple whose
    point is in force), ``lambda_damped`` / ``lambda_undamped`` (the stated damping / none) and
    ``lambda_by_damping_scale`` ({"0": .., "0.25": .., .., "1": ..}); the computed-only keys are None otherwise.
    """
    if getattr(problem, "inertia", None) is not None:
        return dict(_computed(problem)[2])
    lf, _ = flutter_limit(problem)
    return {"basis": GIVEN_BASES[0] if math.isfinite(lf) else GIVEN_BASES[1], "lambda_in_force": lf,
            "scale_in_force": None, "lambda_damped": None, "lambda_undamped": None, "lambda_by_damping_scale": None}


#: id(problem) -> (weak reference to it, (lambda_F, source, basis)); problems hold dicts, so they are not hashable
_COMPUTED: dict[int, tuple["weakref.ref[Any]", tuple[float, str, dict[str, Any]]]] = {}


def _computed(problem: Any) -> tuple[float, str, dict[str, Any]]:
    hit = _COMPUTED.get(id(problem))
    if hit is not None and hit[0]() is problem:
        return hit[1]
    from ..dynamics.flutter import flutter  # scipy.optimize: only with [inertia]

    res = flutter(problem)
    lf = res.limit_lambda
    basis = {"basis": res.basis, "lambda_in_force": lf, "scale_in_force": res.limit_scale(),
             "lambda_damped": res.lambda_, "lambda_undamped": res.undamped_lambda,
             "lambda_by_damping_scale": {f"{sc:g}": lam for sc, lam in res.by_damping_scale}}
    out = (lf, "computed from [inertia] (Theodorsen, p-k)" if math.isfinite(lf)
           else "computed from [inertia]: no flutter found", basis)
    key = id(problem)
    _COMPUTED[key] = (weakref.ref(problem, lambda _ref: _COMPUTED.pop(key, None)), out)
    return out


def exclusion_status(lam: np.ndarray, lam_div_eff: float, divergence_margin: float, lam_flutter: float,
                     flutter_margin: float, q_margin: float = 0.0) -> list[str]:
    """Per point: ``"excluded-divergence"``, ``"excluded-flutter"`` or ``""`` (solved).

    Parameters
    ----------
    lam : ndarray (n,)               schedule [-]
    lam_div_eff : float              compliant divergence lambda [-] (inf if none)
    divergence_margin, flutter_margin, q_margin : float   relative [-]
    lam_flutter : float              flutter lambda [-] (inf if unknown)
    """
    lam = np.asarray(lam, dtype=float)
    div = ~included_points(lam, lam_div_eff, divergence_margin, q_margin)
    flut = lam * (1.0 + q_margin) > (1.0 - flutter_margin) * lam_flutter if math.isfinite(lam_flutter) \
        else np.zeros(lam.shape, dtype=bool)
    return [Status.EXCLUDED_DIVERGENCE if d else (Status.EXCLUDED_FLUTTER if f else "") for d, f in zip(div, flut)]


def valid_range(lam: np.ndarray, status: Sequence[str]) -> dict[str, Any]:
    """The lambda range over which the schedule is valid and why it ends.

    Returns ``{"lambda_low", "lambda_high", "ends_by"}``: the first and last grid points not excluded
    (None when every point is), and ``"divergence-margin"`` | ``"flutter-margin"`` (the status of the
    first excluded point after the range, or of the first point when all are excluded) or
    ``"last-grid-point"``.
    """
    lam = np.asarray(lam, dtype=float)
    ok = np.array([s not in EXCLUDED for s in status], dtype=bool)
    def ends_by(s: str) -> str:
        return "flutter-margin" if s == Status.EXCLUDED_FLUTTER else "divergence-margin"

    if not ok.any():
        return {"lambda_low": None, "lambda_high": None, "ends_by": ends_by(status[0] if len(status) else "")}
    k = np.flatnonzero(ok)
    after = [s for s in status[k[-1] + 1:] if s in EXCLUDED]
    return {"lambda_low": float(lam[k[0]]), "lambda_high": float(lam[k[-1]]),
            "ends_by": ends_by(after[0]) if after else "last-grid-point"}

"""Least-squares calibration from wind-tunnel data: derivatives (Table 2) and servo stiffness (Fig. 8).

Derivative CSV (``calibrate_derivatives``)
------------------------------------------
One row per measured point, angles in degrees, coefficients from the paper's Eq. (22)
(``C_L = L / (q S)``, ``C_M = M_c/4 / (q S c)``):

=============  ==========================================================================
column         meaning
=============  ==========================================================================
alpha_deg      pitch from the zero-lift line [deg], nose up positive
beta_deg       TE surface deflection [deg], TE down positive
gamma_deg      LE surface deflection [deg], LE down positive
cl             measured lift coefficient [-]
cm             measured quarter-chord moment coefficient [-], nose up positive
sweep          optional: ``alpha`` | ``beta`` | ``gamma``, the series the row belongs to
=============  ==========================================================================

As in the paper, each derivative is the slope of one straight-line fit (with intercept) of ``cl``
or ``cm`` against one angle over that angle's series ("the contributions of alpha, beta and gamma
are found from individual measurements"). Without a ``sweep`` column a row belongs to the series of
its only non-zero angle; rows with all three angles zero belong to every series; a row with two
non-zero angles is an error (add ``sweep``). Each fit reports the estimate, its standard error
``sqrt(s^2 / Sxx)`` with ``s^2 = RSS / (n - 2)``, and ``R^2``, as Table 2 does. Slopes are per radian.

Stiffness CSV (``calibrate_stiffness``)
---------------------------------------
Commanded and measured deflections over dynamic pressure (the paper's Fig. 8 experiment):

======================  ==================================================================
column                  meaning
======================  ==================================================================
dynamic_pressure_Pa     free-stream dynamic pressure q [Pa]
alpha_deg               measured pitch [deg]
beta_cmd_deg            commanded TE deflection [deg]
beta_deg                measured (actual) TE deflection [deg]
gamma_cmd_deg           commanded LE deflection [deg]
gamma_deg               measured (actual) LE deflection [deg]
te_hinge_moment_Nm      optional: measured TE hinge moment [N m]
le_hinge_moment_Nm      optional: measured LE hinge moment [N m]
======================  ==================================================================

The actuator model is that of ``docs/physics.md``: ``beta = beta_cmd + H_te / k_te`` (and likewise for
the LE surface), with ``H = q s c_f^2 (C_h_alpha alpha + C_h_beta beta + C_h_gamma gamma)`` computed
from the measured angles and a derivative set's hinge coefficients unless the hinge moments are
given. The compliance ``1/k`` is the slope of a least-squares line through the origin of the
deflection error against ``H``; ``k``'s standard error follows by the delta method and ``R^2`` is the
uncentred one (the model has no intercept).

Deflections only (the paper's Fig. 8 data have no hinge moments): give a problem file,
``calibrate(path, problem="problem.toml")`` or ``gearing-opt calibrate FILE.csv --problem
problem.toml``. The hinge moments are then computed from the measured angles with that problem's
``[section]`` chord, span and surface chord fractions and its resolved hinge-moment coefficients
(``[aero] hinge_source`` / overrides), loaded by :func:`gearing_opt.load_problem`. The problem's own
``[actuators]`` stiffnesses are not used.

Reading: cells of the numeric columns above must be numbers (an empty cell is NaN, which is an error
in a required column); a non-numeric cell is reported with the file, line and column. Each line fit
needs at least 3 points and at least 2 distinct angles.

References
----------
Platanitis & Strganac, Eq. (22), Table 2, Fig. 8.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
import pandas as pd

from gearing_opt.aero.derivatives import Derivatives
from gearing_opt.files.safe_read import InputFileError, header_words, read_text

if TYPE_CHECKING:
    from gearing_opt.files.spec import Problem

__all__ = [
    "LinearFit",
    "DerivativeCalibration",
    "StiffnessFit",
    "StiffnessCalibration",
    "read_calibration_csv",
    "calibrate_derivatives",
    "calibrate_stiffness",
    "calibrate",
    "stiffness_inputs",
    "DERIVATIVE_COLUMNS",
    "HINGE_MOMENT_COLUMNS",
    "STIFFNESS_COLUMNS",
]

DERIVATIVE_COLUMNS: tuple[str, ...] = ("alpha_deg", "beta_deg", "gamma_deg", "cl", "cm")
STIFFNESS_COLUMNS: tuple[str, ...] = (
    "dynamic_pressure_Pa", "alpha_deg", "beta_cmd_deg", "beta_deg", "gamma_cmd_deg", "gamma_deg",
)
HINGE_MOMENT_COLUMNS: tuple[str, ...] = ("te_hinge_moment_Nm", "le_hinge_moment_Nm")
_NUMERIC = tuple(dict.fromkeys(DERIVATIVE_COLUMNS + STIFFNESS_COLUMNS + HINGE_MOMENT_COLUMNS))
_ANGLES = ("alpha", "beta", "gamma")
_FITS = (  # (derivative name, coefficient column, angle)
    ("cl_alpha", "cl", "alpha"), ("cl_beta", "cl", "beta"), ("cm_beta", "cm", "beta"),
    ("cl_gamma", "cl", "gamma"), ("cm_gamma", "cm", "gamma"), ("cm_alpha", "cm", "alpha"),
)


@dataclass(frozen=True)
class LinearFit:
    """One straight-line fit ``y = intercept + estimate * x``.

    Attributes
    ----------
    name : str
        The derivative fitted (``cl_beta``, ...).
    estimate, std_error : float
        Slope and its standard error [1/rad].
    r_squared : float
        Coefficient of determination [-].
    intercept : float
        Fitted value at zero angle [-].
    n_points : int
        Number of points used.
    """

    name: str
    estimate: float
    std_error: float
    r_squared: float
    intercept: float
    n_points: int


@dataclass(frozen=True)
class DerivativeCalibration:
    """The six fits of a derivative calibration (Table 2's experimental column)."""

    fits: tuple[LinearFit, ...]

    def __getitem__(self, name: str) -> LinearFit:
        for fit in self.fits:
            if fit.name == name:
                return fit
        raise KeyError(f"no fit named {name!r}; have {[f.name for f in self.fits]}")

    def derivatives(self, source: str = "calibrated") -> Derivatives:
        """The estimates as a :class:`Derivatives` (no hinge coefficients)."""
        return Derivatives(**{f.name: f.estimate for f in self.fits}, source=source)  # type: ignore[arg-type]

    def as_frame(self) -> pd.DataFrame:
        """Table with columns ``derivative, estimate_per_rad, std_error_per_rad, r_squared, n_points``."""
        return _frame(self.fits, {"derivative": "name", "estimate_per_rad": "estimate",
                                  "std_error_per_rad": "std_error", "r_squared": "r_squared", "n_points": "n_points"})


@dataclass(frozen=True)
class StiffnessFit:
    """Fitted torsional stiffness of one actuator.

    Attributes
    ----------
    surface : str
        ``"te"`` or ``"le"``.
    stiffness, std_error : float
        ``k`` and its standard error [N m/rad].
    compliance, compliance_std_error : float
        ``1/k`` and its standard error [rad/(N m)].
    r_squared : float
        Uncentred coefficient of determination of the through-origin fit [-].
    n_points : int
    """

    surface: str
    stiffness: float
    std_error: float
    compliance: float
    compliance_std_error: float
    r_squared: float
    n_points: int


@dataclass(frozen=True)
class StiffnessCalibration:
    """TE and LE actuator stiffness fits."""

    te: StiffnessFit
    le: StiffnessFit

    def as_frame(self) -> pd.DataFrame:
        """Table with columns ``surface, stiffness_Nm_per_rad, std_error_Nm_per_rad, r_squared, n_points``."""
        return _frame((self.te, self.le), {"surface": "surface", "stiffness_Nm_per_rad": "stiffness",
                                           "std_error_Nm_per_rad": "std_error", "r_squared": "r_squared",
                                           "n_points": "n_points"})


def _frame(rows: tuple[object, ...], columns: dict[str, str]) -> pd.DataFrame:
    """One row per fit, ``columns`` mapping each column to the fit's attribute."""
    return pd.DataFrame({c: [getattr(r, a) for r in rows] for c, a in columns.items()})


def _require(df: pd.DataFrame, columns: tuple[str, ...], what: str) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"{what} data lack column(s) {missing}; have {list(df.columns)}")
    for c in columns:  # a DataFrame built in Python may hold strings: name the first bad cell
        converted = pd.to_numeric(df[c], errors="coerce")
        bad = converted.isna() & df[c].notna()
        if bad.any():
            row = bad.to_numpy().nonzero()[0][0]
            raise ValueError(f"{what} data: row {df.index[row]!r}, column {c!r}: not a number: {df[c].iloc[row]!r}")
    values = df[list(columns)].apply(pd.to_numeric).to_numpy(dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{what} data contain NaN or infinite values in {list(columns)}")


def read_calibration_csv(path: str | Path) -> pd.DataFrame:
    """Read a calibration CSV (columns in the module docstring).

    Raises
    ------
    ValueError
        If the file cannot be read or has neither the derivative nor the stiffness columns.
    """
    try:
        reader = csv.reader(io.StringIO(read_text(path), newline=""))
        records = [(reader.line_num, row) for row in reader if any(cell.strip() for cell in row)]
    except (InputFileError, csv.Error) as exc:
        raise ValueError(f"{path}: cannot read calibration CSV: {exc}") from None
    if not records:
        raise ValueError(f"{path}: cannot read calibration CSV: the file is empty")
    header = [c.strip() for c in records[0][1]]
    columns: dict[str, list[object]] = {c: [] for c in header}
    if len(columns) != len(header):
        raise ValueError(f"{path}: line {records[0][0]}: a column name repeats; the file {header_words(header)}")
    for line, row in records[1:]:
        if len(row) != len(header):
            raise ValueError(f"{path}: line {line}: {len(row)} fields, the header has {len(header)}")
        for name, cell in zip(header, row):
            text = cell.strip()
            if name in _NUMERIC:
                try:
                    columns[name].append(float(text) if text else math.nan)
                except ValueError:
                    raise ValueError(
                        f"{path}: line {line}, column {name!r}: not a number: {text[:40]!r}"
                    ) from None
            else:
                columns[name].append(text)
    df = pd.DataFrame(columns)
    if not (set(DERIVATIVE_COLUMNS) <= set(df.columns) or set(STIFFNESS_COLUMNS) <= set(df.columns)):
        raise ValueError(
            f"{path}: needs columns {list(DERIVATIVE_COLUMNS)} (derivatives) or "
            f"{list(STIFFNESS_COLUMNS)} (stiffness); the file {header_words(header)}"
        )
    return df


def _line_fit(name: str, x: np.ndarray, y: np.ndarray) -> LinearFit:
    n = x.size
    distinct = int(np.unique(x).size)
    if n < 3 or distinct < 2:
        raise ValueError(
            f"{name}: need at least 3 points and at least 2 distinct angles, got {n} point(s) at "
            f"{distinct} distinct angle(s)"
        )
    xm, ym = x.mean(), y.mean()
    sxx = float(np.sum((x - xm) ** 2))
    slope = float(np.sum((x - xm) * (y - ym)) / sxx)
    intercept = float(ym - slope * xm)
    rss = float(np.sum((y - intercept - slope * x) ** 2))
    tss = float(np.sum((y - ym) ** 2))
    se = math.sqrt(rss / (n - 2) / sxx)
    r2 = 1.0 - rss / tss if tss > 0 else 1.0
    return LinearFit(name, slope, se, r2, intercept, n)


def _series(df: pd.DataFrame) -> dict[str, np.ndarray]:
    if "sweep" in df.columns:
        sweep = df["sweep"].astype(str).str.strip().str.lower()
        bad = sorted(set(sweep) - set(_ANGLES))
        if bad:
            raise ValueError(f"column 'sweep' must hold alpha, beta or gamma, got {bad}")
        return {a: (sweep == a).to_numpy() for a in _ANGLES}
    nonzero = np.column_stack([df[a + "_deg"].to_numpy(dtype=float) != 0.0 for a in _ANGLES])
    count = nonzero.sum(axis=1)
    if np.any(count > 1):
        rows = np.flatnonzero(count > 1)[:5].tolist()
        raise ValueError(f"rows {rows} vary more than one angle; add a 'sweep' column naming each row's series")
    origin = count == 0
    return {a: nonzero[:, i] | origin for i, a in enumerate(_ANGLES)}


def calibrate_derivatives(df: pd.DataFrame) -> DerivativeCalibration:
    """Fit cl_alpha, cl_beta, cm_beta, cl_gamma, cm_gamma and cm_alpha by least squares.

    Parameters
    ----------
    df : pandas.DataFrame
        Columns ``alpha_deg, beta_deg, gamma_deg, cl, cm`` and optionally ``sweep`` (module
        docstring). Angles [deg].

    Returns
    -------
    DerivativeCalibration
        Estimates, standard errors [1/rad] and R^2 of each fit.

    References
    ----------
    Platanitis & Strganac, Eq. (22) and Table 2.
    """
    _require(df, DERIVATIVE_COLUMNS, "derivative calibration")
    series = _series(df)
    fits = []
    for name, column, angle in _FITS:
        rows = series[angle]
        x = np.radians(df.loc[rows, angle + "_deg"].to_numpy(dtype=float))
        fits.append(_line_fit(name, x, df.loc[rows, column].to_numpy(dtype=float)))
    return DerivativeCalibration(tuple(fits))


def _origin_fit(surface: str, h: np.ndarray, delta: np.ndarray) -> StiffnessFit:
    n = h.size
    shh = float(np.sum(h * h))
    if n < 2 or shh == 0.0:
        raise ValueError(f"{surface} stiffness: need at least 2 points with non-zero hinge moment")
    comp = float(np.sum(h * delta) / shh)
    rss = float(np.sum((delta - comp * h) ** 2))
    comp_se = math.sqrt(rss / (n - 1) / shh)
    if comp <= 0.0:
        raise ValueError(
            f"{surface} stiffness: fitted compliance {comp:.3g} rad/(N m) is not positive; the "
            "deflection errors do not follow the hinge moments (check signs and hinge coefficients)"
        )
    r2 = 1.0 - rss / float(np.sum(delta * delta)) if np.any(delta) else 1.0
    return StiffnessFit(surface, 1.0 / comp, comp_se / comp**2, comp, comp_se, r2, n)


def calibrate_stiffness(
    df: pd.DataFrame,
    derivatives: Derivatives | None = None,
    chord: float | None = None,
    span: float | None = None,
    le_chord_fraction: float | None = None,
    te_chord_fraction: float | None = None,
) -> StiffnessCalibration:
    """Fit the TE and LE actuator stiffnesses from commanded vs measured deflections.

    Parameters
    ----------
    df : pandas.DataFrame
        Columns of the module docstring; angles [deg], dynamic pressure [Pa], hinge moments [N m].
    derivatives : Derivatives, optional
        Hinge coefficients [1/rad]; needed unless both hinge-moment columns are given.
    chord, span : float, optional
        Section chord and span [m]; needed with ``derivatives``.
    le_chord_fraction, te_chord_fraction : float, optional
        Surface chord fractions [-]; needed with ``derivatives``.

    Returns
    -------
    StiffnessCalibration
        ``k_te``, ``k_le`` [N m/rad] with standard errors and R^2.
    """
    _require(df, STIFFNESS_COLUMNS, "stiffness calibration")
    q = df["dynamic_pressure_Pa"].to_numpy(dtype=float)
    ang = {a: np.radians(df[a + "_deg"].to_numpy(dtype=float)) for a in _ANGLES}
    out = {}
    for surface, angle, fraction in (("te", "beta", te_chord_fraction), ("le", "gamma", le_chord_fraction)):
        column = f"{surface}_hinge_moment_Nm"
        if column in df.columns:
            h = df[column].to_numpy(dtype=float)
        else:
            if derivatives is None or not derivatives.has_hinge or None in (chord, span, fraction):
                raise ValueError(
                    f"no {column!r} column: give a problem file (calibrate(..., problem=...), "
                    f"'gearing-opt calibrate FILE.csv --problem PROBLEM.toml') or derivatives with hinge "
                    f"coefficients, chord, span and {surface}_chord_fraction to compute the hinge moments"
                )
            ch = sum(getattr(derivatives, f"ch_{surface}_{a}") * ang[a] for a in _ANGLES)
            h = q * span * (fraction * chord) ** 2 * ch  # type: ignore[operator]
        delta = ang[angle] - np.radians(df[angle + "_cmd_deg"].to_numpy(dtype=float))
        out[surface] = _origin_fit(surface, h, delta)
    return StiffnessCalibration(te=out["te"], le=out["le"])


def stiffness_inputs(problem: "str | Path | Problem") -> dict[str, object]:
    """Keyword arguments of :func:`calibrate_stiffness` taken from a problem (file or object).

    Returns ``derivatives`` (the problem's resolved set, hinge coefficients included), ``chord``,
    ``span``, ``le_chord_fraction`` and ``te_chord_fraction``.

    Raises
    ------
    ValueError
        If the problem file cannot be loaded (the loader's message) or its derivative set has no
        hinge coefficients.
    """
    if isinstance(problem, (str, Path)):
        from gearing_opt import load_problem

        problem = load_problem(problem)
    d = problem.derivatives
    if not d.has_hinge:
        raise ValueError(
            f"problem {problem.name!r} has no hinge-moment coefficients (hinge_source 'none'); "
            "set [aero] hinge_source or give hinge-moment columns"
        )
    s = problem.section
    return {"derivatives": d, "chord": s.chord, "span": s.span,
            "le_chord_fraction": s.le_chord_fraction, "te_chord_fraction": s.te_chord_fraction}


def calibrate(
    data: str | Path | pd.DataFrame,
    kind: Literal["auto", "derivatives", "stiffness"] = "auto",
    problem: "str | Path | Problem | None" = None,
    **kwargs: object,
) -> DerivativeCalibration | StiffnessCalibration:
    """Calibrate from a CSV path or a DataFrame; ``kind="auto"`` picks by the columns present.

    Parameters
    ----------
    data : str, Path or pandas.DataFrame
        CSV file (columns in the module docstring) or the same table.
    kind : {"auto", "derivatives", "stiffness"}
        ``"auto"``: stiffness when the stiffness columns are all present, else derivatives.
    problem : str, Path or Problem, optional
        For a stiffness fit without hinge-moment columns: a problem file (or loaded problem) that
        supplies chord, span, chord fractions and hinge coefficients (:func:`stiffness_inputs`).
        Explicit ``kwargs`` override it. Ignored by a derivative fit.
    **kwargs
        Passed to :func:`calibrate_stiffness` (derivatives, chord, span, chord fractions).
    """
    df = read_calibration_csv(data) if isinstance(data, (str, Path)) else data
    if kind == "auto":
        kind = "stiffness" if set(STIFFNESS_COLUMNS) <= set(df.columns) else "derivatives"
    if kind == "derivatives":
        return calibrate_derivatives(df)
    if kind == "stiffness":
        needs_problem = not all(c in df.columns for c in HINGE_MOMENT_COLUMNS)
        if problem is not None and needs_problem:
            kwargs = {**stiffness_inputs(problem), **kwargs}
        return calibrate_stiffness(df, **kwargs)  # type: ignore[arg-type]
    raise ValueError(f"kind must be 'auto', 'derivatives' or 'stiffness', got {kind!r}")

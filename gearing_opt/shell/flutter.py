"""``gearing-opt flutter FILE --out DIR``: the flutter point, V-g and V-f plots and the p-k table of one problem.

Writes ``DIR/<name>/flutter/`` whole or not at all (built in a temporary folder, then renamed):

- ``vg.csv``: the p-k sweep, one row per (mode, lambda): ``mode, mode_name, mode_label, lambda, velocity_m_s, dynamic_pressure_Pa,
  damping_g, damping_ratio, real_part_1_s, frequency_rad_s, frequency_Hz``;
- ``flutter.json`` (a wing's keys name q [Pa] where a section's name lambda: ``q_flutter_Pa``, ...):
  ``found, lambda_flutter, velocity_m_s, dynamic_pressure_Pa, frequency_rad_s, frequency_Hz,
  mode`` (amplitude, its ``unit`` (m for plunge, with ``amplitude_over_semichord`` h/b; rad for angles) and phase
  [deg] by degree of freedom; ``mode_normalisation``), ``lambda_divergence_dynamic``, ``lambda_range``, the
  same point without viscous damping (``lambda_flutter_undamped``, ``velocity_m_s_undamped``,
  ``frequency_rad_s_undamped``), the point at each sampled multiple of the stated damping
  (``lambda_flutter_by_damping_scale``) and the schedule's limit ``lambda_flutter_schedule_limit`` with its
  ``basis`` (the lowest over the samples unless ``[inertia] flutter_with_damping = true``);
- ``vg.png``, ``vf.png``: damping g and frequency [Hz] against U [m/s] (matplotlib, headless), with the stated
  damping (solid) and without viscous damping (dashed, same colour per mode) when the model has damping; the
  legend gives each mode's in-vacuo shape with the signs of its coordinates ("h/b -0.24 (antiphase)").

A wing file (``[wing]`` with its inertia keys, :func:`gearing_opt.wing.flutter.wing_flutter`) writes the same
files; its sweep variable is q itself, so every ``lambda`` there is q [Pa] and ``--lambda LO HI`` is a q range [Pa],
and the mode is by natural mode (``bending-1``, ``torsion-1``, ...; amplitudes of the mass-normalised modes).

Errors (bad file, no ``[inertia]`` or wing inertia keys, unwritable folder) are one line on stderr and exit status
1; no traceback.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
from pathlib import Path

from ..dynamics.flutter import FlutterResult, flutter
from ..dynamics.theodorsen import DOF_NAMES

__all__ = ["run_flutter_command", "write_flutter_outputs"]


#: flutter.json keys of a section (lambda) -> of a wing, whose flutter result's "lambda" is q [Pa]
_WING_KEYS = {"lambda_flutter": "q_flutter_Pa", "lambda_divergence_dynamic": "q_divergence_dynamic_Pa",
              "lambda_range": "q_range_Pa", "lambda_flutter_undamped": "q_flutter_undamped_Pa",
              "lambda_flutter_by_damping_scale": "q_flutter_by_damping_scale_Pa",
              "lambda_flutter_schedule_limit": "q_flutter_schedule_limit_Pa"}


def _point(res: FlutterResult, semichord: float, wing: bool = False) -> dict[str, object]:
    """flutter.json: a section's keys in lambda; a wing's (``wing``) in q [Pa] (:data:`_WING_KEYS`)."""
    point = _section_point(res, semichord)
    if not wing:
        return point
    point["mode_normalisation"] = "amplitudes of the natural modes (modal), the largest 1"
    return {_WING_KEYS.get(k, k): v for k, v in point.items()}


def _section_point(res: FlutterResult, semichord: float) -> dict[str, object]:
    def num(v: float) -> object:
        return v if math.isfinite(v) else ("inf" if v > 0 else None if math.isnan(v) else "-inf")

    return {
        "found": res.found, "lambda_flutter": num(res.lambda_), "velocity_m_s": num(res.velocity_m_s),
        "dynamic_pressure_Pa": num(res.dynamic_pressure_Pa), "frequency_rad_s": num(res.frequency_rad_s),
        "frequency_Hz": num(res.frequency_rad_s / (2 * math.pi)),
        "mode": {k: {"amplitude": abs(v), "unit": "m" if k == "plunge" else "rad" if k in DOF_NAMES else "modal",
                     **({"amplitude_over_semichord": abs(v) / semichord} if k == "plunge" else {}),
                     "phase_deg": math.degrees(math.atan2(v.imag, v.real))}
                 for k, v in res.mode.items()},
        "mode_normalisation": "pitch amplitude alpha = 1 rad (the largest surface angle without pitch); plunge in m "
                              "(amplitude_over_semichord: over b = c/2), angles in rad",
        "lambda_divergence_dynamic": num(res.divergence_lambda), "lambda_range": list(res.lam_range),
        "lambda_flutter_undamped": num(res.undamped_lambda), "velocity_m_s_undamped": num(res.undamped_velocity_m_s),
        "frequency_rad_s_undamped": num(res.undamped_frequency_rad_s),
        "lambda_flutter_by_damping_scale": {f"{sc:g}": num(lam) for sc, lam in res.by_damping_scale},
        "lambda_flutter_schedule_limit": num(res.limit_lambda), "basis": res.basis,
    }


def write_flutter_outputs(res: FlutterResult, folder: Path, title: str, semichord: float, wing: bool = False) -> None:
    """Write the table, the point and both plots of a :class:`FlutterResult` into ``folder`` (must exist);
    ``semichord`` b [m] makes the plunge amplitude dimensionless (h/b)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = ["mode", "mode_name", "mode_label", "lambda", "velocity_m_s", "dynamic_pressure_Pa", "damping_g", "damping_ratio", "real_part_1_s",
            "frequency_rad_s", "frequency_Hz"]
    res.vg[cols].to_csv(folder / "vg.csv", index=False)
    (folder / "flutter.json").write_text(json.dumps(_point(res, semichord, wing), indent=2) + "\n")
    curves = [("stated damping" if res.vg_undamped is not None else "", res.vg, "-", res.velocity_m_s, res.lambda_)]
    if res.vg_undamped is not None:
        curves.append(("undamped", res.vg_undamped, "--", res.undamped_velocity_m_s, res.undamped_lambda))
    for name, col, label in (("vg", "damping_g", "damping g = 2 Re(p) / Im(p) [-]"),
                             ("vf", "frequency_Hz", "frequency [Hz]")):
        fig, ax = plt.subplots(figsize=(7.2, 4.8))
        for which, table, ls, u_f, lam_f in curves:
            tag = f" ({which})" if which else ""
            for mode, grp in table.groupby("mode"):
                ax.plot(grp["velocity_m_s"], grp[col], ls=ls, color=f"C{int(str(mode))}",
                        label=f"mode {mode}{tag}: {grp['mode_label'].iloc[0]}" if ls == "-" else f"mode {mode}{tag}")
            if math.isfinite(u_f):
                ax.axvline(u_f, color="k", ls=ls, lw=0.8, label=f"flutter{tag} U = {u_f:.2f} m/s" + (
                    f" (q {lam_f:.5g} Pa)" if wing else f" (lambda {lam_f:.3f})"))
        if name == "vg":
            ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_xlabel("U [m/s]")
        ax.set_ylabel(label)
        ax.set_title(f"{title}: {'V-g' if name == 'vg' else 'V-f'} (p-k, Theodorsen)")
        ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(folder / f"{name}.png", dpi=120)
        plt.close(fig)


def run_flutter_command(path: str | Path, out_dir: str | Path, lam_range: tuple[float, float] | None = None,
                        points: int = 200) -> int:
    """The ``flutter`` subcommand: 0 on success, 1 on an expected error (one line on stderr)."""
    from ..files.kind import problem_kind
    from ..files.section import ProblemError, load_problem
    from ..files.wing import load_wing_problem

    path = Path(path)
    try:
        if not path.is_file():
            raise ProblemError(f"{path}: no such file")
        if problem_kind(path) == "wing":
            wing = load_wing_problem(path)
            if wing.inertia is None:
                raise ValueError(f"{path}: wing flutter needs [wing] mass_kg_per_m, cg_axis and pitch_inertia_kg_m "
                                 "(see docs/dynamics.md)")
            from ..wing.flutter import wing_flutter

            name, semichord = wing.name, 0.25 * (wing.model.geometry.root_chord + wing.model.geometry.tip_chord)
            res = wing_flutter(wing, lam_range, points)
        else:
            problem = load_problem(path)
            if problem.inertia is None:
                raise ValueError(f"{path}: flutter needs an [inertia] table (masses, inertias; see docs/dynamics.md)")
            name, semichord = problem.name, 0.5 * problem.section.chord
            res = flutter(problem, lam_range, points)
    except (ProblemError, ValueError, OSError) as exc:
        text = " ".join(str(exc).split())
        print(text if text.startswith(str(path)) else f"{path}: {text}", file=sys.stderr)
        return 1
    target = Path(out_dir) / name / "flutter"
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".flutter-", dir=target.parent))
        try:
            write_flutter_outputs(res, tmp, name, semichord, wing=problem_kind(path) == "wing")
            if target.exists():
                shutil.rmtree(target)
            os.replace(tmp, target)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
    except OSError as exc:
        print(f"{target}: cannot write: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    var = "q" if res.natural_frequencies_rad_s else "lambda"
    if res.found:
        head = (f"{name}: flutter at {var} = {res.lambda_:.4g} (U = {res.velocity_m_s:.3g} m/s, "
                f"{res.frequency_rad_s / (2 * math.pi):.3g} Hz)")
    else:
        head = f"{name}: no flutter for {var} in [{res.lam_range[0]:.3g}, {res.lam_range[1]:.3g}]"
    if res.basis == "no-damping-stated":  # nothing to say without viscous damping (a wing has none)
        und = ""
    elif math.isfinite(res.undamped_lambda):
        und = (f"without viscous damping at {var} = {res.undamped_lambda:.4g} (U = {res.undamped_velocity_m_s:.3g} "
               "m/s)")
    else:
        und = "none without viscous damping"
    why = {"damped": "damped: flutter_with_damping = true, relies on the stated damping",
           "lowest-over-damping": "the lowest over " + ", ".join(f"{sc:g}" for sc, _ in res.by_damping_scale)
                                  + " x the stated damping",
           "no-damping-stated": "no viscous damping stated"}[res.basis]
    limit = (f"schedule limit {var}_F = {res.limit_lambda:.4g} ({why})"
             if math.isfinite(res.limit_lambda) else "no schedule limit")
    print(f"{head}; {und + '; ' if und else ''}{limit}; results in {target}")
    return 0

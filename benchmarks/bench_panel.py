"""Time one full panel derivative set (all 12 coefficients) at 200 panels.

Run from the repository root: ``python benchmarks/bench_panel.py``. Target: under 50 ms. One set is
five Hess-Smith solves (undeflected, TE +/- step, LE +/- step), each a vectorised influence matrix and
one LU factorisation shared by both free-stream components.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gearing_opt.aero.panel import panel_derivatives  # noqa: E402

TARGET_MS = 50.0


def main(panels: int = 200, repeats: int = 30) -> float:
    panel_derivatives(panels=panels)  # warm-up (imports, BLAS threads)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        panel_derivatives(panels=panels)
        times.append((time.perf_counter() - t0) * 1e3)
    median = statistics.median(times)
    print(
        f"panel derivative set (12 coefficients, {panels} panels): median {median:.1f} ms, "
        f"min {min(times):.1f} ms over {repeats} runs (target < {TARGET_MS:.0f} ms)"
    )
    return median


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)

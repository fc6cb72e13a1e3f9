"""One BLAS thread inside computations whose result must not depend on the thread count.

OpenBLAS's threaded LU factorisation (``dgetrf``, behind ``scipy.linalg.lu_factor``) and triangular solves
split their blocks by the number of threads, so the panel method's derivatives differed in the last digits
(1e-15 to 1e-13 relative) between ``OMP_NUM_THREADS=1`` (Dask workers) and the default; through the schedule
LP that showed as CSV bytes that differed between a Dask and a local batch. :func:`single_blas_thread` sets
every loaded OpenBLAS (numpy's and scipy's own copies) and MKL to one thread for the duration of a block and
restores the previous counts; the derivative computations run inside it (:mod:`gearing_opt.aero.cache`),
and so do the wing solve and its tables (``solve_wing``, ``wing_tables``: the swept wing's degenerate LP amplified
the threaded LU's last digits to 7e-6 relative).

Only libraries already loaded when the block starts are set (the derivative cache imports ``scipy.linalg``
first, whose BLAS the panel solve uses). The libraries are found in ``/proc/self/maps`` (Linux). Where that does not exist the block runs with the
library's own thread count (a documented limit: results may then differ in the last digits with
``OMP_NUM_THREADS``).
"""

from __future__ import annotations

import ctypes
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["single_blas_thread", "blas_thread_controls"]

#: (get, set) symbol pairs of the thread count in the BLAS builds numpy and scipy ship
_OPENBLAS_SYMBOLS: tuple[tuple[str, str], ...] = (
    ("openblas_get_num_threads", "openblas_set_num_threads"),
    ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
    ("scipy_openblas_get_num_threads", "scipy_openblas_set_num_threads"),
    ("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
)
_HINTS = ("openblas", "mkl_rt", "libmkl")

Control = tuple[Callable[[], int], Callable[[int], None]]
_controls: dict[str, list[Control]] = {}


def _library_paths() -> list[str]:
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as fh:
            paths = {line.split(None, 5)[-1].strip() for line in fh if any(h in line.lower() for h in _HINTS)}
    except OSError:
        return []
    return sorted(p for p in paths if p.startswith("/"))


def _control(get_fn: Any, set_fn: Any) -> Control:
    get_fn.restype = ctypes.c_int
    set_fn.argtypes = [ctypes.c_int]
    set_fn.restype = None

    def get() -> int:
        return int(get_fn())

    def set_(n: int) -> None:
        set_fn(n)

    return get, set_


def _controls_of(path: str) -> list[Control]:
    try:
        lib = ctypes.CDLL(path)
    except OSError:
        return []
    out: list[Control] = []
    for get_name, set_name in _OPENBLAS_SYMBOLS:
        if hasattr(lib, get_name) and hasattr(lib, set_name):
            out.append(_control(getattr(lib, get_name), getattr(lib, set_name)))
    if hasattr(lib, "MKL_Get_Max_Threads") and hasattr(lib, "MKL_Set_Num_Threads"):
        out.append(_control(lib.MKL_Get_Max_Threads, lib.MKL_Set_Num_Threads))
    return out


_scanned: list[tuple[int, list[Control]]] = []  # (len(sys.modules) at the scan, its controls): the last scan


def blas_thread_controls() -> list[Control]:
    """(get, set) functions of the thread count of every BLAS library loaded in this process. The memory map is
    read again only where the number of imported modules changed since the last scan (reading /proc/self/maps
    cost ~4 ms a call, twice a solve): numpy's and scipy's BLAS arrive with their extension modules; a library
    loaded without an import (CasADi's IPOPT plugin dlopens its own OpenBLAS, whose threads the guarded blocks do
    not use) is found at the next scan after an import."""
    if _scanned and _scanned[0][0] == len(sys.modules):
        return list(_scanned[0][1])
    found: list[Control] = []
    for path in _library_paths():
        if path not in _controls:
            _controls[path] = _controls_of(path)
        found += _controls[path]
    _scanned[:] = [(len(sys.modules), found)]
    return list(found)


@contextmanager
def single_blas_thread() -> Iterator[None]:
    """Run the block with one BLAS thread in every loaded BLAS library; restore the counts after it."""
    controls = blas_thread_controls()
    saved = [get() for get, _ in controls]
    try:
        for _, set_fn in controls:
            set_fn(1)
        yield
    finally:
        for (_, set_fn), n in zip(controls, saved):
            set_fn(n)

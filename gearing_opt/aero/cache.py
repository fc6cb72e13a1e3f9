"""A cache of computed derivative sets (panel method, NeuralFoil), in memory and on disk.

A panel solve costs about a second per problem load; the result depends only on the geometry and
the method's settings. Each set is stored under a key that hashes every input of the computation
and the package version (a new release never reads an old release's numbers), as one small JSON
file: ``<cache dir>/derivatives/<key>.json``.

Where (first that applies):

- ``GEARING_OPT_CACHE=0`` (or ``false``/``no``/``off``): no cache at all, not even in memory;
- ``GEARING_OPT_CACHE_DIR``: that folder;
- ``$XDG_CACHE_HOME/gearing-opt``, else ``~/.cache/gearing-opt``.

Writes are atomic (a temporary file in the same folder, then ``os.replace``), so a reader never
sees half a file; a file that cannot be read or parsed, or whose content does not match its key, is
ignored and rewritten. A folder that cannot be written is no error: the set is then only kept in
memory. :func:`clear_derivative_cache` empties both.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Mapping

from .. import __version__
from ..blas import single_blas_thread
from .derivatives import DERIVATIVE_FIELDS, Derivatives

__all__ = ["cache_dir", "cache_enabled", "cached_derivatives", "clear_derivative_cache", "cache_key",
           "CACHE_DIR_ENV", "CACHE_ENV"]

CACHE_DIR_ENV = "GEARING_OPT_CACHE_DIR"
CACHE_ENV = "GEARING_OPT_CACHE"
_FORMAT = 1  # bump when the stored layout changes
_memory: dict[str, Derivatives] = {}


def cache_enabled() -> bool:
    """False when ``GEARING_OPT_CACHE`` is ``0``, ``false``, ``no`` or ``off``."""
    return os.environ.get(CACHE_ENV, "1").strip().lower() not in ("0", "false", "no", "off")


def cache_dir() -> Path:
    """The cache folder (module docstring); not created here."""
    given = os.environ.get(CACHE_DIR_ENV)
    if given:
        return Path(given)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "gearing-opt"


def cache_key(inputs: Mapping[str, Any]) -> str:
    """SHA-256 of the inputs (JSON, sorted keys), the package version and the storage format."""
    text = json.dumps({"inputs": dict(inputs), "version": __version__, "format": _FORMAT}, sort_keys=True,
                      default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _encode(d: Derivatives) -> dict[str, Any]:
    return {n: (None if v != v else v) for n, v in d.as_dict().items()}  # NaN (v != v) as null


def _decode(obj: Any) -> Derivatives:
    values: dict[str, Any] = {n: (math.nan if obj[n] is None else float(obj[n])) for n in DERIVATIVE_FIELDS}
    return Derivatives(**values, source=str(obj["source"]), hinge_source=str(obj["hinge_source"]))


def _read(path: Path, key: str) -> Derivatives | None:
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(stored, dict) or stored.get("key") != key:
            return None
        return _decode(stored["derivatives"])
    except (OSError, ValueError, KeyError, TypeError):
        return None  # missing, unreadable or corrupt: computed again and rewritten


def _write(path: Path, key: str, d: Derivatives, inputs: Mapping[str, Any]) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".json", dir=path.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                json.dump({"key": key, "version": __version__, "inputs": dict(inputs), "derivatives": _encode(d)}, fh,
                          default=repr)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError:
        pass  # a read-only or full cache folder: keep the set in memory only


def _computed(compute: Callable[[], Derivatives]) -> Derivatives:
    """``compute()`` with one BLAS thread: the same digits whatever ``OMP_NUM_THREADS`` (:mod:`gearing_opt.blas`)."""
    import scipy.linalg  # noqa: F401  -- loads scipy's own BLAS now, so that single_blas_thread sets it too

    with single_blas_thread():
        return compute()


def cached_derivatives(inputs: Mapping[str, Any], compute: Callable[[], Derivatives]) -> Derivatives:
    """``compute()``, or the set stored for ``inputs`` (every argument the computation depends on)."""
    if not cache_enabled():
        return _computed(compute)
    key = cache_key(inputs)
    hit = _memory.get(key)
    if hit is not None:
        return hit
    path = cache_dir() / "derivatives" / f"{key}.json"
    found = _read(path, key)
    if found is None:
        found = _computed(compute)
        _write(path, key, found, inputs)
    _memory[key] = found
    return found


def clear_derivative_cache(*, memory_only: bool = False) -> int:
    """Empty the in-memory cache and (unless ``memory_only``) delete the stored files of the cache folder;
    returns how many files were deleted."""
    _memory.clear()
    if memory_only:
        return 0
    removed = 0
    for entry in (cache_dir() / "derivatives").glob("*.json"):
        try:
            entry.unlink()
            removed += 1
        except OSError:  # a folder named *.json, or one another process removed first
            pass
    return removed

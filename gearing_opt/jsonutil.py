"""One conversion of results to JSON-ready values, used by the Result summary and by summary.json."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["to_jsonable", "to_python"]


def to_python(value: Any) -> Any:
    """Plain Python containers and floats (numpy -> Python, dataclasses -> dicts); NaN and inf stay floats,
    so a summary can be computed with (``summary["lambda_divergence"] > 2``)."""
    return to_jsonable(value, encode_nonfinite=False)


def to_jsonable(value: Any, digits: int | None = None, *, encode_nonfinite: bool = True) -> Any:
    """A JSON-serialisable copy: numpy -> Python, NaN -> None, +-inf -> "inf" / "-inf", Path -> str,
    dataclasses -> dicts; floats rounded to ``digits`` significant digits where given.
    ``encode_nonfinite=False`` keeps NaN and inf as floats (see :func:`to_python`)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not encode_nonfinite and not math.isfinite(v):
            return v
        if math.isnan(v):
            return None
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return float(f"{v:.{digits}g}") if digits is not None else v
    if isinstance(value, np.ndarray):
        return [to_jsonable(v, digits, encode_nonfinite=encode_nonfinite) for v in value.tolist()]
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v, digits, encode_nonfinite=encode_nonfinite) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v, digits, encode_nonfinite=encode_nonfinite) for v in value]
    if isinstance(value, Path):
        return value.as_posix()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_jsonable(dataclasses.asdict(value), digits, encode_nonfinite=encode_nonfinite)
    return value

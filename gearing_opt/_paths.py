"""Where the project's reference data live (the top-level ``data/`` folder beside the package)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["DATA_DIR"]

#: The ``data/`` folder of the source tree (the package is installed editable, ``pip install -e .``).
DATA_DIR: Path = Path(__file__).resolve().parent.parent / "data"

"""``python -m gearing_opt``: the ``gearing-opt`` command line."""

from .cli import main

raise SystemExit(main())

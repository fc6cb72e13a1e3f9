"""``python -m gearing_opt``: the ``gearing-opt`` command line."""

from .shell.cli import main

raise SystemExit(main())

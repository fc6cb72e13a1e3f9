"""The margins of the schedule points, for the optimisers: every name of :mod:`gearing_opt.model.margin`
(which the problem loader uses without importing ``optimise``), re-exported unchanged."""

from __future__ import annotations

from ..model.margin import (EXCLUDED, GIVEN_BASES, MIN_MARGIN, exclusion_status, exclusion_warnings, flutter_basis,
                            flutter_limit, included_points, valid_range)

__all__ = ["included_points", "MIN_MARGIN", "flutter_limit", "flutter_basis", "exclusion_status", "exclusion_warnings",
           "valid_range", "EXCLUDED", "GIVEN_BASES"]

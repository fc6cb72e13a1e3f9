"""Schedule optimisers: the limit rows shared by all, the convex path (cvxpy/Clarabel), baselines, results."""

from .limits import LIMIT_NAMES, LimitRow, check_limits, limit_rows
from .result import Result
from .solve import solve

__all__ = ["LIMIT_NAMES", "LimitRow", "check_limits", "limit_rows", "Result", "solve"]

"""Task planning: the Fast Downward adapter (and, later, the TAMP loop built on it)."""

from dominfer.planning.fast_downward import (
    PlannerConfig,
    PlannerResult,
    PlanStatus,
    locate_fast_downward,
    solve,
)

__all__ = ["PlanStatus", "PlannerConfig", "PlannerResult", "locate_fast_downward", "solve"]

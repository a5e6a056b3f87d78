"""Task planning: the Fast Downward adapter (and, later, the TAMP loop built on it)."""

from dominfer.planning.fast_downward import (
    RUNNERS,
    PlannerConfig,
    PlannerResult,
    PlanStatus,
    clear_cache,
    locate_fast_downward,
    solve,
    stop_workers,
)

__all__ = [
    "RUNNERS",
    "PlanStatus",
    "PlannerConfig",
    "PlannerResult",
    "clear_cache",
    "locate_fast_downward",
    "solve",
    "stop_workers",
]

"""From poses to logic: predicate time series and the logical trajectory of a demonstration.

- :mod:`~dominfer.ingest.atoms.series`: every classifier of the vocabulary on one clock, flicker
  removed, three-valued (:func:`evaluate`, :class:`AtomSeries`);
- :mod:`~dominfer.ingest.atoms.unseen`: when the tracker lost each frame, and which atoms depend
  on its pose (unknown there);
- :mod:`~dominfer.ingest.atoms.trajectory`: the logical trajectory τ, from action labels
  (:func:`from_labels`) or from segments;
- :mod:`~dominfer.ingest.atoms.trajectory_file`: logical trajectories to and from the symbolic
  trajectory files of other learners.
"""

from dominfer.ingest.atoms.series import AtomSeries, SeriesConfig, evaluate
from dominfer.ingest.atoms.trajectory import LogicalTrajectory, TrajectoryStep, from_labels

__all__ = [
    "AtomSeries",
    "LogicalTrajectory",
    "SeriesConfig",
    "TrajectoryStep",
    "evaluate",
    "from_labels",
]

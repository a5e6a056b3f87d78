"""Robot logs of 6D poses into pose tables, predicate time series and logical trajectories.

Ingest's rooms follow the stages a recording goes through:

- :mod:`~dominfer.ingest.read`: containers and messages — :func:`read_log` turns a log (MCAP,
  ROS 1 bags, rosbag2; Foxglove protobuf or JSON, ROS 1 or ROS 2 messages) into an
  :class:`~dominfer.ingest.tables.IngestedLog` in the world frame;
- :mod:`~dominfer.ingest.atoms`: series and atoms — :func:`evaluate` runs every classifier of
  the vocabulary on one clock (an :class:`AtomSeries`: true, false, or unknown where the tracker
  lost an object), :func:`from_labels` reads the logical trajectory off action labels;
- :mod:`~dominfer.ingest.segment`: segmentation — :func:`segment` finds the actions of an
  unlabelled demonstration;
- :mod:`~dominfer.ingest.scene`: scene files (``--scene``) and problems from recorded scenes;
- :mod:`~dominfer.ingest.capture`: human demonstrations captured from video or a pose tracker;
- :func:`~dominfer.ingest.pipeline.ingest`: read, evaluate and extract for one file;
  :mod:`~dominfer.ingest.tables`: the tables the stages pass on.

Nothing here imports the simulator or a model: real logs ingest on a machine without them.
"""

from dominfer.ingest.atoms.series import AtomSeries, SeriesConfig, evaluate
from dominfer.ingest.atoms.trajectory import LogicalTrajectory, TrajectoryStep, from_labels
from dominfer.ingest.pipeline import IngestConfig, IngestResult, ingest, write_outputs
from dominfer.ingest.read.mcap_reader import ReaderConfig, read_log
from dominfer.ingest.segment.segmentation import SegmentationConfig, segment
from dominfer.ingest.tables import IngestedLog, IngestWarning

__all__ = [
    "AtomSeries",
    "IngestConfig",
    "IngestResult",
    "IngestWarning",
    "IngestedLog",
    "LogicalTrajectory",
    "ReaderConfig",
    "SegmentationConfig",
    "SeriesConfig",
    "TrajectoryStep",
    "evaluate",
    "from_labels",
    "ingest",
    "read_log",
    "segment",
    "write_outputs",
]

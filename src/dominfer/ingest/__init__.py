"""MCAP logs of 6D poses into pose tables, predicate time series and logical trajectories.

- :func:`~dominfer.ingest.mcap_reader.read_log`: a log (Foxglove protobuf or JSON, ROS 2) into an
  :class:`~dominfer.ingest.tables.IngestedLog` in the world frame;
- :func:`~dominfer.ingest.series.evaluate`: every classifier of the vocabulary on one clock, with
  flicker removed, as an :class:`~dominfer.ingest.series.AtomSeries`;
- :func:`~dominfer.ingest.trajectory.from_labels` and :func:`~dominfer.ingest.segmentation.segment`:
  the logical trajectory, from action labels or found in the data;
- :func:`~dominfer.ingest.pipeline.ingest`: all three for one file;
- :func:`~dominfer.ingest.scene_file.read_scene`: the scene file of logs that do not say which
  objects they show (``--scene``);
- :func:`~dominfer.ingest.problem_from_logs.problem_from_logs`: a validation problem from a
  recorded initial scene and a recorded goal scene.

Nothing here imports the simulator or a model: real logs ingest on a machine without them.
"""

from dominfer.ingest.mcap_reader import ReaderConfig, read_log
from dominfer.ingest.pipeline import IngestConfig, IngestResult, ingest, write_outputs
from dominfer.ingest.segmentation import SegmentationConfig, segment
from dominfer.ingest.series import AtomSeries, SeriesConfig, evaluate
from dominfer.ingest.tables import IngestedLog, IngestWarning
from dominfer.ingest.trajectory import LogicalTrajectory, TrajectoryStep, from_labels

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

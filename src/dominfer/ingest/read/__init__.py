"""Reading robot logs: containers, their records and pose messages, into world-frame tables.

- :mod:`~dominfer.ingest.read.mcap_reader`: :func:`read_log`, the one entry for every log, and
  its :class:`ReaderConfig`;
- :mod:`~dominfer.ingest.read.mcap_records`: the records of an MCAP file, whole, cut short or
  damaged;
- :mod:`~dominfer.ingest.read.foxglove`, :mod:`~dominfer.ingest.read.protobuf_frames`: Foxglove
  pose messages in protobuf and JSON;
- :mod:`~dominfer.ingest.read.ros`: ROS pose messages;
- :mod:`~dominfer.ingest.read.transforms`: the transform tree, parent→child samples to world
  poses; :mod:`~dominfer.ingest.read.pose_checks`: checks and repairs of the samples;
- :mod:`~dominfer.ingest.read.places`: where in a log a problem is (file, topic, frame, time).
"""

from dominfer.ingest.read.mcap_reader import ReaderConfig, read_log

__all__ = ["ReaderConfig", "read_log"]

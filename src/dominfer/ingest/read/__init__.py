"""Reading robot logs: containers, their records and pose messages, into world-frame tables.

- :mod:`~dominfer.ingest.read.mcap_reader`: :func:`read_log`, the one entry for every log of
  every container, and its :class:`ReaderConfig`;
- :mod:`~dominfer.ingest.read.containers`: which container a log is (MCAP, ROS 1 bag, rosbag2
  folder, ``.db3`` file), found by content, and which logs a list of paths holds;
- the containers' records, whole, cut short or damaged: :mod:`~dominfer.ingest.read.mcap_records`
  (MCAP), :mod:`~dominfer.ingest.read.rosbag1` (ROS 1 bags), :mod:`~dominfer.ingest.read.rosbag2`
  (rosbag2 folders and ``.db3`` files);
- :mod:`~dominfer.ingest.read.foxglove`, :mod:`~dominfer.ingest.read.protobuf_frames`: Foxglove
  pose messages in protobuf and JSON;
- :mod:`~dominfer.ingest.read.ros`: ROS 1 and ROS 2 messages (poses, joint states, text);
- :mod:`~dominfer.ingest.read.transforms`: the transform tree, parent→child samples to world
  poses; :mod:`~dominfer.ingest.read.pose_checks`: checks and repairs of the samples;
- :mod:`~dominfer.ingest.read.places`: where in a log a problem is (file, topic, frame, time).
"""

from dominfer.ingest.read.mcap_reader import ReaderConfig, read_log

__all__ = ["ReaderConfig", "read_log"]

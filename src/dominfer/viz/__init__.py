"""Rerun recordings of logs, inference results and plan executions.

- :func:`~dominfer.viz.recording.write_log_recording`: a log as a ``.rrd`` file: the world in 3D,
  one 0/1 series per changing ground atom, the action segments (:mod:`~dominfer.viz.log_recording`),
  the robot drawn from its URDF and moved by the log's joint states (:mod:`~dominfer.viz.robot`);
- :func:`~dominfer.viz.recording.write_overlay`: an inference run's ``report.json`` for that log:
  the domain, the scores, the search trace, the estimator's input scene graphs and the
  demonstration's states (:mod:`~dominfer.viz.scene_graphs`), the validation plans executed in
  simulation (:mod:`~dominfer.viz.inference_overlay`, :mod:`~dominfer.viz.plan_replay`);
- :mod:`~dominfer.viz.recording_ids`: the application and recording ids every recording of a log
  shares with Rerun's own import of it, so that they merge into one recording;
- :mod:`~dominfer.viz.rerun_tool`: Rerun's CLI (``mcap convert``, ``rrd merge``, the viewer);
- :mod:`~dominfer.viz.blueprint`: the viewer layouts.

Recordings are written offline, to files; nothing is sent over the network.
"""

from dominfer.errors import VizError
from dominfer.viz.recording import LogRecording, VizConfig, write_log_recording, write_overlay
from dominfer.viz.recording_ids import RecordingIds, recording_ids

__all__ = [
    "LogRecording",
    "RecordingIds",
    "VizConfig",
    "VizError",
    "recording_ids",
    "write_log_recording",
    "write_overlay",
]

"""Scene files and observed scenes: which objects a recording shows, and problems from scenes.

- :mod:`~dominfer.ingest.scene.scene_file`: the scene file (``--scene``), read and written;
- :mod:`~dominfer.ingest.scene.checks`: the scene checked against its log before any work, and
  why a log gave no action;
- :mod:`~dominfer.ingest.scene.config_files`: ingest's YAML and JSON files as plain values;
- :mod:`~dominfer.ingest.scene.problem_from_logs`: a validation problem from a recorded initial
  scene and a recorded goal scene.
"""

from dominfer.ingest.scene.scene_file import SceneEntry, SceneFile, read_scene, write_scene

__all__ = ["SceneEntry", "SceneFile", "read_scene", "write_scene"]

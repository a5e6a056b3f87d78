"""Human demonstrations captured on a CPU: 6D poses from video (ArUco) or from a pose tracker.

- :func:`~dominfer.ingest.capture.aruco.capture_aruco`: a video or a folder of frames, the
  camera (:func:`~dominfer.ingest.capture.camera.load_camera`) and the marker layout
  (:func:`~dominfer.ingest.capture.markers.load_markers`, a scene file with the markers) into
  a dominfer MCAP log;
- :func:`~dominfer.ingest.capture.tracker.import_poses`: FoundationPose matrices or a
  CSV/JSON pose table into the same format;
- :func:`~dominfer.ingest.capture.geometry.mesh_geometry` and
  :func:`~dominfer.ingest.capture.geometry.refine_pose`: object sizes from meshes, ICP
  refinement of a pose against a depth image.

OpenCV and open3d are imported inside the functions that need them; nothing here imports the
simulator.
"""

from dominfer.ingest.capture.aruco import ArucoConfig, CaptureSummary, capture_aruco
from dominfer.ingest.capture.camera import Camera, load_camera
from dominfer.ingest.capture.frames import FrameSource
from dominfer.ingest.capture.geometry import MeshGeometry, mesh_geometry, refine_pose
from dominfer.ingest.capture.markers import load_markers
from dominfer.ingest.capture.tracker import ImportSummary, import_poses
from dominfer.ingest.scene.scene_file import Marker, SceneEntry, SceneFile, read_scene

__all__ = [
    "ArucoConfig",
    "Camera",
    "CaptureSummary",
    "FrameSource",
    "ImportSummary",
    "Marker",
    "MeshGeometry",
    "SceneEntry",
    "SceneFile",
    "capture_aruco",
    "import_poses",
    "load_camera",
    "load_markers",
    "mesh_geometry",
    "read_scene",
    "refine_pose",
]

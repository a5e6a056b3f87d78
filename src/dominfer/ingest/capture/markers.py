"""Which ArUco markers sit where: the markers file of a marker capture.

The markers file is a scene file (:mod:`dominfer.ingest.scene.scene_file`) whose objects carry their
markers, with the ArUco dictionary and the markers that fix the world frame::

    dictionary: DICT_4X4_50          # an OpenCV predefined ArUco dictionary
    task: stacking                   # optional, stored in the scene metadata
    world:                           # markers fixed on the table (or a board): the world frame
      - {id: 0, size: 0.08, position: [0.45, 0.25, 0.0], rpy_deg: [0, 0, 0]}
    objects:
      - name: block0
        type: block
        size: [0.04, 0.04, 0.04]     # box extent in the object frame, metres; or a mesh:
        mesh: meshes/block0.obj      # OBJ/PLY/STL, size from it (relative to this file)
        markers:
          - {id: 10, size: 0.032, position: [0, 0, 0.02]}          # on the top face
          - {id: 11, size: 0.032, position: [0.02, 0, 0], rpy_deg: [90, 0, 90]}
      - name: table                  # a fixture without markers: its pose is given
        type: table
        size: [0.9, 1.2, 0.05]
        fixture: true
        pose: {position: [0.6, 0.0, -0.025]}

A marker's ``size`` is the side of its black square (without the white margin); its pose
(``position`` and ``quaternion`` or ``rpy_deg``) is that of the marker frame in the object frame
(or in the world, for world markers). The marker frame is OpenCV's: origin at the square's centre,
x to the right and y up as the marker is printed, z out of the face. The object frame is the
centre of the object's box, which is what dominfer's classifiers take an object's pose to be.
"""

from __future__ import annotations

from pathlib import Path

from dominfer.errors import IngestError
from dominfer.ingest.scene.scene_file import SceneFile, read_scene


def load_markers(path: str | Path, *, require_markers: bool = True) -> SceneFile:
    """The markers file at ``path``: a scene file in which every object carries markers or has
    a fixed pose (with ``require_markers`` False, any scene file)."""
    return read_scene(path, require_markers=require_markers)


def dictionary_size(name: str, source: str, largest_id: int) -> int:
    """The number of markers in the OpenCV dictionary ``name``; IngestError for an unknown one
    or one too small for ``largest_id``."""
    import cv2

    known = sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
    if not isinstance(name, str) or name not in known:
        raise IngestError(
            f"{source}: unknown ArUco dictionary {name!r} (known: {', '.join(known)})"
        )
    size = int(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name)).bytesList.shape[0])
    if largest_id >= size:
        raise IngestError(
            f"{source}: marker id {largest_id} is not in {name}, which has ids 0..{size - 1}"
        )
    return size

"""markers.yaml: the layout, its scene metadata, meshes for sizes, and errors for bad layouts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from dominfer.errors import IngestError
from dominfer.ingest.capture import load_markers

LAYOUT = """\
dictionary: DICT_4X4_50
task: stacking
world:
  - {id: 0, size: 0.08, position: [0.4, 0.3, 0.0]}
objects:
  - name: block0
    type: block
    size: [0.04, 0.04, 0.04]
    color: [1, 0, 0, 1]
    markers:
      - {id: 10, size: 0.032, position: [0, 0, 0.02]}
      - {id: 11, size: 0.032, position: [0.02, 0, 0], rpy_deg: [90, 0, 90]}
  - name: table
    type: table
    size: [0.9, 1.2, 0.05]
    fixture: true
    pose: {position: [0.6, 0.0, -0.025]}
"""


def write(folder: Path, text: str, name: str = "markers.yaml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def test_layout_scene_and_marker_geometry(tmp_path: Path) -> None:
    layout = load_markers(write(tmp_path, LAYOUT))
    assert layout.owner() == {0: "world", 10: "block0", 11: "block0"}
    scene = layout.scene_info()
    assert scene.names == ("block0", "table") and scene.task == "stacking"
    assert scene.object_named("table").fixture and not scene.object_named("block0").fixture
    side = layout.objects[0].markers[1]
    corners = side.corners_in_parent()  # on the +x face, upright: x = 0.02 for every corner
    assert np.allclose(corners[:, 0], 0.02)
    assert np.allclose(corners[0], [0.02, -0.016, 0.016])  # top-left: marker x is object +y
    assert layout.objects[1].pose == ((0.6, 0.0, -0.025), (0.0, 0.0, 0.0, 1.0))


def test_yaml_round_trip(tmp_path: Path) -> None:
    layout = load_markers(write(tmp_path, LAYOUT))
    again = load_markers(write(tmp_path, layout.to_yaml(), "again.yaml"))
    assert again.scene_info() == layout.scene_info()
    assert again.world == layout.world
    for a, b in zip(again.objects, layout.objects, strict=True):
        assert a.pose == b.pose
        for m, n in zip(a.markers, b.markers, strict=True):
            assert (m.id, m.size) == (n.id, n.size)
            assert np.allclose(m.corners_in_parent(), n.corners_in_parent())


def test_size_from_a_mesh(tmp_path: Path) -> None:
    mesh = o3d.geometry.TriangleMesh.create_box(0.06, 0.04, 0.02)  # corner at the origin
    o3d.io.write_triangle_mesh(str(tmp_path / "box.stl"), mesh.compute_triangle_normals())
    text = LAYOUT.replace("    size: [0.04, 0.04, 0.04]\n", "    mesh: box.stl\n")
    text = text.replace("position: [0, 0, 0.02]}", "position: [0.03, 0.02, 0.02]}")
    layout = load_markers(write(tmp_path, text))
    block = layout.objects[0]
    assert np.allclose(block.object.size, (0.06, 0.04, 0.02))
    assert block.mesh == (tmp_path / "box.stl").resolve()
    # the marker on the mesh's top face centre sits on the box's top face centre
    assert np.allclose(block.markers[0].pose[0], (0.0, 0.0, 0.01))


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("id: 11", "id: 10", "marker id 10 is used twice"),
        ("DICT_4X4_50", "DICT_9X9_1", "unknown ArUco dictionary 'DICT_9X9_1'"),
        ("id: 11", "id: 77", "marker id 77 is not in DICT_4X4_50, which has ids 0..49"),
        ("    size: [0.04, 0.04, 0.04]\n", "", "needs a size"),
        ("    pose: {position: [0.6, 0.0, -0.025]}\n", "", "no markers and no fixed pose"),
        ("size: 0.032, position: [0, 0, 0.02]", "sise: 0.032", "unknown key"),
        ("type: block", "type: 'two words'", "type name"),
    ],
)
def test_bad_layouts(tmp_path: Path, old: str, new: str, message: str) -> None:
    assert old in LAYOUT
    with pytest.raises(IngestError, match=message):
        load_markers(write(tmp_path, LAYOUT.replace(old, new, 1)))


def test_scene_file_without_markers_for_tracker_import(tmp_path: Path) -> None:
    text = "objects:\n  - {name: mug, type: block, size: [0.08, 0.08, 0.1]}\n"
    with pytest.raises(IngestError, match="no markers and no fixed pose"):
        load_markers(write(tmp_path, text))
    layout = load_markers(write(tmp_path, text), require_markers=False)
    assert layout.scene_info().names == ("mug",)

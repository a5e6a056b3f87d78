"""Marker capture end to end: a rendered stacking demo captured back to the simulator's poses."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader

from dominfer.errors import IngestError
from dominfer.ingest import IngestConfig, ingest, read_log
from dominfer.ingest.capture import (
    ArucoConfig,
    Camera,
    capture_aruco,
    load_camera,
    load_markers,
)
from dominfer.ingest.capture.aruco import JitterFilter, refine_edges
from dominfer.ingest.capture.writer import CALIBRATION_TOPIC, IMAGE_TOPIC
from dominfer.ingest.scene.scene_file import SceneEntry
from dominfer.log_format import TF_STATIC_TOPIC, TF_TOPIC
from dominfer.logic.tasks import task
from tests.ingest.capture.conftest import Rendered, accuracy


@pytest.fixture(scope="module")
def captured(rendered: Rendered, tmp_path_factory: pytest.TempPathFactory) -> Path:
    r = rendered.render
    out = tmp_path_factory.mktemp("capture") / "capture.mcap"
    capture_aruco(
        r.folder / "frames", load_camera(r.camera_file), load_markers(r.markers_file), out
    )
    return out


def test_captured_poses_match_the_simulators_ground_truth(
    rendered: Rendered, captured: Path
) -> None:
    result = accuracy(read_log(captured), rendered.render)
    assert result.visible >= 3 * len(rendered.render.times_ns) * 0.9  # the markers are in view
    assert result.within(5.0, 3.0) >= 0.95
    assert result.missing <= 0.05 * result.visible
    assert float(np.mean(result.errors[:, 0])) < 3.0  # mm


def test_the_filter_and_edge_refinement_matter(rendered: Rendered, tmp_path: Path) -> None:
    """Without the sub-pixel edge refinement, contour corners sit half a pixel inside the
    marker, every marker looks too small and the poses land centimetres too far away."""
    r = rendered.render
    out = tmp_path / "plain.mcap"
    config = ArucoConfig(edge_refinement=False, filter_alpha=1.0)
    capture_aruco(
        r.folder / "frames", load_camera(r.camera_file), load_markers(r.markers_file), out, config
    )
    assert accuracy(read_log(out), r).within(5.0, 3.0) < 0.8


def test_ingesting_the_capture_gives_the_simulators_logical_trajectory(
    rendered: Rendered, captured: Path
) -> None:
    """The capture has no /actions and no gripper: both logs are segmented from their poses,
    and the states are compared on the task's predicates that poses decide (on, on_table,
    clear); holding and hand_empty need the gripper, which a camera on the blocks does not see."""
    sim = ingest(rendered.demo.path, IngestConfig(ignore_labels=True))
    cap = ingest(captured)
    assert not cap.log.labelled and cap.method == "segmented"
    executed = tuple(t.action for t in rendered.demo.transitions)
    assert sim.trajectory.actions == executed
    assert cap.trajectory.actions == executed
    comparable = task("stacking").reference_domain().predicate_names - {"holding", "hand_empty"}
    assert comparable == {"on", "on_table", "clear"}
    for a, b in zip(sim.trajectory.steps, cap.trajectory.steps, strict=True):
        assert {x for x in a.pre if x.predicate in comparable} == {
            x for x in b.pre if x.predicate in comparable
        }, a.action
        assert {x for x in a.post if x.predicate in comparable} == {
            x for x in b.post if x.predicate in comparable
        }, a.action
    # and against the labelled ground truth of the simulator's own transitions
    for step, truth in zip(cap.trajectory.steps, rendered.demo.transitions, strict=True):
        assert {x for x in step.post if x.predicate in comparable} == {
            x for x in truth.post if x.predicate in comparable
        }


def with_meshes(markers: Path, shift_m: float = 0.0) -> Path:
    """markers.yaml with each block's size given by its mesh (the renderer's OBJ), and every
    block marker's position moved by ``shift_m`` along the block's x: a mis-measured layout."""
    lines, name = [], None
    for line in markers.read_text().splitlines():
        found = re.match(r"  - name: (\w+)", line)
        if found:
            name = found.group(1) if found.group(1).startswith("block") else None
        if name and line.startswith("    size:"):
            line = f"    mesh: assets/{name}.obj"
        if name and line.startswith("      - {id:"):
            line = re.sub(
                r"position: \[([-0-9.e]+)", lambda m: f"position: [{float(m[1]) + shift_m!r}", line
            )
        lines.append(line)
    out = markers.with_name(f"markers-mesh-{shift_m:g}.yaml")
    out.write_text("\n".join(lines) + "\n")
    return out


def test_depth_and_meshes_correct_mis_measured_markers(rendered: Rendered, tmp_path: Path) -> None:
    """Markers glued 4 mm off where markers.yaml says: the poses are 4 mm off, and ICP of the
    depth images onto the meshes brings them back to within a millimetre."""
    r = rendered.render
    camera = load_camera(r.camera_file)
    layout = load_markers(with_meshes(r.markers_file, 0.004))
    assert layout.objects[1].mesh is not None
    assert np.allclose(layout.objects[1].object.size, 0.04)  # read from the mesh
    plain, refined = tmp_path / "plain.mcap", tmp_path / "icp.mcap"
    capture_aruco(r.folder / "frames", camera, layout, plain)
    capture_aruco(r.folder / "frames", camera, layout, refined, depth=r.folder / "depth")
    before = accuracy(read_log(plain), r)
    after = accuracy(read_log(refined), r)
    assert np.mean(before.errors[:, 0]) > 3.0
    assert np.mean(after.errors[:, 0]) < 1.0
    assert after.within(5.0, 3.0) >= 0.95


def test_the_log_layout_camera_static_objects_relative_images(
    rendered: Rendered, tmp_path: Path
) -> None:
    r = rendered.render
    out = tmp_path / "images.mcap"
    summary = capture_aruco(
        r.folder / "frames",
        load_camera(r.camera_file),
        load_markers(r.markers_file),
        out,
        images=True,
    )
    assert summary.images == len(r.frames)
    assert summary.camera_source.startswith("world markers")
    true_eye = np.asarray(r.camera.eye)
    assert np.linalg.norm(np.asarray(summary.camera_in_world[0]) - true_eye) < 0.005
    with out.open("rb") as stream:
        reader = make_reader(stream)
        counts: dict[str, int] = {}
        for _, channel, message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == IMAGE_TOPIC and counts[channel.topic] == 1:
                image = _decode_image(message.data)
                assert image.shape == (r.camera.height, r.camera.width, 3)
    assert counts[IMAGE_TOPIC] == len(r.frames)
    assert counts[CALIBRATION_TOPIC] == 1
    assert counts[TF_STATIC_TOPIC] == 2  # the camera and the table
    assert counts[TF_TOPIC] == len(r.frames)
    log = read_log(out)  # the images do not disturb the reader
    assert {"camera", "table", "block0", "block1", "block2"} <= set(log.frames)


def _decode_image(data: bytes) -> np.ndarray:
    from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage

    message = CompressedImage()
    message.ParseFromString(data)
    assert message.format == "jpeg" and message.frame_id == "camera"
    return cv2.imdecode(np.frombuffer(message.data, np.uint8), cv2.IMREAD_COLOR)


def test_a_video_captures_like_its_frames(
    rendered: Rendered, captured: Path, tmp_path: Path
) -> None:
    r = rendered.render
    video = tmp_path / "demo.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"FFV1"), 5.0, (640, 480))
    for frame in r.frames:
        writer.write(cv2.imread(str(frame)))
    writer.release()
    out = tmp_path / "video.mcap"
    summary = capture_aruco(video, load_camera(r.camera_file), load_markers(r.markers_file), out)
    assert summary.frames == len(r.frames)
    from_video, from_frames = read_log(out).poses, read_log(captured).poses
    block = from_video.filter(from_video["frame"] == "block0")
    reference = from_frames.filter(from_frames["frame"] == "block0")
    assert block.height == reference.height
    assert np.allclose(block["x"].to_numpy(), reference["x"].to_numpy(), atol=1e-9)
    assert block["t_ns"][1] == 200_000_000  # 5 frames a second, from the video's rate


def test_unseen_objects_are_left_out_and_unknown_ids_counted(
    rendered: Rendered, tmp_path: Path
) -> None:
    """block1 loses its markers from markers.yaml: its ids are unknown (counted), it is never
    seen (warned), and no pose of it is invented."""
    r = rendered.render
    layout = load_markers(r.markers_file)
    stripped = tuple(
        SceneEntry(o.object, (), o.mesh, o.pose or ((0.0, 0.0, -1.0), (0.0, 0.0, 0.0, 1.0)))
        if o.name == "block1"
        else o
        for o in layout.objects
    )
    partial = replace(layout, objects=stripped, source="partial")
    out = tmp_path / "partial.mcap"
    summary = capture_aruco(r.folder / "frames", load_camera(r.camera_file), partial, out)
    lost = {m.id for m in layout.objects[2].markers}
    assert layout.objects[2].name == "block1"
    assert set(summary.unknown_ids) <= lost and summary.unknown_ids
    assert any("not in partial" in w for w in summary.warnings)
    assert "block1" not in summary.seen


def test_an_object_never_seen_is_a_counted_warning(rendered: Rendered, tmp_path: Path) -> None:
    r = rendered.render
    layout = load_markers(r.markers_file)
    hidden = tuple(
        SceneEntry(
            o.object,
            tuple(type(m)(m.id + 30, m.size, m.pose) for m in o.markers),  # ids not in the video
            o.mesh,
            o.pose,
        )
        if o.name == "block0"
        else o
        for o in layout.objects
    )
    summary = capture_aruco(
        r.folder / "frames",
        load_camera(r.camera_file),
        replace(layout, objects=hidden, source="hidden"),
        tmp_path / "hidden.mcap",
    )
    assert "block0" not in summary.seen
    assert any("never seen" in w and "block0" in w for w in summary.warnings)
    assert "block0" not in read_log(tmp_path / "hidden.mcap").frames


def test_no_world_marker_is_an_error_and_writes_nothing(rendered: Rendered, tmp_path: Path) -> None:
    r = rendered.render
    layout = load_markers(r.markers_file)
    no_world = replace(layout, world=(), source="no-world")
    out = tmp_path / "x.mcap"
    with pytest.raises(IngestError, match="world frame is never seen"):
        capture_aruco(r.folder / "frames", load_camera(r.camera_file), no_world, out)
    assert not out.exists() and not list(tmp_path.iterdir())
    # with the camera's pose given, the same layout captures
    known = load_camera(r.camera_file)
    from dominfer.ingest.capture.rigid import matrix_to_pose

    placed = Camera(
        known.matrix,
        known.distortion,
        known.width,
        known.height,
        matrix_to_pose(r.camera.world_from_camera()),
    )
    summary = capture_aruco(r.folder / "frames", placed, no_world, out)
    assert summary.camera_source == "camera file" and out.exists()


def test_bad_sources_are_clear_errors(rendered: Rendered, tmp_path: Path) -> None:
    r = rendered.render
    camera, layout = load_camera(r.camera_file), load_markers(r.markers_file)
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"this is not a video")
    with pytest.raises(IngestError, match="not a video OpenCV can read"):
        capture_aruco(junk, camera, layout, tmp_path / "a.mcap")
    with pytest.raises(IngestError, match="no such video"):
        capture_aruco(tmp_path / "missing.mp4", camera, layout, tmp_path / "a.mcap")
    small = Camera(camera.matrix, camera.distortion, 320, 240)
    with pytest.raises(IngestError, match="calibrated for 320×240"):
        capture_aruco(r.folder / "frames", small, layout, tmp_path / "a.mcap")
    assert not (tmp_path / "a.mcap").exists()


def test_refine_edges_finds_the_true_corners_of_an_antialiased_square() -> None:
    scale = 8  # draw large, shrink with area averaging: a camera's pixels
    corners = np.array([[20.3, 10.6], [52.8, 14.1], [49.2, 46.7], [16.9, 43.2]])
    big = np.full((64 * scale, 64 * scale), 255, np.uint8)
    cv2.fillPoly(big, [np.round((corners + 0.5) * scale - 0.5).astype(np.int32)], 0)
    small = cv2.resize(big, (64, 64), interpolation=cv2.INTER_AREA)
    rough = corners + np.array([[0.6, 0.6], [-0.6, 0.6], [-0.6, -0.6], [0.6, -0.6]])
    refined = refine_edges(small, rough)
    assert np.abs(refined - corners).max() < 0.15
    assert np.abs(rough - corners).max() > 0.5


def test_jitter_filter_averages_small_moves_and_follows_large_ones() -> None:
    flt = JitterFilter(ArucoConfig(filter_position_m=0.003, filter_alpha=0.5))
    base = np.eye(4)
    rng = np.random.default_rng(0)
    raw, out = [], []
    for i in range(200):
        pose = base.copy()
        pose[:3, 3] = rng.normal(0, 0.0005, 3)
        raw.append(pose[:3, 3])
        out.append(flt(i, pose)[:3, 3])
    assert np.std(out) < 0.75 * np.std(raw)
    moved = base.copy()
    moved[0, 3] = 0.05
    assert np.allclose(flt(200, moved), moved)  # a real move: no lag
    assert np.allclose(flt(205, base), base)  # after a gap: restarts

"""Ingest end to end on simulated demos: every format, camera frames, tracker noise, outputs."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from dominfer.ingest import IngestConfig, ingest, read_log, write_outputs
from dominfer.ingest.atoms.series import SeriesConfig
from dominfer.ingest.atoms.trajectory import LogicalTrajectory
from dominfer.ingest.pipeline import OUTPUT_FILES
from dominfer.log_format import PropertySample
from dominfer.logic.tasks import task
from dominfer.rollout.demonstrator import DemoConfig, DemoResult, record_demo
from tests.ingest.conftest import LogWriter

CAMERA = ((0.2, -0.5, 0.8), (0.3826834, 0.0, 0.0, 0.9238795))  # 45° about x, above the table


def _invert(pos: tuple[float, ...], quat: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    x, y, z, w = quat
    inv_q = np.array([-x, -y, -z, w])
    return -_rotate(inv_q, np.array(pos)), inv_q


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    u, w = q[:3], q[3]
    return np.asarray(2 * np.dot(u, v) * u + (w * w - np.dot(u, u)) * v + 2 * w * np.cross(u, v))


def _multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def rewrite(source: Path, target: Path, fmt: str, *, camera: bool = False) -> Path:
    """The log at ``source`` written again in ``fmt``, poses relative to a camera if asked."""
    log = read_log(source)
    inv_pos, inv_quat = _invert(*CAMERA)
    with LogWriter(target, fmt, scene=log.scene) as w:  # type: ignore[arg-type]
        if camera:
            w.transforms("/tf_static", log.start_ns, [("world", "camera", *CAMERA)])
        for (t,), rows in log.poses.sort("t_ns").group_by(["t_ns"], maintain_order=True):
            items = []
            for r in rows.iter_rows(named=True):
                pos = np.array([r["x"], r["y"], r["z"]])
                quat = np.array([r["qx"], r["qy"], r["qz"], r["qw"]])
                parent = "world"
                if camera:  # camera-from-object = inverse(world-from-camera) · world-from-object
                    pos = _rotate(inv_quat, pos) + inv_pos
                    quat = _multiply(inv_quat, quat)
                    parent = "camera"
                items.append((parent, r["frame"], tuple(pos), tuple(quat)))
            w.transforms("/tf", int(t), items)  # type: ignore[arg-type]
        if fmt != "ros2":
            by_time: dict[int, dict[str, dict[str, float]]] = {}
            for r in log.properties.iter_rows(named=True):
                by_time.setdefault(r["t_ns"], {}).setdefault(r["object"], {})[r["property"]] = r[
                    "value"
                ]
            for t in sorted(by_time):
                w.properties(PropertySample(t, by_time[t]))
            for label in log.actions:
                w.action(label)
    return target


def same_steps(a: LogicalTrajectory, b: LogicalTrajectory, predicates: frozenset[str]) -> None:
    assert a.actions == b.actions
    for x, y in zip(a.steps, b.steps, strict=True):
        assert {p for p in x.pre if p.predicate in predicates} == {
            p for p in y.pre if p.predicate in predicates
        }, x.action
        assert {p for p in x.post if p.predicate in predicates} == {
            p for p in y.post if p.predicate in predicates
        }, x.action


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Iterator[DemoResult]:
    yield record_demo("stacking", 3, 0, tmp_path_factory.mktemp("demo") / "stacking.mcap")


def test_a_labelled_demo_ingests_to_the_executed_trajectory(demo: DemoResult) -> None:
    result = ingest(demo.path)
    assert result.method == "labels"
    assert result.trajectory.actions == tuple(t.action for t in demo.transitions)
    for step, truth in zip(result.trajectory.steps, demo.transitions, strict=True):
        assert step.pre == truth.pre
        assert step.post == truth.post
    assert result.trajectory.final_state == demo.final_state


@pytest.mark.parametrize("fmt", ["json", "protobuf"])
def test_json_and_protobuf_copies_ingest_to_the_same_trajectory(
    demo: DemoResult, fmt: str, tmp_path: Path
) -> None:
    copy = rewrite(demo.path, tmp_path / f"{fmt}.mcap", fmt)
    original, again = ingest(demo.path).trajectory, ingest(copy).trajectory
    assert again.steps == original.steps
    assert again.final_state == original.final_state


def test_a_ros2_bag_of_the_same_demo_ingests_to_the_same_actions(
    demo: DemoResult, tmp_path: Path
) -> None:
    """A ROS 2 bag carries poses only (TFMessage): no labels, no gripper width, no properties.
    Segmented from the data it still gives the executed actions."""
    bag = rewrite(demo.path, tmp_path / "ros2.mcap", "ros2")
    result = ingest(bag)
    assert not result.log.labelled
    assert result.trajectory.actions == tuple(t.action for t in demo.transitions)


def test_camera_relative_noisy_lossy_copy_ingests_to_the_same_trajectory(
    tmp_path: Path,
) -> None:
    clean = record_demo("hanoi", 3, 0, tmp_path / "clean.mcap")
    noisy = record_demo(
        "hanoi",
        3,
        0,
        tmp_path / "noisy.mcap",
        DemoConfig(pose_noise_m=0.003, pose_noise_deg=3.0, drop_rate=0.1),
    )
    camera = rewrite(noisy.path, tmp_path / "camera.mcap", "protobuf", camera=True)
    assert "camera" in read_log(camera).frames
    relevant = task("hanoi").reference_domain().predicate_names
    truth = ingest(clean.path).trajectory
    same_steps(truth, ingest(camera).trajectory, relevant)


def test_camera_chain_puts_objects_back_in_the_world_frame(
    demo: DemoResult, tmp_path: Path
) -> None:
    camera = rewrite(demo.path, tmp_path / "camera.mcap", "protobuf", camera=True)
    world = read_log(demo.path).poses.filter(pl.col("frame") == "block0")
    via_camera = read_log(camera).poses.filter(pl.col("frame") == "block0")
    assert world.height == via_camera.height
    for col in ("x", "y", "z"):
        assert np.allclose(world[col].to_numpy(), via_camera[col].to_numpy(), atol=1e-9)
    assert not math.isclose(float(CAMERA[0][2]), 0.0)


def test_outputs_are_written_and_read_back(demo: DemoResult, tmp_path: Path) -> None:
    result = ingest(demo.path)
    written = write_outputs(result, tmp_path / "out")
    assert tuple(p.name for p in written) == OUTPUT_FILES
    poses = pl.read_parquet(written[0])
    assert poses.equals(result.log.poses)
    atoms = pl.read_parquet(written[1])
    assert atoms.equals(result.series.intervals())
    back = LogicalTrajectory.from_json(written[2].read_text())
    assert back == result.trajectory
    stacked = atoms.filter(pl.col("predicate") == "on")
    assert stacked.height >= 2  # the two stack actions each made an on(...) interval


def test_ignore_labels_segments_a_labelled_log(demo: DemoResult) -> None:
    result = ingest(demo.path, IngestConfig(ignore_labels=True))
    assert result.method == "segmented"
    assert result.trajectory.actions == tuple(t.action for t in demo.transitions)


def _contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("shared", [False, True], ids=["own folder", "shared folder"])
def test_a_failure_mid_write_leaves_the_previous_outputs_untouched(
    demo: DemoResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, shared: bool
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    if shared:
        (out / "notes.txt").write_text("mine")
    write_outputs(ingest(demo.path), out)
    before = _contents(out)
    other = ingest(demo.path, IngestConfig(series=SeriesConfig(rate_hz=10.0)))
    assert other.series.intervals().height > 0

    def disk_full(self: LogicalTrajectory) -> str:
        raise OSError(28, "No space left on device")

    with monkeypatch.context() as patch:
        patch.setattr(LogicalTrajectory, "to_json", disk_full)
        with pytest.raises(OSError, match="No space left"):
            write_outputs(other, out)
    # the parquet files of the new run were written before trajectory.json failed; none shows
    assert _contents(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder left
    write_outputs(other, out)
    after = _contents(out)
    assert after.keys() == before.keys()
    assert after["atoms.parquet"] != before["atoms.parquet"]
    assert pl.read_parquet(out / "atoms.parquet").equals(other.series.intervals())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    if shared:
        assert (out / "notes.txt").read_text() == "mine"

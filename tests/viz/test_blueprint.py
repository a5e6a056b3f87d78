from __future__ import annotations

from pathlib import Path

from dominfer.viz.blueprint import log_blueprint, overlay_blueprint
from dominfer.viz.recording import recording_file
from dominfer.viz.recording_ids import RecordingIds


def _blueprint_text(path: Path) -> str:
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    [store] = reader.blueprints()
    parts = []
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        for i, name in enumerate(batch.schema.names):
            if ":" in name:  # components, not the row ids and times
                parts.append(str(batch.column(i).to_pylist()))
    return "\n".join(parts)


def test_the_log_blueprint_has_a_view_per_predicate(tmp_path: Path) -> None:
    out = tmp_path / "a.rrd"
    with recording_file(out, RecordingIds("app", "rec"), log_blueprint(["on", "holding"])):
        pass
    text = _blueprint_text(out)
    for origin in ("/world", "/action_segments", "/predicates/on", "/predicates/holding"):
        assert f"'{origin}'" in text
    assert "message_log_time" in text


def test_the_overlay_blueprint_adds_inference_and_validation_views(tmp_path: Path) -> None:
    out = tmp_path / "b.rrd"
    with recording_file(out, RecordingIds("app", "rec"), overlay_blueprint(None, 2)):
        pass
    text = _blueprint_text(out)
    origins = ["/world", "/predicates", "/inference/domain", "/validation/1/world"]
    origins += [f"/inference/scene_graphs/{g}" for g in ("initial", "goal", "state", "atoms")]
    for origin in origins:
        assert f"'{origin}'" in text
    assert "/validation/2/world" not in text

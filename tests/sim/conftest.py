"""Helpers for the simulator's tests: read a recorded log back into what the classifiers see."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from dominfer.log_format import (
    ACTIONS_TOPIC,
    GRIPPER_FRAME,
    GRIPPER_WIDTH,
    PROPERTIES_TOPIC,
    SCENE_METADATA,
    TF_TOPIC,
    ActionLabel,
    PropertySample,
    SceneInfo,
    decode_frame_transforms,
)
from dominfer.logic.scene import ObjectState, SceneArrays


@dataclass
class Log:
    """What a recorded demo holds, read back with the mcap library (not with dominfer's ingest)."""

    scene: SceneInfo
    poses: dict[str, list[tuple[int, tuple[float, ...], tuple[float, ...]]]] = field(
        default_factory=dict
    )
    properties: list[PropertySample] = field(default_factory=list)
    actions: list[ActionLabel] = field(default_factory=list)
    links: dict[str, list[tuple[int, tuple[float, ...], tuple[float, ...]]]] = field(
        default_factory=dict
    )  # the arm's, each in its parent link's frame
    tf_messages: int = 0  # those of the objects and the gripper
    channels: set[str] = field(default_factory=set)

    def final_scene(self) -> SceneArrays:
        """The last recorded pose of every object and the last property values, as one step."""
        last_props = self.properties[-1].values
        objects: dict[str, ObjectState] = {}
        for obj in self.scene.objects:
            _, pos, quat = self.poses[obj.name][-1]
            objects[obj.name] = {
                "type": obj.type,
                "size": obj.size,
                "position": pos,
                "quaternion": quat,
                "properties": dict(last_props.get(obj.name, {})),
            }
        _, gpos, gquat = self.poses[GRIPPER_FRAME][-1]
        return SceneArrays.from_objects(
            objects,
            gripper_position=gpos,
            gripper_quaternion=gquat,
            gripper_width=last_props[GRIPPER_FRAME][GRIPPER_WIDTH],
        )


def read_log(path: Path) -> Log:
    """Decode every message of a dominfer MCAP log."""
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        log = Log(SceneInfo.from_metadata(metadata[SCENE_METADATA]))
        summary = reader.get_summary()
        assert summary is not None
        log.channels = {c.topic for c in summary.channels.values()}
        tracked = {*log.scene.names, GRIPPER_FRAME}
        for _, _, _, decoded in reader.iter_decoded_messages(topics=[TF_TOPIC]):
            transforms = decode_frame_transforms(decoded)
            log.tf_messages += any(t.child in tracked for t in transforms)  # not the arm's links
            for t in transforms:
                poses = log.poses if t.child in tracked else log.links
                poses.setdefault(t.child, []).append((t.t_ns, *t.pose))
        for _, channel, message in reader.iter_messages(topics=[PROPERTIES_TOPIC, ACTIONS_TOPIC]):
            if channel.topic == PROPERTIES_TOPIC:
                log.properties.append(PropertySample.from_json(message.data))
            else:
                log.actions.append(ActionLabel.from_json(message.data))
    return log


def scene_json(log: Log) -> str:
    """The scene metadata as sorted JSON, to compare logs."""
    return json.dumps(log.scene.to_metadata(), sort_keys=True)

"""Where validation problems come from: the simulator's setting, the demonstrations' own
(their table, their objects' sizes), or files; ``infer`` says which."""

from __future__ import annotations

import pytest

from dominfer.errors import InferenceError
from dominfer.inference.pipeline import InferConfig, infer
from dominfer.inference.validation import (
    sample_validation,
    setting_differences,
    setting_from_scenes,
)
from dominfer.ingest import IngestConfig, IngestResult, ingest
from dominfer.ingest.scene.scene_file import read_scene, reader_config
from dominfer.log_format import SceneInfo, SceneObject
from dominfer.logic.layout import DEFAULT_SETTING, ProblemSetting
from dominfer.logic.object_models import Tabletop
from dominfer.rollout.human import place_objects, record_human_demo

CUBE = (0.05, 0.05, 0.05)
TABLE = (0.6, 0.8, 0.04)


@pytest.fixture(scope="module")
def own_setup(tmp_path_factory: pytest.TempPathFactory) -> IngestResult:
    """A person stacking three 5 cm cubes on a 0.6 × 0.8 m table (a ROS 2 bag and its scene):
    not the simulator's 4 cm cubes on its 0.9 × 1.2 m table."""
    setting = ProblemSetting(Tabletop.before_arm(TABLE), {"block": (CUBE,)})
    folder = tmp_path_factory.mktemp("own-setup")
    placements = place_objects("stacking", 3, 0, setting)
    demo = record_human_demo(
        "stacking", 3, 0, folder / "demo.mcap", placements=placements, format="ros2"
    )
    config = IngestConfig(reader=reader_config(read_scene(demo.scene_file)))
    return ingest(demo.path, config)


def test_the_scene_s_setting_is_its_table_and_sizes() -> None:
    scene = SceneInfo(
        (
            SceneObject("t", "table", TABLE, fixture=True),
            SceneObject("a", "block", CUBE),
            SceneObject("b", "block", (0.0502, 0.05, 0.05)),  # the same within 1 mm
            SceneObject("c", "block", (0.03, 0.03, 0.03)),
        )
    )
    setting = setting_from_scenes([scene])
    assert setting.tabletop == Tabletop.before_arm(TABLE)
    assert dict(setting.sizes) == {"block": (CUBE, (0.03, 0.03, 0.03))}
    assert setting_from_scenes([SceneInfo((SceneObject("a", "block", CUBE),))]).tabletop == (
        DEFAULT_SETTING.tabletop
    )  # no table: the simulator's
    sampled = sample_validation("stacking", 2, (3,), 1000)
    said = setting_differences(setting, sampled)
    assert said == (
        "the table is 0.6 × 0.8 m in the scene, 0.9 × 1.2 m here",
        "block: 0.05 × 0.05 × 0.05, 0.03 × 0.03 × 0.03 m in the scene, 0.04 × 0.04 × 0.04 m here",
    )
    assert setting_differences(setting, sample_validation("stacking", 2, (3,), 1000, setting)) == ()


def test_infer_samples_in_the_scene_s_setting_and_the_domain_solves_those_problems(
    own_setup: IngestResult,
) -> None:
    told = []
    config = InferConfig(prior="uniform", validation=2, validation_from_scene=True)
    result = infer([own_setup], config, on_validation=told.append)
    assert result.success, result.report
    assert {"pick", "stack"} <= result.domain.action_names
    for problem in result.problems:
        table = next(o for o in problem.objects if o.type == "table")
        assert table.size == TABLE
        assert {o.size for o in problem.objects if o.type == "block"} == {CUBE}
    (source,) = told
    assert source == result.validation and source.kind == "scene"
    assert source.describe().startswith(
        "2 validation problems sampled by stacking's sampler in the demonstrations' setting: "
        "a 0.60 × 0.80 m table; block 0.05 × 0.05 × 0.05 m"
    )
    assert source.differences == ()


def test_infer_says_when_the_simulator_s_problems_are_not_the_user_s_setup(
    own_setup: IngestResult,
) -> None:
    from dominfer.inference.pipeline import _validation

    problems, source = _validation(InferConfig(validation=2), "stacking", [own_setup])
    assert {o.size for p in problems for o in p.objects if o.type == "block"} == {(0.04,) * 3}
    said = source.describe()
    assert "in the simulator's setting (a 0.90 × 1.20 m table" in said
    assert "the demonstrations' scene differs (the table is 0.6 × 0.8 m in the scene" in said
    assert "--validation-from-scene" in said and "--problem FILE" in said
    with pytest.raises(InferenceError, match="not both"):
        InferConfig(problems=problems, validation_from_scene=True)

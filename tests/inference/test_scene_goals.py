"""Goals read off goal scenes: with the invented predicates a domain has, only where the
vocabulary cannot state the problem's own goal."""

from __future__ import annotations

from dominfer.inference.scene_goals import SceneGoals, goal_scenes
from dominfer.logic.atoms import Atom
from dominfer.logic.domain import Domain
from dominfer.logic.scene import SceneArrays
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary

from .conftest import without
from .test_grammar import ON_LIKE


def stacked(problem: TaskProblem) -> SceneArrays:
    """``problem``'s initial scene with its goal tower built where the bottom block stands."""
    ((top, bottom),) = [a.objects for a in problem.goal]
    lower = problem.object(bottom)
    objects = {}
    for o in problem.objects:
        position = o.position
        if o.name == top:
            position = (lower.position[0], lower.position[1], lower.position[2] + 0.041)
        objects[o.name] = {"type": o.type, "size": o.size, "position": position}
    return SceneArrays.from_objects(objects)  # type: ignore[arg-type]


def with_invented(domain: Domain) -> Domain:
    """``domain`` with the invented predicate declared too."""
    return Domain(
        domain.name, domain.types, (*domain.predicates, ON_LIKE.predicate()), domain.actions
    )


def test_a_goal_the_vocabulary_cannot_state_is_read_off_the_goal_scene() -> None:
    problem = sample_problem("stacking", 2, 1000)
    ((top, bottom),) = [a.objects for a in problem.goal]
    vocab = without("on")
    invented = Vocabulary(vocab.types, (ON_LIKE.spec(),), ())
    goals = SceneGoals.read(
        [problem], goal_scenes([(problem.name, stacked(problem))]), vocab, invented
    )
    with_it = with_invented(task("stacking").reference_domain())
    assert goals(with_it, problem) == {Atom(ON_LIKE.name, (top, bottom))}
    assert goals.predicates(problem) == {ON_LIKE.name}
    # a domain without the invented predicate cannot state it: the problem keeps its own goal
    assert goals(task("stacking").reference_domain(), problem) == problem.goal


def test_a_goal_the_vocabulary_states_stays_as_it_is() -> None:
    problem = sample_problem("stacking", 2, 1000)
    invented = Vocabulary(Vocabulary.default().types, (ON_LIKE.spec(),), ())
    goals = SceneGoals.read(
        [problem], {problem.name: stacked(problem)}, Vocabulary.default(), invented
    )
    domain = with_invented(task("stacking").reference_domain())
    assert goals(domain, problem) == problem.goal


def test_a_longer_scene_gives_its_last_step() -> None:
    problem = sample_problem("stacking", 2, 1000)
    scene = SceneArrays.concat([problem.scene(), stacked(problem)])
    (last,) = goal_scenes([("p", scene)]).values()
    assert last.num_steps == 1 and (last.positions[0] == scene.positions[-1]).all()

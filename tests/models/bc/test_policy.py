from __future__ import annotations

import torch
from torch_geometric.data import Batch

from dominfer.logic.action import GroundAction
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc import BCPolicy, Variant
from dominfer.models.bc.features import GraphLayout
from tests.models.bc.test_features import decision_of


def test_an_untrained_policy_still_picks_type_respecting_distinct_arguments(
    vocabulary: Vocabulary,
) -> None:
    decision = decision_of("painting", 3, 0, vocabulary)
    types = dict(decision.objects)
    for seed in range(8):
        torch.manual_seed(seed)
        policy = BCPolicy.create(GraphLayout.of(Variant.HYBRID, vocabulary), vocabulary, "painting")
        action, log_prob = policy.choose(decision)
        assert policy.act(decision) == action
        signature = vocabulary.action(action.name)
        assert len(action.objects) == len(signature.parameters)
        assert len(set(action.objects)) == len(action.objects)
        for name, parameter in zip(action.objects, signature.parameters, strict=True):
            assert vocabulary.types.is_subtype(types[name], parameter.type)
        assert log_prob <= 0.0


def test_training_steps_fit_one_demonstrated_action(vocabulary: Vocabulary) -> None:
    """A few gradient steps on one pair make the policy choose exactly that ground action."""
    torch.manual_seed(0)
    decision = decision_of("painting", 3, 0, vocabulary)
    target = GroundAction("draw", ("pen", "paper1"))
    policy = BCPolicy.create(GraphLayout.of(Variant.LOGICAL, vocabulary), vocabulary, "painting")
    batch = Batch.from_data_list([policy.graph(decision, target)])
    optimiser = torch.optim.Adam(policy.net.parameters(), lr=1e-2)
    first = float(policy.loss(batch).detach())
    for _ in range(60):
        optimiser.zero_grad()
        loss = policy.loss(batch)
        loss.backward()  # type: ignore[no-untyped-call]
        optimiser.step()
    assert float(policy.loss(batch).detach()) < first / 10
    assert policy.act(decision) == target

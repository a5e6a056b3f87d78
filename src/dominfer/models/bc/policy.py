"""A behaviour-cloning policy: the network with its layout, its loss and its decoding.

:class:`BCPolicy` holds a :class:`~dominfer.models.bc.network.PolicyNet`, the
:class:`~dominfer.models.bc.features.GraphLayout` its inputs follow, the vocabulary and the task
it was trained for. ``policy.act(decision)`` gives the highest-scoring type-respecting ground
action (so a policy runs closed-loop with :func:`dominfer.rollout.policy_run.run_policy`),
``policy.choose(decision)`` the same with its log-probability; ``policy.loss(batch)`` the
training loss; ``policy.decode(batch)`` the chosen action of every graph of a batch.

Decoding scores every action the scene can ground: for each, the arguments are chosen in order,
each the best node of a fitting type not chosen before (greedy, given the earlier ones), and the
action's score is ``log p(a) + Σ_k log p(arg_k | a, arg_<k)``; the best-scoring action wins.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch_geometric.data import Batch, Data
from torch_geometric.utils import to_dense_batch

from dominfer.errors import ModelError
from dominfer.logic.action import GroundAction
from dominfer.logic.decision import Decision
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc.features import GraphLayout, policy_graph
from dominfer.models.bc.network import NetConfig, PolicyNet
from dominfer.models.scene_encoder import EncoderConfig

_MASKED = -1e9  # the score of a choice the types rule out (finite: no NaN in log_softmax)


@dataclass(frozen=True)
class Choice:
    """The decoded action of one graph: action index, argument node indices, joint log-prob."""

    action: int
    args: tuple[int, ...]
    log_prob: float


class BCPolicy:
    """A trained or untrained policy of one task, variant and vocabulary (module docstring)."""

    def __init__(
        self, net: PolicyNet, layout: GraphLayout, vocabulary: Vocabulary, task: str
    ) -> None:
        self.net = net
        self.layout = layout
        self.vocabulary = vocabulary
        self.task = task

    @classmethod
    def create(
        cls,
        layout: GraphLayout,
        vocabulary: Vocabulary,
        task: str,
        *,
        hidden: int = 64,
        heads: int = 4,
        layers: int = 3,
        dropout: float = 0.0,
    ) -> BCPolicy:
        """A freshly initialised policy (seed torch first for a deterministic one)."""
        config = NetConfig(
            layout.node_dim,
            layout.edge_dim,
            layout.num_actions,
            layout.max_arity,
            EncoderConfig(hidden=hidden, layers=layers, heads=heads, dropout=dropout),
        )
        return cls(PolicyNet(config), layout, vocabulary, task)

    @property
    def continuous(self) -> bool:
        """True when the policy reads the continuous state (the continuous and hybrid variants)."""
        return self.layout.variant.continuous

    # --- graphs ------------------------------------------------------------------------------

    def graph(self, decision: Decision, action: GroundAction | None = None) -> Data:
        """The policy graph of ``decision``; with ``action``, the training targets too."""
        return training_graph(self.layout, self.vocabulary, decision, action)

    # --- training ------------------------------------------------------------------------------

    def loss(self, batch: Batch) -> torch.Tensor:
        """Mean cross-entropy of the demonstrated action's name and of each of its arguments."""
        h, g = self.net.encode(batch.x, batch.edge_index, batch.edge_attr, batch.batch)
        logits = self.net.action_logits(g).masked_fill(~batch.action_mask, _MASKED)
        loss = torch.nn.functional.cross_entropy(logits, batch.y_action)
        h_dense, valid = to_dense_batch(h, batch.batch)
        masks = self._arg_masks(batch, valid)  # [B, N, A, K]
        rows = torch.arange(len(batch.y_action))
        context = torch.zeros_like(g)
        taken = torch.zeros_like(valid)
        for k in range(self.layout.max_arity):
            target = batch.y_args[:, k]
            has = target >= 0
            if not has.any():
                break
            scores = self.net.pointer_logits(
                k, h_dense, g, batch.y_action[:, None], context[:, None, :]
            )[:, 0, :]
            allowed = masks[rows, :, batch.y_action, k] & ~taken
            scores = scores.masked_fill(~allowed, _MASKED)
            loss = loss + torch.nn.functional.cross_entropy(scores[has], target[has])
            safe = target.clamp(min=0)
            picked = h_dense[rows, safe] * has[:, None]
            context = context + picked
            taken = taken.clone()
            taken[rows[has], safe[has]] = True
        return loss

    def _arg_masks(self, batch: Batch, valid: torch.Tensor) -> torch.Tensor:
        dense, _ = to_dense_batch(batch.arg_mask, batch.batch, fill_value=False)
        b, n, _ = dense.shape
        k = max(self.layout.max_arity, 1)
        masks: torch.Tensor = dense.reshape(b, n, self.layout.num_actions, k)
        return masks & valid[:, :, None, None]

    # --- decoding ------------------------------------------------------------------------------

    @torch.no_grad()
    def decode(self, batch: Batch) -> list[Choice]:
        """The best type-respecting action of every graph of ``batch`` (module docstring)."""
        h, g = self.net.encode(batch.x, batch.edge_index, batch.edge_attr, batch.batch)
        logp = torch.log_softmax(
            self.net.action_logits(g).masked_fill(~batch.action_mask, _MASKED), dim=1
        )
        h_dense, valid = to_dense_batch(h, batch.batch)
        masks = self._arg_masks(batch, valid)  # [B, N, A, K]
        b, n = valid.shape
        a_count = self.layout.num_actions
        actions = torch.arange(a_count).expand(b, a_count)
        arity = torch.tensor(self.layout.arities)
        joint = logp.clone()
        feasible = batch.action_mask.clone()
        context = torch.zeros((b, a_count, g.shape[1]))
        taken = torch.zeros((b, a_count, n), dtype=torch.bool)
        chosen = torch.full((b, a_count, max(self.layout.max_arity, 1)), -1, dtype=torch.long)
        for k in range(self.layout.max_arity):
            active = (arity > k)[None, :].expand(b, a_count)  # [B, A]
            scores = self.net.pointer_logits(k, h_dense, g, actions, context)  # [B, A, N]
            allowed = masks[:, :, :, k].permute(0, 2, 1) & ~taken  # [B, A, N]
            scores = torch.log_softmax(scores.masked_fill(~allowed, _MASKED), dim=2)
            best, index = scores.max(dim=2)
            possible = allowed.any(dim=2)
            feasible &= possible | ~active
            joint = joint + torch.where(active, best, torch.zeros_like(best))
            chosen[:, :, k] = torch.where(active, index, torch.full_like(index, -1))
            picked = torch.gather(
                h_dense, 1, index.reshape(b, a_count, 1).expand(-1, -1, h_dense.shape[2])
            )
            context = context + picked * active[:, :, None]
            taken = taken | (torch.nn.functional.one_hot(index, n).bool() & active[:, :, None])
        joint = joint.masked_fill(~feasible, float("-inf"))
        out = []
        for i in range(b):
            if not bool(feasible[i].any()):
                raise ModelError("no action of the vocabulary fits the scene's object types")
            a = int(joint[i].argmax())
            args = tuple(int(x) for x in chosen[i, a, : self.layout.arities[a]])
            out.append(Choice(a, args, float(joint[i, a])))
        return out

    def act(self, decision: Decision) -> GroundAction:
        """The best type-respecting ground action for ``decision``."""
        return self.choose(decision)[0]

    def choose(self, decision: Decision) -> tuple[GroundAction, float]:
        """The best type-respecting ground action for ``decision``, with its log-probability."""
        self.net.eval()
        choice = self.decode(Batch.from_data_list([self.graph(decision)]))[0]
        names = tuple(name for name, _ in decision.objects)
        action = GroundAction(
            self.layout.logic.actions[choice.action], tuple(names[i] for i in choice.args)
        )
        return action, choice.log_prob


def training_graph(
    layout: GraphLayout,
    vocabulary: Vocabulary,
    decision: Decision,
    action: GroundAction | None = None,
) -> Data:
    """The policy graph of ``decision`` for ``layout``; with ``action``, the training targets
    ``y_action`` and ``y_args`` too (the graph needs no network: training builds its graphs
    before the network is initialised)."""
    target = None
    if action is not None:
        names = layout.logic.actions
        if action.name not in names:
            raise ModelError(
                f"action {action.name!r} is not in the vocabulary",
                hint=f"known actions: {', '.join(names)}",
            )
        index = names.index(action.name)
        if len(action.objects) != layout.arities[index]:
            raise ModelError(
                f"{action} has {len(action.objects)} arguments, expected {layout.arities[index]}"
            )
        order = {name: i for i, (name, _) in enumerate(decision.objects)}
        missing = [o for o in action.objects if o not in order]
        if missing:
            raise ModelError(f"{action} names objects {missing} that are not in the scene")
        target = (index, [order[o] for o in action.objects])
    return policy_graph(decision, layout, vocabulary, target)

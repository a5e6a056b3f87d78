"""Behaviour-cloning baselines: BC-logical, BC-continuous and BC-hybrid GAT policies.

The paper (Huang et al., "Automated Planning Domain Inference for Task and Motion Planning")
compares its planning success with three behaviour-cloning policies trained per task on the same
demonstrations. Each reads the current scene and the goal as one graph and gives the next action:
its name over the vocabulary's actions A, and its arguments as pointer scores over the scene's
objects, one head per argument position, restricted to objects of the parameter's type.

- :mod:`~dominfer.models.bc.features`: the three encodings of the scene (``Variant``), the
  policy graph;
- :mod:`~dominfer.models.bc.pairs`: state–action pairs of one task from a dataset;
- :mod:`~dominfer.models.bc.network`, :mod:`~dominfer.models.bc.policy`: the GAT network, its
  loss and its decoding (``BCPolicy.act``);
- :mod:`~dominfer.models.bc.train`: ``train_bc(root, ref, BCTrainConfig(...))``;
- :mod:`~dominfer.models.bc.checkpoint`: ``save_policy`` / ``load_policy`` (safetensors and
  config.json; another vocabulary's or task's checkpoint is refused).

A policy runs closed-loop in simulation with :func:`dominfer.rollout.policy_run.run_policy`
(``run_policy(policy, problem, RunConfig())``): running in the world is ``rollout``'s, models only
map a decision (:class:`dominfer.logic.decision.Decision`) to an action.
"""

from dominfer.models.bc.checkpoint import load_policy, save_policy
from dominfer.models.bc.features import Variant
from dominfer.models.bc.policy import BCPolicy
from dominfer.models.bc.train import BCTrainConfig, BCTrainResult, train_bc

__all__ = [
    "BCPolicy",
    "BCTrainConfig",
    "BCTrainResult",
    "Variant",
    "load_policy",
    "save_policy",
    "train_bc",
]

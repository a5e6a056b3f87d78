"""Running things in the simulated world and recording them.

Demonstrations: scripted ones, a task's reference domain run through the plan-and-execute loop and
recorded to MCAP (:mod:`~dominfer.rollout.demonstrator`), and generated human ones, the objects
moved by hand and seen by a pose tracker (:mod:`~dominfer.rollout.human`). Closed-loop runs of a
policy, anything that maps a decision to a ground action (:mod:`~dominfer.rollout.policy_run`).
"""

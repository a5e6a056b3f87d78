"""Scripted demonstrations: a task's reference domain run through the plan-and-execute loop in
simulation and recorded to MCAP (:mod:`~dominfer.rollout.demonstrator`)."""

"""Demonstrations made in simulation: scripted ones, a task's reference domain run through the
plan-and-execute loop and recorded to MCAP (:mod:`~dominfer.rollout.demonstrator`), and generated
human ones, the objects moved by hand and seen by a pose tracker (:mod:`~dominfer.rollout.human`).
"""

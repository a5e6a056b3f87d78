"""PyBullet worlds, tasks and skills (the motion planners).

- :mod:`~dominfer.logic.tasks`: the 12 tasks, ``sample_problem(task, n_objects, seed)`` and the
  hand-written reference domains (``sim/domains/*.pddl``, oracles for tests and the demonstrator).
- :mod:`~dominfer.sim.world`: a Franka Panda at a table with a problem's objects, in DIRECT mode.
- :mod:`~dominfer.sim.ik`, :mod:`~dominfer.sim.collision`, :mod:`~dominfer.sim.motion`: IK,
  collision checking and motion planning for the arm.
- :mod:`~dominfer.sim.skills`: one skill per action of the vocabulary, with typed failures.
- :mod:`~dominfer.sim.recorder`: a world recorded as MCAP.

The problems themselves are plain data in :mod:`dominfer.logic.task_problem`; the scripted
demonstrator that runs the plan-and-execute loop is :mod:`dominfer.rollout.demonstrator`.
"""

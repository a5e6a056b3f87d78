"""PyBullet worlds, tasks, skills (the motion planners) and the scripted demonstrator.

- :mod:`~dominfer.sim.tasks`: the 12 tasks, ``sample_problem(task, n_objects, seed)`` and the
  hand-written reference domains (``sim/domains/*.pddl``, oracles for tests and the demonstrator).
- :mod:`~dominfer.sim.world`: a Franka Panda at a table with a problem's objects, in DIRECT mode.
- :mod:`~dominfer.sim.ik`, :mod:`~dominfer.sim.collision`, :mod:`~dominfer.sim.motion`: IK,
  collision checking and RRT-Connect for the arm.
- :mod:`~dominfer.sim.skills`: one skill per action of the vocabulary, with typed failures.
- :mod:`~dominfer.sim.demonstrator` and :mod:`~dominfer.sim.recorder`: rollouts recorded as MCAP.
"""

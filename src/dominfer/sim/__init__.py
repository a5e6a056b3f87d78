"""PyBullet worlds, tasks, skills (the motion planners) and the scripted demonstrator."""

"""Graph attention estimators of the predicates and actions a task needs, and BC baselines."""

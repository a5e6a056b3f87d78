"""MCAP logs of 6D poses into pose tables, predicate time series and logical trajectories."""

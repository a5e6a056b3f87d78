"""Rerun recordings of logs, inference results and plan executions."""

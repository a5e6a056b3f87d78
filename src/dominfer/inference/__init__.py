"""Scoring, precondition and effect generation, and the domain search."""

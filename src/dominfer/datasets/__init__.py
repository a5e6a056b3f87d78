"""Versioned, immutable, content-hashed datasets built from logs."""

"""The ``dominfer`` console entry point."""

"""dominfer: infer PDDL planning domains for task and motion planning from demonstrations."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dominfer")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0"

__all__ = ["__version__"]

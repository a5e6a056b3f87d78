"""The simulator's recorder: one rollout as an MCAP file in the dominfer log format."""

from __future__ import annotations

from dominfer.errors import SimError
from dominfer.log_writer import Compression, LogWriter, best_compression


class McapRecorder(LogWriter):
    """Records one rollout into an MCAP file, atomically (see :class:`LogWriter`); bad values
    given to it are :class:`SimError`."""

    error = SimError


__all__ = ["Compression", "McapRecorder", "best_compression"]

"""Which container a robot log is, found by its content, and its files read into one sink.

===================  ======================================================  ==================
container            what it is                                              found by
===================  ======================================================  ==================
``mcap``             an MCAP file, messages in any encoding                  its magic bytes
``ros1-bag``         a ROS 1 bag, or the split bags of one recording         ``#ROSBAG V``
``rosbag2-sqlite3``  a rosbag2 folder of SQLite storage files                ``metadata.yaml``
``rosbag2-mcap``     a rosbag2 folder of MCAP storage files                  ``metadata.yaml``
``db3``              one rosbag2 SQLite storage file, without its metadata   the SQLite header
===================  ======================================================  ==================

A log is one path (a file, or a rosbag2 folder), or several files of one kind read as one
recording: the split bags of ``rosbag record --split`` (or any ROS 1 bags in one folder), split
MCAP or ``.db3`` files. Several files are read one after another in the order of their start
times, where their index says it, else in the order given; their topics are merged.
:func:`find_logs` says which logs a list of paths and folders holds, as ``dominfer ingest``
reads them.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, NoReturn

from dominfer.errors import IngestError
from dominfer.ingest.read import rosbag1, rosbag2
from dominfer.ingest.read.mcap_records import MAGIC, RecordSink, ScanLimits, scan
from dominfer.ingest.read.places import Place

CONTAINERS = ("mcap", "ros1-bag", "rosbag2-sqlite3", "rosbag2-mcap", "db3")
"""The containers read."""
SQLITE_MAGIC = b"SQLite format 3\x00"
"""The bytes an SQLite database starts with."""

READ = (
    "read are MCAP files, ROS 1 bags (#ROSBAG V2.0), rosbag2 folders (metadata.yaml with .db3 "
    "or .mcap files) and rosbag2 .db3 files"
)
_IDS = 1 << 32  # channel ids of each file of a recording start a multiple of this apart

Method = Literal["index", "linear"]


@dataclass(frozen=True)
class Recording:
    """One log: its container and its files."""

    source: Path  # the file, the folder, or the first of several files
    container: str  # one of CONTAINERS
    files: tuple[Path, ...]  # the files given or listed, in that order
    bag2: rosbag2.Bag2 | None = None  # a rosbag2 bag's metadata

    def read(self, sink: RecordSink, limits: ScanLimits) -> tuple[Method, tuple[Path, ...]]:
        """Feed every file's records to ``sink``; how they were read (``linear`` when any was)
        and the files in the order read."""
        if self.bag2 is not None:
            return rosbag2.scan_bag2(self.bag2, sink, limits), self.bag2.files
        if self.container == "db3":
            bags = [rosbag2.bare_db3(f) for f in self.files]
            method: Method = "index"
            for i, bag in enumerate(bags):
                if rosbag2.scan_bag2(bag, sink, limits, i * _IDS) == "linear":
                    method = "linear"
            return method, self.files
        if self.container == "mcap":
            return _read_mcap(self.files, sink, limits)
        return _read_bags(self.files, sink, limits)


def file_kind(path: Path) -> str | None:
    """The container the file at ``path`` is by its first bytes (``mcap``, ``ros1-bag`` or
    ``db3``), or None."""
    try:
        with path.open("rb") as stream:
            head = stream.read(len(SQLITE_MAGIC))
    except OSError:
        return None
    if head.startswith(MAGIC[:5]):
        return "mcap"
    if head.startswith(rosbag1.PREFIX):
        return "ros1-bag"
    if head.startswith(SQLITE_MAGIC):
        return "db3"
    return None


def recording(paths: Sequence[Path]) -> Recording:
    """The one log at ``paths``: a file, a rosbag2 folder (or its ``metadata.yaml``), a folder of
    a ROS 1 recording's split bags, or several files of one kind; IngestError if it is none."""
    if not paths:
        raise IngestError("no log given: pass a file, a rosbag2 folder, or split bags")
    if len(paths) == 1:
        return _one(paths[0])
    kinds = {}
    for path in paths:
        if not path.is_file():
            raise _missing(path, "several paths are the files of one recording")
        kinds[path] = file_kind(path) or _not_a_log(path)
    if len(set(kinds.values())) > 1:
        listed = ", ".join(f"{p.name} ({k})" for p, k in kinds.items())
        raise IngestError(
            f"several files are read as one recording only when they are of one kind: {listed}",
            file=paths[0],
            hint="ingest each on its own",
        )
    return Recording(paths[0], kinds[paths[0]], tuple(paths))


def find_logs(paths: Sequence[Path]) -> list[tuple[Path, ...]]:
    """The logs ``paths`` hold, each as the paths :func:`recording` takes, as ``dominfer
    ingest`` reads them: each file given is a log (one that is no log fails when it is read),
    except the ROS 1 bags given, which are one recording; a folder is walked: a rosbag2 folder
    is a log, each MCAP and ``.db3`` file another, the ROS 1 bags of each folder one recording,
    and other files are left out. IngestError for a path that does not exist."""
    found: list[tuple[Path, ...]] = []
    bags: list[Path] = []
    for path in paths:
        if path.is_dir():
            found.extend(_walk(path))
        elif path.is_file():
            if file_kind(path) == "ros1-bag":
                bags.append(path)
            else:
                found.append((path,))
        else:
            raise _missing(path, "pass logs, rosbag2 folders, or folders of logs")
    if bags:
        found.insert(0, tuple(bags))
    return found


def _walk(folder: Path) -> list[tuple[Path, ...]]:
    """The logs under ``folder``, sorted by path."""
    found: list[tuple[Path, ...]] = []
    for root, dirs, names in os.walk(folder):
        here = Path(root)
        dirs.sort()
        if rosbag2.METADATA in names:
            found.append((here,))
            dirs.clear()  # a rosbag2 folder's files are its own
            continue
        bags = []
        for name in sorted(names):
            path = here / name
            kind = file_kind(path)
            if kind == "ros1-bag":
                bags.append(path)
            elif kind is not None:
                found.append((path,))
        if bags:
            found.append(tuple(bags))
    return sorted(found)


def _one(path: Path) -> Recording:
    if path.is_dir():
        if (path / rosbag2.METADATA).is_file():
            return _rosbag2(path)
        files = sorted(p for p in path.iterdir() if p.is_file())
        kinds = {p: file_kind(p) for p in files}
        bags = tuple(p for p in files if kinds[p] == "ros1-bag")
        if bags:
            return Recording(path, "ros1-bag", bags)
        stored = [p.name for p in files if kinds[p] in ("db3", "mcap")]
        if stored:
            raise IngestError(
                f"the folder has no {rosbag2.METADATA} beside {', '.join(stored[:3])}"
                + (" …" if len(stored) > 3 else ""),
                file=path,
                hint="pass the .db3 or .mcap file itself to read it without its metadata, or "
                "rebuild metadata.yaml with `ros2 bag reindex FOLDER` on a ROS 2 machine",
            )
        raise IngestError(
            "the folder is not a rosbag2 bag (no metadata.yaml) and holds no ROS 1 bags",
            file=path,
            hint=READ,
        )
    if not path.is_file():
        raise _missing(path, "pass a log file, a rosbag2 folder, or split bags")
    if path.name == rosbag2.METADATA and file_kind(path) is None:
        return _rosbag2(path.parent)
    return Recording(path, file_kind(path) or _not_a_log(path), (path,))


def _rosbag2(folder: Path) -> Recording:
    bag = rosbag2.read_metadata(folder)
    return Recording(folder, f"rosbag2-{bag.storage}", bag.files, bag)


def _missing(path: Path, hint: str) -> IngestError:
    what = "is not a file" if path.exists() else "no such file or folder"
    return IngestError(what, file=path, hint=hint)


def _not_a_log(path: Path) -> NoReturn:
    """IngestError: the file at ``path`` is not a log this reader knows."""
    place = Place(path)
    try:
        with path.open("rb") as stream:
            head = stream.read(16)
    except OSError as exc:
        raise place.error(f"cannot be read ({exc.strerror or exc})") from None
    if not head:
        raise place.error("the file is empty", hint="the recorder wrote nothing")
    named = {".mcap": "an MCAP file", ".bag": "a ROS 1 bag", ".db3": "an SQLite database"}
    what = named.get(path.suffix.lower())
    raise place.error(
        f"not {what}" if what else "not a robot log this reader knows",
        hint=f"it starts with {head!r}; {READ}",
    )


# --- reading several files ---------------------------------------------------------------------


def _read_mcap(
    files: Sequence[Path], sink: RecordSink, limits: ScanLimits
) -> tuple[Method, tuple[Path, ...]]:
    method: Method = "index"
    for i, path in enumerate(files):
        sink.place = Place(path)
        with path.open("rb") as stream:
            if scan(stream, sink.place, sink, limits, ids=i * _IDS).method == "linear":
                method = "linear"
    return method, tuple(files)


def _read_bags(
    files: Sequence[Path], sink: RecordSink, limits: ScanLimits
) -> tuple[Method, tuple[Path, ...]]:
    with ExitStack() as stack:
        bags = []
        for i, path in enumerate(files):
            stream = stack.enter_context(path.open("rb"))
            bags.append(rosbag1.Bag(stream, Place(path), limits, i * _IDS))
        # split bags are read in the order they were recorded; one without an index (the last,
        # when the recorder crashed) after those with one
        never = 2**63
        order = sorted(
            range(len(bags)),
            key=lambda i: (bags[i].start_time if bags[i].start_time is not None else never, i),
        )
        method: Method = "index"
        for i in order:
            sink.place = bags[i].place
            if bags[i].scan(sink) == "linear":
                method = "linear"
    return method, tuple(files[i] for i in order)

"""Rerun's own command-line tool: MCAP import, merging .rrd files, opening the viewer.

The ``rerun`` executable ships with the ``rerun-sdk`` wheel (package ``rerun_cli``). Left to
itself, its first run writes analytics settings with analytics switched on
(``$XDG_CONFIG_HOME/rerun/analytics.json``, ``analytics_enabled: true``) and queues usage events
under ``$XDG_DATA_HOME/rerun/analytics``. dominfer runs it with analytics off and out of the user's
folders: each run gets ``XDG_CONFIG_HOME`` and ``XDG_DATA_HOME`` of its own, holding a config that
says ``analytics_enabled: false`` (:func:`analytics_off`), so nothing is sent and nothing is left
in the user's configuration. The viewer (:func:`open_viewer`) keeps the user's data folder (its
layout and recent files) and gets only the analytics-off config.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from dominfer.atomic import atomic_path
from dominfer.errors import VizError
from dominfer.viz.recording_ids import RecordingIds

_TAIL = 1500  # characters of the tool's output quoted in an error
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def rerun_executable() -> Path:
    """The ``rerun`` executable of the installed SDK (``$RERUN_CLI_PATH`` wins, as for the SDK)."""
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        return Path(override)
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin is not None:
        bundled = Path(spec.origin).parent / "rerun"
        if bundled.is_file():
            return bundled
    found = shutil.which("rerun")
    if found is None:
        raise VizError(
            "the rerun executable was not found", hint="install it with: pip install rerun-sdk"
        )
    return Path(found)


ANALYTICS_CONFIG = "rerun/analytics.json"
"""Where the rerun CLI reads its analytics settings, under ``$XDG_CONFIG_HOME``."""


def write_analytics_off(config_home: Path, data_home: Path) -> Path:
    """Write the rerun CLI's analytics settings, switched off, under ``config_home``; the path.

    The CLI refuses a partial file (and would then write its own, switched on), so every field
    it reads is given; ``data_home`` is where it would keep queued events.
    """
    path = config_home / ANALYTICS_CONFIG
    path.parent.mkdir(parents=True, exist_ok=True)
    settings = {
        "analytics_enabled": False,
        "analytics_id": "0" * 32,
        "metadata": {},
        "config_file_path": str(path),
        "data_dir_path": str(data_home / "rerun" / "analytics"),
    }
    path.write_text(json.dumps(settings), encoding="utf-8")
    return path


@contextmanager
def analytics_off() -> Iterator[dict[str, str]]:
    """The environment additions under which one run of the rerun CLI sends nothing and writes
    nothing into the user's folders: XDG config and data folders of its own (removed after),
    with analytics switched off."""
    with tempfile.TemporaryDirectory(prefix="dominfer-rerun-") as tmp:
        config, data = Path(tmp) / "config", Path(tmp) / "data"
        write_analytics_off(config, data)
        yield {"XDG_CONFIG_HOME": str(config), "XDG_DATA_HOME": str(data)}


def _run(
    args: Sequence[str], what: str, timeout_s: float, env: dict[str, str] | None = None
) -> str:
    """Run ``rerun ARGS`` (with ``env`` added to the environment, analytics off); its output
    without colours, or VizError when it fails."""
    command = [str(rerun_executable()), *args]
    try:
        with analytics_off() as quiet:
            done = subprocess.run(
                command,
                capture_output=True,
                text=True,
                timeout=timeout_s,
                check=False,
                env={**os.environ, **(env or {}), **quiet},
            )
    except subprocess.TimeoutExpired:
        raise VizError(f"{what}: `rerun {args[0]}` ran longer than {timeout_s:g} s") from None
    except OSError as exc:
        raise VizError(f"{what}: cannot run {command[0]}: {exc.strerror}") from None
    output = _ANSI.sub("", (done.stderr or "") + (done.stdout or "")).strip()
    if done.returncode != 0:
        raise VizError(
            f"{what}: `rerun {' '.join(args[:2])}` failed with exit code {done.returncode}: "
            + output[-_TAIL:]
        )
    return output


def convert_mcap(
    log: str | Path,
    out: str | Path,
    ids: RecordingIds,
    timeout_s: float = 600.0,
    *,
    packages: Path | None = None,
) -> Path:
    """Rerun's own import of the MCAP file ``log`` as ``out`` (.rrd), carrying ``ids``.

    ``packages`` is put before ``ROS_PACKAGE_PATH``, where the importer finds the meshes that
    the log's ``/robot_description`` names (``package://…``). Written atomically: on failure
    ``out`` is left as it was.
    """
    target = Path(out)
    env = None
    if packages is not None:
        given = os.environ.get("ROS_PACKAGE_PATH")
        env = {"ROS_PACKAGE_PATH": os.pathsep.join([str(packages), *([given] if given else [])])}
    with atomic_path(target) as tmp:
        args = ["mcap", "convert", str(log), "-o", str(tmp), *ids.convert_args()]
        output = _run(args, f"{log}: Rerun's MCAP import", timeout_s, env)
        # The importer reports a file it cannot read in its log and still exits with 0.
        errors = [line for line in output.splitlines() if " ERROR " in line]
        if errors:
            message = errors[0].split(": ", 1)[-1] if ": " in errors[0] else errors[0]
            raise VizError(f"Rerun's MCAP import failed: {message.strip()}", log)
    return target


def merge_rrds(inputs: Sequence[str | Path], out: str | Path, timeout_s: float = 600.0) -> Path:
    """``rerun rrd merge`` of ``inputs`` into ``out``, atomically."""
    if not inputs:
        raise VizError("nothing to merge")
    target = Path(out)
    with atomic_path(target) as tmp:
        _run(["rrd", "merge", *map(str, inputs), "-o", str(tmp)], f"{target}", timeout_s)
    return target


def open_viewer(paths: Sequence[str | Path]) -> subprocess.Popen[bytes]:
    """Start the Rerun viewer on ``paths``, detached; the caller does not wait for it.

    The viewer keeps the user's data folder (its layout, recent recordings) but reads its
    analytics settings, switched off, from a config folder of its own in the system's temporary
    folder: it outlives this process, so the folder is left for the system to clear.
    """
    command = [str(rerun_executable()), *map(str, paths)]
    config = Path(tempfile.mkdtemp(prefix="dominfer-rerun-viewer-"))
    data = Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")
    write_analytics_off(config, data)
    try:
        return subprocess.Popen(
            command,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            env={**os.environ, "XDG_CONFIG_HOME": str(config)},
        )
    except OSError as exc:
        raise VizError(f"cannot start the Rerun viewer {command[0]}: {exc.strerror}") from None


def verify_rrds(paths: Sequence[str | Path], timeout_s: float = 600.0) -> None:
    """``rerun rrd verify``: VizError unless Rerun loads and interprets every file of ``paths``."""
    if paths:
        _run(["rrd", "verify", *map(str, paths)], "verifying recordings", timeout_s)

"""Versions on disk: verify names what differs, manifests cannot leave their folder, versions are
written whole and never overwritten."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from dominfer.datasets import Dataset, verify
from dominfer.datasets.manifest import MANIFEST, DatasetInfo, Manifest, safe_relative
from dominfer.datasets.store import (
    names,
    next_version,
    resolve,
    split_ref,
    versions,
    write_version,
)
from dominfer.errors import DatasetError
from tests.datasets.conftest import as_format_1


@pytest.fixture
def copy(tiny_root: Path, tmp_path: Path) -> Path:
    """A writable copy of ``tiny@1.0.0``'s root."""
    shutil.copytree(tiny_root / "tiny", tmp_path / "tiny")
    return tmp_path


def test_a_fresh_version_verifies(tiny_root: Path) -> None:
    report = verify(tiny_root / "tiny" / "1.0.0")
    assert report.ok, report.mismatches
    m = report.manifest
    assert {f.path for f in m.files} >= {f"{t}.parquet" for t in ("episodes", "labels", "poses")}
    assert len(m.sources) == m.info.total_episodes == 4
    assert m.fingerprint == m.content_fingerprint()


def test_a_version_of_the_first_format_opens_and_names_the_table_it_lacks(copy: Path) -> None:
    as_format_1(copy / "tiny" / "1.0.0")
    ds = Dataset.open(copy, "tiny@1.0.0")  # verifies: its fingerprint is that of format 1
    assert ds.manifest.format == "dominfer.dataset/1" and ds.table("poses").height > 0
    assert ds.has_table("poses") and not ds.has_table("properties")
    with pytest.raises(DatasetError, match=r"no table 'properties'.*dominfer.dataset/1") as caught:
        ds.table("properties")
    assert "build it again" in str(caught.value)
    (copy / "tiny" / "1.0.0" / MANIFEST).write_text(json.dumps({"format": "dominfer.dataset/0"}))
    with pytest.raises(DatasetError, match="unknown dataset format"):
        Dataset.open(copy, "tiny@1.0.0")


@pytest.mark.parametrize(
    ("change", "what"),
    [
        ("flip", "sha256 differs"),
        ("truncate", "size"),
        ("delete", "missing"),
    ],
)
def test_verify_names_the_changed_file(copy: Path, change: str, what: str) -> None:
    folder = copy / "tiny" / "1.0.0"
    target = folder / "logs" / "episode_000002.mcap"
    data = bytearray(target.read_bytes())
    if change == "flip":
        data[100] ^= 0x01
        target.write_bytes(bytes(data))
    elif change == "truncate":
        target.write_bytes(bytes(data[:-10]))
    else:
        target.unlink()
    report = verify(folder)
    assert [p.path for p in report.mismatches] == ["logs/episode_000002.mcap"]
    assert what in report.mismatches[0].what
    with pytest.raises(DatasetError, match=r"episode_000002\.mcap"):
        Dataset.open(copy, "tiny")


def test_an_unlisted_file_and_an_edited_manifest_are_found(copy: Path) -> None:
    folder = copy / "tiny" / "1.0.0"
    (folder / "notes.txt").write_text("hello")
    data = json.loads((folder / MANIFEST).read_text())
    data["files"][0]["sha256"] = "0" * 64  # a manifest edited to hide a change
    (folder / MANIFEST).write_text(json.dumps(data))
    found = {p.path: p.what for p in verify(folder).mismatches}
    assert found["notes.txt"] == "not listed in the manifest"
    assert "fingerprint" in found[MANIFEST]
    assert data["files"][0]["path"] in found


@pytest.mark.parametrize("bad", ["../x", "/etc/passwd", "logs/../../x", "a//b", "", "./x", "a\\b"])
def test_paths_leaving_the_version_are_refused(bad: str) -> None:
    with pytest.raises(DatasetError, match="leaves the version's folder"):
        safe_relative(bad)


def test_a_manifest_naming_dotdot_is_refused_when_read(copy: Path) -> None:
    folder = copy / "tiny" / "1.0.0"
    data = json.loads((folder / MANIFEST).read_text())
    data["files"].append({"path": "../x", "sha256": "0" * 64, "size": 1, "rows": None})
    (folder / MANIFEST).write_text(json.dumps(data))
    with pytest.raises(DatasetError, match=r"'\.\./x' leaves the version's folder"):
        verify(folder)
    with pytest.raises(DatasetError, match="leaves"):
        Manifest.from_json((folder / MANIFEST).read_text())


def test_names_versions_and_refs(copy: Path) -> None:
    assert names(copy) == ["tiny"] and versions(copy, "tiny") == ["1.0.0"]
    assert next_version(copy, "tiny") == "1.1.0" and next_version(copy, "new") == "1.0.0"
    assert resolve(copy, "tiny") == resolve(copy, "tiny@1.0.0") == copy / "tiny" / "1.0.0"
    assert split_ref("a@1.2.3") == ("a", "1.2.3")
    for bad in ("a@1.2", "a@v1", "../a", ".hidden"):
        with pytest.raises(DatasetError):
            split_ref(bad)
    with pytest.raises(DatasetError, match=r"no version 9\.9\.9"):
        resolve(copy, "tiny@9.9.9")


def _manifest(stage: Path) -> Manifest:
    (stage / "episodes.parquet").write_bytes(b"x")
    info = DatasetInfo(0, 0, 0, 0, {}, {}, (), (), {}, "logs/episode_{episode_index:06d}.mcap")
    return Manifest("tiny", "2.0.0", "now", "0", "v", {}, (), (), info)


def test_an_existing_version_is_never_overwritten(copy: Path) -> None:
    before = (copy / "tiny" / "1.0.0" / MANIFEST).read_bytes()
    with pytest.raises(DatasetError, match="immutable"):
        write_version(copy, "tiny", "1.0.0", _manifest)
    assert (copy / "tiny" / "1.0.0" / MANIFEST).read_bytes() == before


def test_a_failed_write_leaves_nothing_and_stale_stages_are_never_listed(copy: Path) -> None:
    def fail(stage: Path) -> Manifest:
        (stage / "episodes.parquet").write_bytes(b"half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_version(copy, "tiny", "2.0.0", fail)
    assert sorted(p.name for p in (copy / "tiny").iterdir()) == ["1.0.0"]
    # a staging folder left by a killed process: hidden, then removed by the next write
    dead = 2**22 + 12345
    stale = copy / "tiny" / f".3.0.0.{dead}.tmp"
    stale.mkdir()
    (stale / MANIFEST).write_text("{}")
    half = copy / "tiny" / "4.0.0"  # a version folder without a manifest is not a version
    half.mkdir()
    assert versions(copy, "tiny") == ["1.0.0"]
    try:
        os.kill(dead, 0)
        pytest.skip("the made-up pid exists here")
    except ProcessLookupError:
        pass
    write_version(copy, "tiny", "2.0.0", _manifest)
    assert not stale.exists() and versions(copy, "tiny") == ["1.0.0", "2.0.0"]

"""``manifest.json`` and its typed ``info``: a built version's manifest reads and writes back
byte for byte, and ``info`` is not part of the content fingerprint."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from dominfer.datasets.manifest import MANIFEST, DatasetInfo, Manifest, TableInfo
from dominfer.datasets.tables import TABLES
from dominfer.errors import DatasetError


def test_a_manifest_reads_and_writes_back_the_same_bytes(tiny_root: Path) -> None:
    text = (tiny_root / "tiny" / "1.0.0" / MANIFEST).read_text()
    manifest = Manifest.from_json(text)
    assert manifest.to_json() + "\n" == text
    info = manifest.info
    assert info.total_episodes == 4 and dict(info.tasks) == {"stacking": 2, "washing": 2}
    assert set(info.tables) == set(TABLES) and info.tables["poses"].path == "poses.parquet"
    assert DatasetInfo.from_dict(info.to_dict()) == info


def test_info_is_not_fingerprinted(tiny_root: Path) -> None:
    manifest = Manifest.from_json((tiny_root / "tiny" / "1.0.0" / MANIFEST).read_text())
    other = replace(manifest.info, total_frames=0, tables={"x": TableInfo("x.parquet", {})})
    assert replace(manifest, info=other, fingerprint="").fingerprint == manifest.fingerprint


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"format_version": "dominfer.dataset/9"}, "info.format_version: unknown dataset info"),
        ({"total_episodes": None}, "info: malformed"),
        ({"tables": {"x": {"path": "../x", "columns": {}}}}, "info.tables: path '../x' leaves"),
    ],
)
def test_a_bad_info_names_the_field(tiny_root: Path, change: dict[str, object], match: str) -> None:
    data = json.loads((tiny_root / "tiny" / "1.0.0" / MANIFEST).read_text())
    with pytest.raises(DatasetError, match=match):
        Manifest.from_json(json.dumps({**data, "info": data["info"] | change}))
    del data["info"]["logs_path"]
    with pytest.raises(DatasetError, match="info: missing key 'logs_path'"):
        DatasetInfo.from_dict(data["info"])

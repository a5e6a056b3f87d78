"""``dominfer dataset``: generate, show, list, verify, diff, build; the earlier list spelling."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app

runner = CliRunner()


def run(*args: str | Path) -> tuple[int, str]:
    result = runner.invoke(app, ["dataset", *map(str, args)], terminal_width=200)
    return result.exit_code, result.output


def run_split(*args: str | Path) -> tuple[int, str, str]:
    result = runner.invoke(app, ["dataset", *map(str, args)], terminal_width=200)
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A root with ``cli@1.0.0``: two stacking problems of 2 and 3 objects."""
    base = tmp_path_factory.mktemp("datasets")
    code, out, err = run_split(
        "generate", "cli", "--task", "stacking", "--per-task", "2", "-n", "2", "--objects", "3",
        "--root", base,
    )  # fmt: skip
    assert code == 0, out + err
    assert "cli@1.0.0: 2 episodes" in out and "labelled 2" in out
    assert "earlier releases" not in err
    return base


def test_the_earlier_list_spelling_gives_the_same_dataset_with_a_note(root: Path) -> None:
    code, out, err = run_split(
        "generate", "cli", "--tasks", "stacking", "--per-task", "2", "--objects", "2", "3",
        "--root", root,
    )  # fmt: skip
    assert code == 0, out + err
    assert "built from this config before" in out  # the same config as -t stacking -n 2 -n 3
    assert "'--tasks stacking' is the spelling of earlier releases" in err
    assert "write --objects 2 --objects 3" in err


def test_help_shows_the_repeated_options_only() -> None:
    code, out = run("generate", "--help")
    assert code == 0
    assert "--task" in out and "-t" in out and "-n" in out and "repeatable" in out
    assert "--tasks" not in out


def test_show_prints_counts_and_label_sets(root: Path) -> None:
    code, out = run("show", "cli", "--root", root)
    assert code == 0, out
    assert "cli@1.0.0" in out and "2 episodes" in out
    assert "stacking: 2 problems (labelled 2)" in out
    assert "predicates {" in out and "actions    {" in out and "stack" in out


def test_list_names_the_version_and_generate_again_reuses_it(root: Path) -> None:
    code, out = run("list", "--root", root)
    assert code == 0 and out.startswith("cli@1.0.0  2 episodes")
    code, out = run(
        "generate", "cli", "-t", "stacking", "--per-task", "2", "-n", "2", "-n", "3",
        "--root", root,
    )  # fmt: skip
    assert code == 0 and "built from this config before" in out
    assert run("list", "--root", root)[1].count("cli@") == 1


def test_verify_names_a_tampered_file(root: Path, tmp_path: Path) -> None:
    code, out = run("verify", "cli@1.0.0", "--root", root)
    assert code == 0 and out.startswith("ok: cli@1.0.0")
    copy = tmp_path / "cli"
    shutil.copytree(root / "cli", copy)
    labels = copy / "1.0.0" / "labels.parquet"
    data = bytearray(labels.read_bytes())
    data[len(data) // 2] ^= 0xFF
    labels.write_bytes(bytes(data))
    code, out, err = run_split("verify", "cli", "--root", tmp_path)
    assert code == 1 and out == ""
    assert f"error: {copy / '1.0.0' / 'labels.parquet'}: sha256 differs" in err
    assert err.endswith("error: cli@1.0.0: 1 files differ from the manifest\n")
    code, out = run("show", "cli", "--root", tmp_path)  # loading fails the same way
    assert code == 1 and "labels.parquet" in out


def test_diff_reports_same_content_and_differences(root: Path, tmp_path: Path) -> None:
    code, out = run("diff", "cli@1.0.0", "cli@1.0.0", "--root", root)
    assert code == 0 and "same content" in out
    code, out = run(
        "generate", "cli", "--task", "stacking", "--per-task", "1", "--objects", "2",
        "--root", root, "--version", "2.0.0",
    )  # fmt: skip
    assert code == 0, out
    code, out = run("diff", "cli@1.0.0", "cli@2.0.0", "--root", root)
    assert code == 1
    assert "~ episodes.parquet" in out and "- logs/episode_000001.mcap" in out
    assert "stacking: 2 → 1 problems" in out


def test_build_from_logs_keeps_unknown_ones_unlabelled_and_skips_bad_ones(
    root: Path, tmp_path: Path
) -> None:
    logs = tmp_path / "logs"
    shutil.copytree(root / "cli" / "1.0.0" / "logs", logs)
    (logs / "broken.mcap").write_bytes(b"not an mcap file")
    code, out = run("build", "from-logs", "--from", logs, "--root", tmp_path / "ds")
    assert code == 0, out
    assert "from-logs@1.0.0: 2 episodes" in out and "labelled 2" in out
    assert "skipped broken.mcap" in out
    code, out = run("verify", "from-logs", "--root", tmp_path / "ds")
    assert code == 0, out


def test_errors_exit_1_with_a_message(tmp_path: Path) -> None:
    code, out = run("show", "nothing", "--root", tmp_path)
    assert code == 1 and "no dataset 'nothing'" in out
    code, out = run("generate", "x", "--task", "juggling", "--root", tmp_path)
    assert code == 1 and "unknown task 'juggling'" in out
    code, out = run("generate", "x", "-t", "stacking", "--executor", "spark")
    assert code == 2
    code, out = run("generate", "x", "--objects", "2")
    assert code == 2 and "--task" in out  # required


def test_export_writes_a_lerobot_dataset_once_and_build_reads_it_back(
    root: Path, tmp_path: Path
) -> None:
    out = tmp_path / "lerobot"
    code, text = run("export", "cli@1.0.0", "--format", "lerobot", "--out", out, "--root", root)
    assert code == 0, text
    assert f"cli@1.0.0 → {out} (LeRobot v3.0)" in text
    assert "2 episodes" in text and "at 30 fps, 2 tasks, 4 object slots" in text  # 2 and 3 blocks
    info = (out / "meta" / "info.json").read_text()
    code, text = run("export", "cli@1.0.0", "--format", "lerobot", "--out", out, "--root", root)
    assert code == 0 and "left as it is" in text
    assert (out / "meta" / "info.json").read_text() == info
    code, text = run(
        "export", "cli@1.0.0", "--format", "lerobot", "--out", out, "--root", root, "--fps", "10"
    )
    assert code == 1 and "holds an export with other settings" in text
    code, text = run("export", "cli", "--format", "rlds", "--out", tmp_path / "x", "--root", root)
    assert code == 2 and "unknown format 'rlds'" in text
    code, text = run("build", "back", "--from-lerobot", out, "--root", tmp_path / "ds")
    assert code == 0, text
    assert "back@1.0.0: 2 episodes" in text and "labelled 2" in text


def test_build_takes_logs_or_a_lerobot_dataset(root: Path, tmp_path: Path) -> None:
    code, text = run("build", "x", "--root", tmp_path)
    assert code == 2 and "--from-lerobot" in text
    logs = root / "cli" / "1.0.0" / "logs"
    code, text = run("build", "x", "--from", logs, "--from-lerobot", tmp_path, "--root", tmp_path)
    assert code == 2

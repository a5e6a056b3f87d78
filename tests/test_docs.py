"""The documentation: the site builds offline with --strict, and every link of the README and
of the pages resolves inside the repository (files that exist, anchors that are headings)."""

from __future__ import annotations

import re
import socket
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md"))
LINK = re.compile(r"(?<!\!)\[(?P<text>[^\]\n]*)\]\((?P<target>[^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
CODE = re.compile(r"`[^`\n]*`")
HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*#*\s*$", re.M)


def slug(heading: str) -> str:
    """The anchor of a heading, as GitHub and MkDocs's toc both make it for plain headings:
    lower case, code marks and punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading).strip().lower()
    text = re.sub(r"[^\w\s-]", "", text)
    return re.sub(r"\s+", "-", text)


def anchors(page: Path) -> set[str]:
    return {slug(h) for h in HEADING.findall(FENCE.sub("", page.read_text(encoding="utf-8")))}


def links(page: Path) -> list[str]:
    """The link targets of a markdown page, outside code blocks and code spans."""
    text = CODE.sub("", FENCE.sub("", page.read_text(encoding="utf-8")))
    return [m.group("target") for m in LINK.finditer(text)]


def _broken(page: Path) -> list[str]:
    out = []
    for target in links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:: not a repository file
            continue
        path, _, anchor = target.partition("#")
        resolved = (page.parent / path).resolve() if path else page
        if not resolved.is_relative_to(ROOT):
            out.append(f"{target}: outside the repository")
        elif not resolved.exists():
            out.append(f"{target}: no such file")
        elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
            out.append(f"{target}: no heading #{anchor} in {resolved.relative_to(ROOT)}")
    return out


@pytest.mark.parametrize("page", [ROOT / "README.md", *PAGES], ids=lambda p: p.name)
def test_every_link_resolves_inside_the_repository(page: Path) -> None:
    assert not _broken(page), f"{page.relative_to(ROOT)}: {_broken(page)}"
    # the design notes beside the repository are not part of it: nothing here points there
    assert "shared/" not in page.read_text(encoding="utf-8")


def test_the_link_checker_finds_what_is_broken(tmp_path: Path) -> None:
    page = DOCS / "_probe.md"  # a page inside the repository, removed at once
    page.write_text(
        "# A page\n\n[ok](formats.md#scene-files) [self](#a-page) [web](https://example.org)\n"
        "[gone](missing.md) [anchor](formats.md#no-such-heading) [out](../../outside.md)\n"
        "`[code](not-a-link.md)`\n"
    )
    try:
        said = _broken(page)
    finally:
        page.unlink()
    assert [s.split(":")[0] for s in said] == [
        "missing.md",
        "formats.md#no-such-heading",
        "../../outside.md",
    ]


def test_the_site_builds_strict_without_the_network(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from mkdocs.commands.build import build
    from mkdocs.config import load_config

    def no_network(*args: object, **kwargs: object) -> None:
        raise OSError("the docs build must not use the network")

    monkeypatch.setattr(socket.socket, "connect", no_network)
    monkeypatch.setenv("NO_MKDOCS_2_WARNING", "1")
    site = tmp_path / "site"
    build(load_config(str(ROOT / "mkdocs.yml"), site_dir=str(site), strict=True))
    reference = (site / "reference" / "ingest" / "index.html").read_text(encoding="utf-8")
    assert "IngestConfig" in reference and "require_actions" in reference  # from the docstrings
    for html in site.rglob("*.html"):
        text = html.read_text(encoding="utf-8")
        assert "fonts.googleapis" not in text and not re.search(r'src="https?:', text), html


def test_the_pages_list_every_built_in_object_type_with_its_size() -> None:
    from dominfer.logic.registry import registry

    text = (DOCS / "vocabulary.md").read_text(encoding="utf-8")
    for t in registry().object_types.values():
        if registry().plugin_of("type", t.name) != "dominfer":
            continue
        size = " × ".join(f"{v:g}" for v in t.model.size)
        assert re.search(rf"^\| `{t.name}` \| [^|]+ \| {re.escape(size)} \|$", text, re.M), t.name

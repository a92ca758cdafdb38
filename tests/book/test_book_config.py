"""The book's configuration links nowhere a reader cannot go: no repository button or Binder link to a
repository address that is a placeholder (the book names no repository until one is published)."""
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((ROOT / "_config.yml").read_text())
PLACEHOLDER = "beltvib/beltvib"   # the address the configuration once named; no such repository exists


def test_repository_button_only_with_a_repository():
    url = (CONFIG.get("repository") or {}).get("url", "")
    if (CONFIG.get("html") or {}).get("use_repository_button", False):
        assert url.startswith("https://github.com/"), "use_repository_button needs repository.url"
    assert PLACEHOLDER not in url


def test_no_page_links_to_the_placeholder_repository():
    pages = [ROOT / "_config.yml", ROOT / "README.md", *sorted((ROOT / "book").glob("*.md"))]
    offenders = [p.relative_to(ROOT).as_posix() for p in pages if PLACEHOLDER in p.read_text()]
    assert offenders == []


def test_binder_link_follows_the_configured_repository():
    from bookrun.executor import binder_url

    link = binder_url(ROOT / "notebooks" / "harmonic_balance.md")
    url = (CONFIG.get("repository") or {}).get("url", "")
    if url.startswith("https://github.com/"):
        assert link is not None and url.removeprefix("https://github.com/").strip("/") in link
    else:
        assert link is None

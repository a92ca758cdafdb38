"""book/_ext/beltvib_build_info.py: the footer of every page and the reproduce page name the beltvib version and
the git commit the book was built from; checked on its functions and on a two-page Sphinx build of a toy tree
with the book's theme (seconds, not the book)."""
from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from docutils import nodes

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book" / "_ext"))
import beltvib_build_info as bi  # noqa: E402

import beltvib  # noqa: E402

GIT = ["git", "-c", "user.name=t", "-c", "user.email=t@example.invalid", "-c", "commit.gpgsign=false"]


def _tree(tmp_path, version="9.8.7", git=True) -> Path:
    root = tmp_path / "src"
    (root / "beltvib").mkdir(parents=True)
    (root / "beltvib" / "_version.py").write_text(f'"""doc"""\n__version__ = "{version}"\n')
    if git:
        subprocess.run([*GIT, "init", "-q", str(root)], check=True)
        subprocess.run([*GIT, "-C", str(root), "add", "-A"], check=True)
        subprocess.run([*GIT, "-C", str(root), "commit", "-q", "-m", "x"], check=True)
    return root


def _head(root) -> str:
    return subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_version_is_read_from_the_tree_being_built():
    assert bi.read_version(ROOT) == beltvib.__version__


def test_version_errors_name_the_tree(tmp_path):
    with pytest.raises(ValueError, match=r"root = .* is not allowed; allowed: a beltvib checkout"):
        bi.read_version(tmp_path)
    (tmp_path / "beltvib").mkdir()
    (tmp_path / "beltvib" / "_version.py").write_text("VERSION = '1'\n")
    with pytest.raises(ValueError, match="sets __version__ to a string"):
        bi.read_version(tmp_path)


def test_commit_clean_dirty_and_outside_git(tmp_path):
    root = _tree(tmp_path)
    assert bi.git_commit(root) == (_head(root)[:bi.SHORT], False)
    (root / "untracked.txt").write_text("build product\n")          # untracked files do not count
    assert bi.git_commit(root)[1] is False
    (root / "beltvib" / "_version.py").write_text('__version__ = "9.8.7"\n# edited\n')
    assert bi.git_commit(root) == (_head(root)[:bi.SHORT], True)
    assert bi.git_commit(_tree(tmp_path / "plain", git=False)) == (bi.UNKNOWN, False)
    assert bi.build_info(root) == bi.BuildInfo("9.8.7", _head(root)[:bi.SHORT], True)


def test_footer_html_and_the_theme_option():
    info = bi.BuildInfo("1.2.3", "0123456789ab")
    assert bi.footer_html(info) == ('<p class="beltvib-build-info">Built from beltvib 1.2.3, commit '
                                    '<code>0123456789ab</code>.</p>')
    assert bi.footer_html(bi.BuildInfo("<1>", "abc", True)).endswith(
        "beltvib &lt;1&gt;, commit <code>abc</code> (with uncommitted changes).</p>")
    config = SimpleNamespace(html_theme_options={"extra_footer": "<p>kept</p>", "other": 1})
    bi.add_footer(config, info)
    assert config.html_theme_options == {"extra_footer": "<p>kept</p>" + bi.footer_html(info), "other": 1}
    config = SimpleNamespace(html_theme_options=None)
    bi.add_footer(config, info)
    assert config.html_theme_options == {"extra_footer": bi.footer_html(info)}


def test_placeholders_are_filled_with_the_build_info():
    doc = nodes.paragraph()
    doc += [nodes.Text("v "), bi.build_info_placeholder("", "", field="version"), nodes.Text(", c "),
            bi.build_info_placeholder("", "", field="commit")]
    assert bi.fill_placeholders(doc, bi.BuildInfo("1.2.3", "abc", True)) == 2
    assert doc.astext() == "v 1.2.3, c abc (with uncommitted changes)"
    assert [n.astext() for n in doc.findall(nodes.literal)] == ["abc"]
    assert list(doc.findall(bi.build_info_placeholder)) == []


def test_the_book_uses_the_extension_and_the_role():
    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    assert config["sphinx"]["local_extensions"]["beltvib_build_info"] == "book/_ext"
    text = (ROOT / "book" / "reproduce.md").read_text()
    assert "This book was built from beltvib {beltvib-build}`version`, commit {beltvib-build}`commit`." in text


def test_a_sphinx_build_shows_version_and_commit_in_the_footer_and_the_text(tmp_path):
    sphinx = pytest.importorskip("sphinx.application")
    root = _tree(tmp_path)
    (root / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(ROOT / 'book' / '_ext')!r})\n"
        "extensions = ['myst_parser', 'beltvib_build_info']\nhtml_theme = 'sphinx_book_theme'\n"
        "exclude_patterns = ['_build']\n")
    (root / "index.md").write_text("# Toy\n\nBuilt from beltvib {beltvib-build}`version`, commit "
                                   "{beltvib-build}`commit`.\n\n```{toctree}\nbad\n```\n")
    (root / "bad.md").write_text("# Bad\n\n{beltvib-build}`colour`\n")
    subprocess.run([*GIT, "-C", str(root), "add", "-A"], check=True)
    subprocess.run([*GIT, "-C", str(root), "commit", "-q", "-m", "pages"], check=True)

    def build():
        warnings, status = io.StringIO(), io.StringIO()
        out = root / "_build" / "html"
        app = sphinx.Sphinx(str(root), str(root), str(out), str(root / "_build" / "doctrees"), "html",
                            status=status, warning=warnings, freshenv=False)
        app.build()
        return (out / "index.html").read_text(), (out / "bad.html").read_text(), warnings.getvalue() + status.getvalue()

    commit = _head(root)[:bi.SHORT]
    index, bad, warnings = build()
    footer = f'Built from beltvib 9.8.7, commit <code>{commit}</code>.</p>'
    assert footer in index and footer in bad                             # every page's footer
    assert "Built from beltvib 9.8.7, commit <code" in index.split('class="extra_footer"')[0]   # and the text
    assert f"<span class=\"pre\">{commit}</span>" in index.split('class="extra_footer"')[0]
    assert "{beltvib-build}" not in index
    assert "field = 'colour' is not allowed; allowed: version, commit" in warnings
    # the only warning of a fresh build is that one (the book builds with -W); a second Sphinx in one process
    # re-registers every extension's roles, which docutils reports
    assert [w for w in warnings.splitlines() if "WARNING" in w and "bad.md" not in w
            and "is already registered" not in w] == []
    # a new commit: the cached page is not read again, yet its text and footer name the new commit
    (root / "beltvib" / "_version.py").write_text('__version__ = "9.8.8"\n')
    subprocess.run([*GIT, "-C", str(root), "commit", "-q", "-am", "bump"], check=True)
    index, _, warnings = build()
    commit2 = _head(root)[:bi.SHORT]
    assert commit2 != commit and "0 added, 0 changed, 0 removed" in warnings
    assert f'Built from beltvib 9.8.8, commit <code>{commit2}</code>.</p>' in index
    body = index.split('class="extra_footer"')[0]
    assert f"<span class=\"pre\">{commit2}</span>" in body and commit not in body and "9.8.8" in body

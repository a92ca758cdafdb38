"""book/_ext/beltvib_bibtex.py and book/references.bib: bibliography labels that match the author-year citations.

A one-page book citing the book's references is built with Sphinx, myst-parser and sphinxcontrib-bibtex.
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXT = ROOT / "book" / "_ext"
sys.path.insert(0, str(EXT))
import beltvib_bibtex as bb  # noqa: E402


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    src = tmp_path_factory.mktemp("bib")
    (src / "conf.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(EXT)!r})\n"
        "extensions = ['myst_parser', 'sphinxcontrib.bibtex', 'beltvib_bibtex']\n"
        f"bibtex_bibfiles = [{str(ROOT / 'book' / 'references.bib')!r}]\n"
        "bibtex_reference_style = 'beltvib_author_year'\n"
        "bibtex_default_style = 'beltvib'\n", encoding="utf-8")
    (src / "index.md").write_text(
        "# Refs\n\nPart II {cite:t}`zhang1998part2`, Part I {cite:p}`zhang1998part1`, "
        "{cite:t}`wickert1990`, {cite:p}`moon1997`, {cite:year}`zhang1998part2`.\n\n```{bibliography}\n```\n",
        encoding="utf-8")
    # in a process of its own: Sphinx and myst keep global state
    done = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-E", "-q", str(src), str(src / "_build")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "WARNING" not in done.stderr, done.stderr
    html = (src / "_build" / "index.html").read_text(encoding="utf-8")
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", "", html))


def test_citations_and_labels_read_the_same(page):
    # the two parts of the paper: same authors, same year, told apart by a letter in the order of their titles
    assert "Part II Zhang and Zu [1998b]" in page and "Part I [Zhang and Zu, 1998a]" in page
    assert "Wickert and Mote [1990]" in page and "[Moon and Wickert, 1997]" in page
    assert "1998b." in page      # {cite:year}
    for label in ("[Moon and Wickert 1997]", "[Wickert and Mote 1990]", "[Zhang and Zu 1998a]",
                  "[Zhang and Zu 1998b]"):
        assert label in page, label
    assert "[ZZ98" not in page and "[MW97]" not in page
    # sorted by author, year, title: part I before part II
    assert page.index("[Zhang and Zu 1998a]") < page.index("[Zhang and Zu 1998b]")


def test_a_doi_is_a_link_and_part_one_is_in_the_bibliography(page):
    assert "10.1115/1.2897085" in page
    assert "part I: free vibration analysis" in page


def test_labels_of_one_two_and_three_authors():
    from pybtex.database import Entry, Person

    def entry(names, year="2000", title="t"):
        e = Entry("article", fields={"year": year, "title": title})
        e.persons["author"] = [Person(n) for n in names]
        return e

    entries = [entry(["Moon, J."]), entry(["Wickert, J. A.", "Mote, Jr., C. D."], "1990"),
               entry(["Perkins, N. C.", "Mote, C. D.", "Doe, J."], "1987"), entry(["von Neumann, J."], "1950"),
               entry(["Zhang, L.", "Zu, J. W."], "1998", "part {II}"),
               entry(["Zhang, L.", "Zu, J. W."], "1998", "part {I}")]
    assert list(bb.AuthorYearLabelStyle().format_labels(entries)) == [
        "Moon 2000", "Wickert and Mote 1990", "Perkins et al. 1987", "von Neumann 1950", "Zhang and Zu 1998b",
        "Zhang and Zu 1998a"]

"""book/_ext/beltvib_data.py: every executed page links its data, copied into the site, and one archive holds it all.

A tiny book (one executed notebook with its run folder, one Markdown page linking the archive) is built with
Sphinx and myst-nb, as Jupyter Book builds the real one; every local link of the built HTML must resolve.
"""
from __future__ import annotations

import html.parser
import json
import re
import subprocess
import sys
import urllib.parse
import zipfile
from pathlib import Path

import pytest

EXT = Path(__file__).resolve().parents[2] / "book" / "_ext"
sys.path.insert(0, str(EXT))
import beltvib_data as bd  # noqa: E402

CSV = ("# beltvib response: k=1 model=full Ee=400.0 forcing_convention=derived\n"
       "# a second comment line\n"
       "gamma,alpha_1,stable_1,mystery\n0.1,1e-3,1,2\n0.2,2e-3,1,3\n")


def _notebook(title: str) -> str:
    return json.dumps({"cells": [{"cell_type": "markdown", "id": "c1", "metadata": {},
                                  "source": [f"# {title}\n", "\n", "Some text.\n"]}],
                       "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                   "language": "python"}},
                       "nbformat": 4, "nbformat_minor": 5})


def _book(root: Path) -> Path:
    src = root / "src"
    (src / "generated" / "run_a").mkdir(parents=True)
    (src / "conf.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(EXT)!r})\n"
        "extensions = ['myst_nb', 'beltvib_data']\n"
        "nb_execution_mode = 'off'\n"
        "myst_enable_extensions = []\n"
        "exclude_patterns = ['_build']\n", encoding="utf-8")
    (src / "index.md").write_text("# A tiny book\n\nAll data: {beltvib-data-archive}`the archive`.\n\n"
                                  "```{toctree}\ngenerated/run_a\ngenerated/run_b\n```\n", encoding="utf-8")
    (src / "generated" / "run_a.ipynb").write_text(_notebook("Run A"), encoding="utf-8")
    (src / "generated" / "run_b.ipynb").write_text(_notebook("Run B, no data folder"), encoding="utf-8")
    folder = src / "generated" / "run_a"
    (folder / "curve.csv").write_text(CSV, encoding="utf-8")
    (folder / "curve2.csv").write_text(CSV.replace("a second comment line", "the other curve"), encoding="utf-8")
    (folder / "parameters.json").write_text('{\n "Ee": 400.0\n}\n', encoding="utf-8")
    (folder / "inputs.json").write_text('{\n "hash": "abc"\n}\n', encoding="utf-8")
    (folder / "figure.png").write_bytes(b"not linked")
    (folder / ".hidden.csv").write_text("x\n1\n", encoding="utf-8")
    return src


def _build(src: Path, out: Path) -> str:
    """Build the book at ``src`` into ``out`` in a process of its own (Sphinx and myst keep global state); return
    what Sphinx warned."""
    done = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-E", "-q", str(src), str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stderr


class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.hrefs, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        if tag == "a" and attrs.get("href"):
            self.hrefs.append(attrs["href"])


def broken_links(site: Path) -> list[str]:
    """Every local link of every HTML page under ``site`` whose file (or anchor) does not exist."""
    problems, parsed = [], {}

    def parse(page):
        if page not in parsed:
            p = _Links()
            p.feed(page.read_text(encoding="utf-8"))
            parsed[page] = p
        return parsed[page]

    for page in sorted(site.rglob("*.html")):
        for href in parse(page).hrefs:
            url = urllib.parse.urlsplit(href)
            if url.scheme or url.netloc:
                continue
            target = (page.parent / urllib.parse.unquote(url.path)).resolve() if url.path else page
            if not target.exists():
                problems.append(f"{page.relative_to(site)}: {href} (missing file)")
            elif url.fragment and target.suffix == ".html" and url.fragment not in parse(target).ids:
                problems.append(f"{page.relative_to(site)}: {href} (missing anchor)")
    return problems


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("book")
    src = _book(root)
    warnings = _build(src, root / "html")
    return src, root / "html", warnings


def test_the_page_links_each_file_of_its_run_with_what_it_holds(built):
    src, site, warnings = built
    assert "WARNING" not in warnings and "ERROR" not in warnings, warnings
    page = (site / "generated" / "run_a.html").read_text(encoding="utf-8")
    text = re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", page))   # the files in a table: one space between cells
    text = re.sub(r" ([).:;,])", r"\1", text)
    assert 'id="data-of-this-page"' in page
    for name in ("curve.csv", "curve2.csv", "parameters.json", "inputs.json"):
        assert f'href="../data/run_a/{name}"' in page, name
    assert "figure.png" not in page and ".hidden.csv" not in page
    # the CSV's comment lines, its rows, its columns with the known ones described
    assert "beltvib response: k=1 model=full" in text and "a second comment line" in text
    assert "curve.csv (2 rows)" in text
    # two files with the same columns: each with its comment, the columns described once
    assert "curve2.csv (2 rows) beltvib response: k=1 model=full" in text and "the other curve" in text
    assert text.count("Columns of these 2 files: gamma (transport speed γ); alpha_1 (multiple-scales amplitude") == 1
    assert "; mystery." in text
    assert "parameters.json the parameters of this run" in text   # file, then what it holds (a table row)
    assert 'href="../data/beltvib-data.zip"' in page
    # a page whose run wrote no folder gets no section
    assert 'id="data-of-this-page"' not in (site / "generated" / "run_b.html").read_text(encoding="utf-8")
    # the role on a Markdown page
    assert 'href="data/beltvib-data.zip"' in (site / "index.html").read_text(encoding="utf-8")


def test_the_files_are_in_the_site_and_every_link_resolves(built):
    src, site, _ = built
    for name in ("curve.csv", "curve2.csv", "parameters.json", "inputs.json"):
        assert (site / "data" / "run_a" / name).read_bytes() == (src / "generated" / "run_a" / name).read_bytes()
    assert broken_links(site) == []


def test_the_archive_holds_every_file_and_a_readme_and_its_bytes_depend_on_the_files_alone(built, tmp_path):
    src, site, _ = built
    archive = site / "data" / bd.ARCHIVE
    with zipfile.ZipFile(archive) as zf:
        names = zf.namelist()
        assert names == ["README.txt", "run_a/curve.csv", "run_a/curve2.csv", "run_a/inputs.json",
                         "run_a/parameters.json"]
        assert zf.read("run_a/curve.csv") == CSV.encode()
        readme = zf.read("README.txt").decode()
        assert "run_a/" in readme and "curve.csv: beltvib response" in readme and "gamma (transport speed γ)" in readme
        assert {i.date_time for i in zf.infolist()} == {bd.ZIP_DATE}
    _build(src, tmp_path / "again")
    assert (tmp_path / "again" / "data" / bd.ARCHIVE).read_bytes() == archive.read_bytes()


def test_files_with_the_same_columns_are_described_once_wherever_they_stand():
    """A run's folder lists its files by name, so curves of one kind stand between others (the multi-mode run: HB,
    first- and second-order curves per case); each kind of columns is described once."""
    a, b = ("gamma", "alpha_1"), ("gamma", "midspan_amplitude")
    files = [bd.DataFile("r", name, (), cols, 2) for name, cols in
             (("hb_1.csv", a), ("mm_1.csv", b), ("hb_2.csv", a), ("p.json", ()), ("mm_2.csv", b), ("q.json", ()))]
    groups = [[f.name for f in g] for g in bd._groups(files)]
    assert groups == [["hb_1.csv", "hb_2.csv"], ["mm_1.csv", "mm_2.csv"], ["p.json"], ["q.json"]]


def test_only_the_first_header_lines_are_shown_on_the_page():
    """A harmonic-balance CSV carries one line per skipped seed: the page shows the first lines and counts the rest
    (the file and the archive's README keep them all)."""
    f = bd.DataFile("r", "hb.csv", tuple(f"line {i}" for i in range(5)), ("gamma",), 3)
    text = bd._file_paragraph(f, columns=False).astext()
    assert "line 0 line 1" in text and "line 2" not in text and "(and 3 more header lines in the file)" in text
    assert "line 4" in f.summary()


def test_broken_links_finds_a_missing_file_and_anchor(tmp_path):
    (tmp_path / "a.html").write_text('<a href="b.html#x">b</a> <a href="c.csv">c</a> <a href="#top">t</a>'
                                     '<a href="https://example.org/">e</a><h1 id="top">A</h1>', encoding="utf-8")
    (tmp_path / "b.html").write_text('<h1 id="y">B</h1>', encoding="utf-8")
    assert broken_links(tmp_path) == ["a.html: b.html#x (missing anchor)", "a.html: c.csv (missing file)"]


def test_csv_header_and_column_descriptions(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text(CSV, encoding="utf-8")
    comments, columns, rows = bd.read_csv_header(path)
    assert comments[1] == "a second comment line" and columns == ("gamma", "alpha_1", "stable_1", "mystery")
    assert rows == 2
    assert bd.describe_column("alpha_2").startswith("multiple-scales amplitude α of steady state 2")
    # the browser check reads "nan" in the prose as a number that failed
    assert not any(re.search(r"\bnan\b", text, re.I) for _, text in bd.COLUMNS)
    assert bd.describe_column("hb_fold_hi") == "harmonic-balance upper fold speed"
    assert bd.describe_column("reduction_Ev25_pct") == "maximum-amplitude reduction of Eᵥ = 25 (%)"
    assert bd.describe_column("mystery") == ""
    groups = bd.describe_columns(["gamma", "alpha_1", "alpha_2", "alpha_3", "theta_1", "theta_2", "theta_3", "x"])
    assert [g[0] for g in groups] == [("gamma",), ("alpha_1", "alpha_2", "alpha_3"), ("theta_1", "theta_2", "theta_3"),
                                      ("x",)]
    assert groups[1][1].startswith("multiple-scales amplitude α of each steady state") and groups[3][1] == ""
    assert bd.describe_columns(["alpha_2"]) == [(("alpha_2",), bd.describe_column("alpha_2"))]
    assert bd.data_folder(tmp_path, tmp_path / "page.md") is None
    assert bd.data_folder(tmp_path, tmp_path / "nothing.ipynb") is None


def _glued_notebook(title: str, text: str, key: str, value: str) -> str:
    """An executed notebook: one Markdown cell, one code cell whose output glues ``key`` (as myst_nb.glue does)."""
    glue_out = {"output_type": "display_data", "metadata": {"scrapbook": {"name": key, "mime_prefix": ""}},
                "data": {"text/plain": repr(value)}}
    return json.dumps({"cells": [{"cell_type": "markdown", "id": "c1", "metadata": {},
                                  "source": [f"# {title}\n", "\n", text]},
                                 {"cell_type": "code", "id": "c2", "metadata": {"tags": ["remove-cell"]},
                                  "execution_count": 1, "source": ["glue(...)"], "outputs": [glue_out]}],
                       "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                   "language": "python"}},
                       "nbformat": 4, "nbformat_minor": 5})


def test_a_page_shows_the_numbers_and_data_of_a_run_outside_the_toc(tmp_path):
    """A page may show a run whose notebook is not in the toc (e.g. a run a reader adds and cites from a chapter):
    myst-nb writes no glue cache for a notebook it does not read, so without beltvib_glue_deps the paste warns
    (and -W fails); the page links that run's files too, and they are in the site and the archive."""
    src = tmp_path / "src"
    (src / "generated" / "run_a").mkdir(parents=True)
    (src / "generated" / "run_c").mkdir(parents=True)
    (src / "conf.py").write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(EXT)!r})\n"
        "extensions = ['myst_nb', 'beltvib_glue_deps', 'beltvib_data']\n"
        "beltvib_generated_dir = 'generated'\n"
        "nb_execution_mode = 'off'\n"
        "exclude_patterns = ['_build', 'generated/run_c.ipynb']\n", encoding="utf-8")
    (src / "index.md").write_text("# Book\n\n```{toctree}\ngenerated/run_a\n```\n", encoding="utf-8")
    (src / "generated" / "run_a.ipynb").write_text(_glued_notebook(
        "Run A", "Own {glue:text}`a_value`, the other run's {glue:text}`/generated/run_c.ipynb::c_value:s`.\n",
        "a_value", "1.25"), encoding="utf-8")
    (src / "generated" / "run_c.ipynb").write_text(_glued_notebook("Run C", "Not a page.\n", "c_value", "7.5"),
                                                   encoding="utf-8")
    (src / "generated" / "run_a" / "curve.csv").write_text(CSV, encoding="utf-8")
    (src / "generated" / "run_c" / "curve.csv").write_text(CSV.replace("derived", "printed"), encoding="utf-8")
    warnings = _build(src, tmp_path / "html")
    assert "WARNING" not in warnings, warnings
    site = tmp_path / "html"
    page = (site / "generated" / "run_a.html").read_text(encoding="utf-8")
    text = re.sub(r"<[^>]+>", "", page)
    assert "Own 1.25, the other run’s 7.5." in text or "Own 1.25, the other run's 7.5." in text
    assert not (site / "generated" / "run_c.html").exists()
    for run in ("run_a", "run_c"):
        assert f'href="../data/{run}/curve.csv"' in page
        assert (site / "data" / run / "curve.csv").read_bytes() == (src / "generated" / run / "curve.csv").read_bytes()
    assert "The files of the run run_c:" in text
    with zipfile.ZipFile(site / "data" / bd.ARCHIVE) as zf:
        assert {"run_a/curve.csv", "run_c/curve.csv"} <= set(zf.namelist())
    assert broken_links(site) == []

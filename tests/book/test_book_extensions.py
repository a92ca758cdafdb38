"""The book's Sphinx extensions (book/_ext), on small doctrees: no Sphinx build needed."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from docutils import nodes
from docutils.frontend import get_default_settings
from docutils.parsers.rst import Parser
from docutils.utils import new_document

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "book" / "_ext"))
import beltvib_run_sections as rs  # noqa: E402


def _doc():
    doc = new_document("<test>", get_default_settings(Parser))
    for title, marker in (("Table", None), ("Backbone", "<!-- beltvib: only-if extras -->"),
                          ("Shrink", "<!--beltvib: only-if   extras-->"), ("Other", "<!-- beltvib: only-if other -->"),
                          ("Comment", "<!-- an ordinary comment -->")):
        sec = nodes.section(ids=[title.lower()])
        sec += nodes.title(text=title)
        if marker:
            sec += nodes.raw("", marker, format="html")
        sec += nodes.paragraph(text=f"{title}: nan")
        doc += sec
    return doc


def titles(doc):
    return [s.next_node(nodes.title).astext() for s in doc.findall(nodes.section)]


def markers(doc):
    return [r.astext() for r in doc.findall(nodes.raw) if rs.MARKER.fullmatch(r.astext().strip())]


def test_sections_of_a_run_that_did_not_compute_them_are_removed():
    doc = _doc()
    assert rs.drop_sections(doc, {"extras": False, "cases": [1]}) == ["Backbone", "Shrink"]
    assert titles(doc) == ["Table", "Other", "Comment"]
    assert markers(doc) == []                                   # the other markers are dropped, the sections kept
    assert [r.astext() for r in doc.findall(nodes.raw)] == ["<!-- an ordinary comment -->"]


def test_sections_are_kept_where_the_parameter_is_true_or_not_injected():
    for params in ({}, {"extras": True}):
        doc = _doc()
        assert rs.drop_sections(doc, params) == []
        assert titles(doc) == ["Table", "Backbone", "Shrink", "Other", "Comment"] and markers(doc) == []


def test_injected_parameters_of_an_executed_notebook(tmp_path):
    nb = tmp_path / "run.ipynb"
    nb.write_text(json.dumps({"metadata": {"papermill": {"parameters": {"extras": False}}}, "cells": []}))
    assert rs.injected_parameters(nb) == {"extras": False}
    (tmp_path / "plain.ipynb").write_text(json.dumps({"metadata": {}, "cells": []}))
    assert rs.injected_parameters(tmp_path / "plain.ipynb") == {}
    assert rs.injected_parameters(tmp_path / "page.md") == {}
    (tmp_path / "broken.ipynb").write_text("{")
    assert rs.injected_parameters(tmp_path / "broken.ipynb") == {}


def test_the_multimode_template_marks_its_extras_sections():
    from bookrun.templates import TEMPLATE_SUFFIXES, read_template

    stem = Path(__file__).resolve().parents[2] / "notebooks" / "multimode"
    (path,) = [p for p in (stem.with_suffix(s) for s in TEMPLATE_SUFFIXES) if p.exists()]
    text = "".join(c.source for c in read_template(path).cells if c.cell_type == "markdown")
    assert text.count("<!-- beltvib: only-if extras -->") >= 4


def test_one_multimode_page_covers_all_twelve_cases_under_both_forcings():
    """One run of the multi-mode template (one page): E_e 400/800/1000 x E_v 25/50 x both forcings in its cases."""
    import re

    from bookrun.runs import load_manifest

    root = Path(__file__).resolve().parents[2]
    runs = [r for r in load_manifest() if Path(r.template).stem == "multimode"]
    assert [r.name for r in runs] == ["multimode"]
    assert "cases" not in runs[0].parameters          # the template's default: all twelve
    text = (root / "notebooks" / "multimode.md").read_text(encoding="utf-8")
    block = text[text.index("cases = ["):text.index("]]", text.index("cases = [")) + 2]
    cases = {(float(a), float(b), c) for a, b, c in re.findall(r"\[([0-9.]+), ([0-9.]+), \"(\w+)\"\]", block)}
    assert cases == {(Ee, Ev, f) for Ee in (400.0, 800.0, 1000.0) for Ev in (25.0, 50.0)
                     for f in ("derived", "printed")}
    toc = (root / "_toc.yml").read_text(encoding="utf-8")
    assert "generated/multimode\n" in toc and "multimode_" not in toc


def test_a_page_depends_on_the_notebooks_it_pastes_from():
    import beltvib_glue_deps as gd
    src = ("peak {glue:text}`/book/generated/multimode.ipynb::mm_M0_peak_range:s`, "
           "{glue:text}`/book/generated/fig2_moon_wickert.ipynb::fig2_exact_max:.1f` and "
           "{glue:}`/book/generated/multimode.ipynb::mm_table`; own {glue:text}`local_key:.2f`")
    assert gd.notebooks_pasted_from(src) == ["book/generated/multimode.ipynb", "book/generated/fig2_moon_wickert.ipynb"]
    assert gd.notebooks_pasted_from("no glue here, {glue:text}`key`") == []
    report = (Path(__file__).resolve().parents[2] / "book" / "report.md").read_text(encoding="utf-8")
    assert "book/generated/multimode.ipynb" in gd.notebooks_pasted_from(report)


def test_every_paste_from_another_notebook_has_a_format():
    """myst-nb splits ``path::key:fmt`` at its last colon: a paste from another notebook without a format reads
    the key ``path:`` and fails the -W build (``{glue:text}`/x.ipynb::key:s``` for text)."""
    import re

    root = Path(__file__).resolve().parents[2]
    bare = re.compile(r"\{glue(?::text)?\}`[^`]*\.ipynb::[A-Za-z0-9_]+`")
    sources = {p: p.read_text(encoding="utf-8") for p in (root / "book").glob("*.md")}
    for p in (root / "notebooks").glob("*.ipynb"):
        nb = json.loads(p.read_text(encoding="utf-8"))
        sources[p] = "".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")
    found = {str(p.relative_to(root)): bare.findall(text) for p, text in sources.items() if bare.search(text)}
    assert found == {}

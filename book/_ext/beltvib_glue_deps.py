"""Sphinx extension of the book: a page that pastes numbers from notebooks depends on those notebooks.

A ``{glue:text}`/book/generated/<run>.ipynb::key:fmt``` role reads another page's executed notebook, which
Sphinx does not know: after a run is executed again, an incremental build re-read the run's own page but
kept the report with the old numbers.  Each notebook a page pastes from is noted as a dependency of that
page, so the page is read again whenever one of them changes (a clean build, as in CI, is not affected).
"""
from __future__ import annotations

import os
import re

GLUE_FROM = re.compile(r"\{glue(?::[a-z]+)?\}`(/?[^`:]+\.ipynb)::")


def notebooks_pasted_from(source: str) -> list[str]:
    """The notebook paths (relative to the book's root) that ``source`` pastes from, in order, once each."""
    return list(dict.fromkeys(m.group(1).lstrip("/") for m in GLUE_FROM.finditer(source)))


def on_source_read(app, docname: str, source: list) -> None:
    for rel in notebooks_pasted_from(source[0]):
        app.env.note_dependency(os.path.join(app.srcdir, rel))


def setup(app):
    app.connect("source-read", on_source_read)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}

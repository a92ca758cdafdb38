"""Sphinx extension of the book: a page that pastes numbers from notebooks depends on those notebooks.

A ``{glue:text}`/book/generated/<run>.ipynb::key:fmt``` role reads another page's executed notebook, which
Sphinx does not know: after a run is executed again, an incremental build re-read the run's own page but
kept the report with the old numbers.  Each notebook a page pastes from is noted as a dependency of that
page, so the page is read again whenever one of them changes (a clean build, as in CI, is not affected).

A page may also paste from a run whose notebook is not in ``_toc.yml`` (the book builds only the pages of its
table of contents), e.g. a run a reader adds to ``runs.yml`` and cites from a chapter (the book's own runs each
have their page today: every run shows both forcings itself).  myst-nb resolves such a paste from the glue cache it writes while it
reads a notebook (``<run>.glue.json`` in its output folder), which it never writes for a notebook it does not
read; :func:`write_glue_caches` writes it, from the same outputs and with myst-nb's own extraction, for every
executed notebook of ``book/generated/`` outside the table of contents.
"""
from __future__ import annotations

import json
import os
import re
from pathlib import Path

GLUE_FROM = re.compile(r"\{glue(?::[a-z]+)?\}`(/?[^`:]+\.ipynb)::")


def notebooks_pasted_from(source: str) -> list[str]:
    """The notebook paths (relative to the book's root) that ``source`` pastes from, in order, once each."""
    return list(dict.fromkeys(m.group(1).lstrip("/") for m in GLUE_FROM.finditer(source)))


def on_source_read(app, docname: str, source: list) -> None:
    for rel in notebooks_pasted_from(source[0]):
        app.env.note_dependency(os.path.join(app.srcdir, rel))


GENERATED = "book/generated"   # where the runs' executed notebooks are (config beltvib_generated_dir overrides)


class _Logger:
    """The logger myst-nb's glue extraction expects, reporting through Sphinx's."""

    def __init__(self, path):
        from sphinx.util import logging

        self._log, self._path = logging.getLogger(__name__), str(path)

    def warning(self, msg, subtype=None, line=None, **kwargs):
        self._log.warning(f"{msg} [mystnb.{subtype}]", location=(self._path, line))


def glue_cache(path) -> dict:
    """The glue data of the executed notebook at ``path`` (key -> output), as myst-nb would cache it."""
    import nbformat
    from myst_nb.ext.glue import extract_glue_data

    nb = nbformat.read(str(path), as_version=4)
    return extract_glue_data(nb, [0] * len(nb.cells), _Logger(path))


def write_glue_caches(srcdir, found_docs, output_folder, generated: str = GENERATED) -> list[str]:
    """Write ``<output_folder>/<docname>.glue.json`` for every notebook of ``generated`` (relative to
    ``srcdir``) that is not among ``found_docs`` (the documents Sphinx reads); returns their docnames."""
    from myst_nb.sphinx_ import BytesEncoder

    written = []
    for path in sorted(Path(srcdir, generated).glob("*.ipynb")):
        docname = f"{generated}/{path.stem}"
        if docname in found_docs:
            continue
        target = Path(output_folder, generated, f"{path.stem}.glue.json")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(glue_cache(path), cls=BytesEncoder), encoding="utf-8")
        written.append(docname)
    return written


def on_env_before_read_docs(app, env, docnames) -> None:
    write_glue_caches(app.srcdir, env.found_docs, env.mystnb_config.output_folder, app.config.beltvib_generated_dir)


def setup(app):
    app.connect("source-read", on_source_read)
    app.add_config_value("beltvib_generated_dir", GENERATED, "env")
    app.connect("env-before-read-docs", on_env_before_read_docs)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}

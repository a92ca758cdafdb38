"""Tiny throwaway papermill templates for the runner tests (each executes in about a second)."""
from __future__ import annotations

import textwrap
from pathlib import Path

import nbformat


def template(path, code: str, params: str = "x = 1", prose: str = "Some prose.", extra_cells=()):
    """A template: title, a prose cell, the parameters cell (tagged), then ``code`` and ``extra_cells``.

    Cell ids are fixed so that the same arguments give the same bytes.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    nb = nbformat.v4.new_notebook()
    cells = [nbformat.v4.new_markdown_cell("# Title"), nbformat.v4.new_markdown_cell(prose)]
    p = nbformat.v4.new_code_cell(textwrap.dedent(params).strip())
    p.metadata["tags"] = ["parameters"]
    cells += [p, nbformat.v4.new_code_cell(textwrap.dedent(code).strip())]
    cells += list(extra_cells)
    for i, c in enumerate(cells):
        c["id"] = f"cell-{i}"
    nb.cells = cells
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, str(path))
    return path


# writes a CSV, then prints; raises if ``fail`` (after the CSV is written: a half-done run)
WRITER = """
import uuid
with open("data.csv", "w") as fh:
    fh.write(f"x,{x!r}\\n")
with open("stamp.txt", "w") as fh:      # differs on every execution: tells an executed run from a reused one
    fh.write(uuid.uuid4().hex)
if fail:
    raise RuntimeError("planned failure")
print("x is", repr(x))
"""
WRITER_PARAMS = """
x = 1.0      # a number; the comment holds an = sign: y = 2
fail = False
label = "a"
"""

# writes a CSV, signals that it runs (``marker``), then sleeps: a run to interrupt or kill
SLEEPER = """
import time, pathlib
with open("data.csv", "w") as fh:
    fh.write("partial")
pathlib.Path(marker).write_text("running")
time.sleep(sleep_s)
"""
SLEEPER_PARAMS = """
marker = ""
sleep_s = 0.0
"""


def manifest(path, runs: list[dict]) -> Path:
    """A runs.yml at ``path`` listing ``runs`` (name, template relative to it, parameters, timeout)."""
    import yaml

    path = Path(path)
    path.write_text(yaml.safe_dump({"runs": runs}, sort_keys=False))
    return path

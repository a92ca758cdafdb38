"""Issue 22.9: every figure of an executed run against its caption, without a built book or a browser.

A figure saved by :func:`beltvib.io.plotting.save_figure` records what it draws in its PNG (``drawn_styles``); a run
glues the PNG (its bytes, record included) and the caption, or the template writes the caption.  Each
``{glue:figure}`` of a template is checked in every executed run of ``book/generated/`` (runs not executed are
skipped): the caption, its glued parts filled in, may name no line style, marker or area the figure does not draw.
"""
from __future__ import annotations

import base64
import io
import json
import re
from pathlib import Path

import pytest

from beltvib.io.plotting import DRAWN_KEY, caption_style_problems

ROOT = Path(__file__).resolve().parents[2]
GENERATED = ROOT / "book" / "generated"
_FIGURE = re.compile(r"```\{glue:figure\} (\S+)\n(.*?)```", re.S)
_GLUE_TEXT = re.compile(r"\{glue:text\}`([^`:]+)(?::[^`]*)?`")


def glued(notebook: Path) -> dict:
    """{glue name: (mime type, data)} of an executed notebook (myst-nb glue through papermill records): the PNG of
    a glued image, else its text."""
    out = {}
    for cell in json.loads(notebook.read_text(encoding="utf-8"))["cells"]:
        for o in cell.get("outputs", []):
            name = o.get("metadata", {}).get("scrapbook", {}).get("name")
            data = {mime.split("record/")[-1]: v for mime, v in o.get("data", {}).items()}
            for mime in ("image/png", "text/plain", "text/markdown"):
                if name and mime in data:
                    out[name] = (mime, data[mime])
                    break
    return out


def _text(value) -> str:
    mime, data = value
    data = "".join(data) if isinstance(data, list) else data
    if mime == "text/plain" and data[:1] in "\"'":
        try:
            return json.loads(data) if data[0] == '"' else data.strip("'")
        except ValueError:
            return data
    return str(data)


def figure_problems(template: Path, notebook: Path) -> tuple[list, int]:
    """The problems of each figure of ``template`` in the executed ``notebook`` and the number checked."""
    from PIL import Image

    values = glued(notebook)
    problems, checked = [], 0
    for key, body in _FIGURE.findall(template.read_text(encoding="utf-8")):
        if key not in values or values[key][0] != "image/png":
            continue
        with Image.open(io.BytesIO(base64.b64decode(values[key][1]))) as im:
            record = getattr(im, "text", {}).get(DRAWN_KEY)
        if record is None:
            continue
        text = " ".join(ln for ln in body.splitlines() if not ln.startswith(":"))
        text = _GLUE_TEXT.sub(lambda m: _text(values[m.group(1)]) if m.group(1) in values else "", text)
        checked += 1
        problems += [f"{notebook.name} {key}: {p}" for p in caption_style_problems(text, record.split(","))]
    return problems, checked


def _runs():
    from bookrun.manifest import load_manifest

    return [(ROOT / r.template, GENERATED / f"{r.name}.ipynb") for r in load_manifest(ROOT / "runs.yml")]


def test_executed_captions_name_only_what_their_figures_draw():
    runs = [(t, nb) for t, nb in _runs() if nb.is_file()]
    if not runs:
        pytest.skip("no executed run under book/generated (python -m bookrun NAME)")
    lines, total = [], 0
    for template, notebook in runs:
        problems, checked = figure_problems(template, notebook)
        lines += problems
        total += checked
    assert not lines, "\n".join(lines)


def test_the_check_fails_on_a_caption_naming_what_the_figure_does_not_draw(tmp_path):
    import numpy as np

    from beltvib.io.plotting import new_figure, save_figure

    fig, ax = new_figure()
    ax.plot(np.arange(3.0), np.arange(3.0), "s-")
    png = save_figure(fig, tmp_path / "f.png")
    data = base64.b64encode(Path(png).read_bytes()).decode()
    cells = [{"cell_type": "code", "outputs": [
        {"output_type": "display_data", "metadata": {"scrapbook": {"name": "fig"}},
         "data": {"application/papermill.record/image/png": data}},
        {"output_type": "display_data", "metadata": {"scrapbook": {"name": "cap"}},
         "data": {"application/papermill.record/text/plain": json.dumps("squares, solid; dash-dotted: the paper")}}]}]
    nb = tmp_path / "run.ipynb"
    nb.write_text(json.dumps({"cells": cells}), encoding="utf-8")
    template = tmp_path / "t.md"
    template.write_text("```{glue:figure} fig\n:name: f\n\n{glue:text}`cap` Open circles: more.\n```\n",
                        encoding="utf-8")
    problems, checked = figure_problems(template, nb)
    assert checked == 1 and [p.split("'")[1] for p in problems] == ["dash-dotted", "circles"]
    template.write_text("```{glue:figure} fig\n:name: f\n\nSquares on a solid line.\n```\n", encoding="utf-8")
    assert figure_problems(template, nb) == ([], 1)

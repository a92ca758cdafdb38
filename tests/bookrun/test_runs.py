"""The papermill runner: atomic runs, injective names, checked parameters, the content cache, Dask.

Tiny throwaway templates (tests/runner_templates.py) stand in for the real, slow notebooks.
"""
import hashlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
from runner_templates import SLEEPER, SLEEPER_PARAMS, WRITER, WRITER_PARAMS, manifest, template

from bookrun import cache as cache_module
from bookrun import executor as executor_module
from bookrun import runs as runs_module
from bookrun.runs import (REPO_ROOT, Run, RunFailed, check_parameters, execute, find_run, load_manifest, plan,
                          template_parameters)
from bookrun.templates import read_template


def _tree(root: Path) -> dict:
    """Every file below ``root`` (relative path -> sha256), hidden staging folders included; not the
    timings of the last executions (.durations.json, bookkeeping for scheduling, not a result)."""
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(Path(root).rglob("*")) if p.is_file() and p.name != ".durations.json"}


def _execute(runs, out, **kw):
    log = io.StringIO()
    try:
        execute(runs, output=out, log=log, **kw)
    except RunFailed as exc:
        return log.getvalue(), exc
    return log.getvalue(), None


@pytest.fixture
def fake_papermill(monkeypatch):
    """papermill without a kernel: the output notebook is the input; stamp.txt and data.csv as WRITER writes them.

    For the tests of the runner's own logic (cache, names, moving into place); real kernels run elsewhere.
    """
    import uuid

    import papermill

    calls = []

    def fake_execute(src, dst, **kw):
        nb = nbformat.read(src, as_version=4)
        calls.append(nb)
        Path(kw["cwd"], "stamp.txt").write_text(uuid.uuid4().hex)
        Path(kw["cwd"], "data.csv").write_text("fake")
        nbformat.write(nb, dst)

    monkeypatch.setattr(papermill, "execute_notebook", fake_execute)
    return calls


@pytest.fixture
def writer(tmp_path):
    return template(tmp_path / "writer.ipynb", WRITER, WRITER_PARAMS)


# --------------------------------------------------------------------------------------------------
# parameters cell


def test_parameters_cell_parsed_as_literals_comments_with_equals_sign(writer):
    assert template_parameters(writer) == {"x": 1.0, "fail": False, "label": "a"}
    # fig3's r1 comment holds "Omega = gamma / r1": papermill's own parser took that for an unknown name
    fig3 = template_parameters(REPO_ROOT / "notebooks" / "fig3_full_vs_quasistatic.md")
    assert "r1" in fig3 and fig3["r1"] in (None, 0.0733) and "Omega" not in fig3   # None: the paper's value


def test_non_literal_parameters_cell_is_an_error(tmp_path):
    t = template(tmp_path / "t.ipynb", "pass", "import numpy as np\nx = np.pi")
    with pytest.raises(ValueError, match="line 1 is not allowed"):
        template_parameters(t)
    t = template(tmp_path / "u.ipynb", "pass", "x = 2 * 3.0")
    with pytest.raises(ValueError, match="x \\(line 1\\) is not allowed"):
        template_parameters(t)


def test_unknown_parameter_rejected_with_close_matches():
    with pytest.raises(ValueError, match=r"parameter 'ee' is not allowed.*did you mean .*Ee"):
        find_run("fig4_viscoelastic_Ee400", {"ee": 600})
    with pytest.raises(ValueError, match=r"'Ev_value' .*Ev_values"):
        find_run("viscoelastic_damping", {"Ev_value": [0, 25]})


def test_values_checked_against_the_defaults_type(writer):
    assert check_parameters(writer, {"x": 1000}) == {"x": 1000.0}            # int for a float default
    assert isinstance(check_parameters(writer, {"x": 1000})["x"], float)
    with pytest.raises(ValueError, match="parameter x = '1e3' is not allowed; allowed: a number"):
        check_parameters(writer, {"x": "1e3"})
    with pytest.raises(ValueError, match="parameter x = True"):
        check_parameters(writer, {"x": True})
    with pytest.raises(ValueError, match="parameter fail = 1 .*True or False"):
        check_parameters(writer, {"fail": 1})
    with pytest.raises(ValueError, match="parameter label = 3"):
        check_parameters(writer, {"label": 3})
    real = REPO_ROOT / "notebooks" / "viscoelastic_damping.md"
    assert check_parameters(real, {"Ev_values": [0, 25]}) == {"Ev_values": [0.0, 25.0]}
    with pytest.raises(ValueError, match="n_gamma = 1000.0 .*an integer"):
        check_parameters(real, {"n_gamma": 1e3})
    with pytest.raises(ValueError, match="Ev_values = \\['a'\\]"):
        check_parameters(real, {"Ev_values": ["a"]})


def test_manifest_entry_with_unknown_parameter_is_an_error(tmp_path, writer):
    m = manifest(tmp_path / "runs.yml", [{"name": "w", "template": "writer.ipynb", "parameters": {"xx": 2}}])
    with pytest.raises(ValueError, match="runs.yml run 'w': parameter 'xx'"):
        load_manifest(m)


def _toc_files(entry) -> list[str]:
    if isinstance(entry, dict):
        return ([entry["file"]] if "file" in entry else []) + [f for v in entry.values() for f in _toc_files(v)]
    if isinstance(entry, list):
        return [f for e in entry for f in _toc_files(e)]
    return []


def test_manifest_is_valid_and_every_run_has_a_toc_entry_or_is_shown_on_one():
    """A run is a page of _toc.yml, or it is shown on the page of a run that is (its numbers and figures pasted
    in tabs; no run of the book is such today, every run shows both forcings itself)."""
    import yaml

    runs = load_manifest()
    assert runs, "runs.yml lists no run"
    toc = yaml.safe_load((REPO_ROOT / "_toc.yml").read_text())
    pages = set(_toc_files(toc)) | {toc["root"]}
    templates_on_pages = {r.template.read_text(encoding="utf-8") for r in runs if f"book/generated/{r.name}" in pages}
    for r in runs:
        shown = any(f"/book/generated/{r.name}.ipynb::" in t for t in templates_on_pages)
        assert f"book/generated/{r.name}" in pages or shown, f"run {r.name} is neither in _toc.yml nor shown on a page"
        nb = read_template(r.template)   # .ipynb or MyST Markdown
        assert any("parameters" in c.metadata.get("tags", []) for c in nb.cells)
        assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), f"{r.template} has outputs"
    assert toc["root"] == "book/intro"


# --------------------------------------------------------------------------------------------------
# names


def test_colliding_overrides_get_distinct_names():
    """Old names deleted characters: [0, 25] and [0, 2, 5] both became __Ev_values-025."""
    a = find_run("viscoelastic_damping", {"Ev_values": [0, 25]})
    b = find_run("viscoelastic_damping", {"Ev_values": [0, 2, 5]})
    assert a.name != b.name
    assert a.name.startswith("viscoelastic_damping__Ev_values-") and b.name.startswith("viscoelastic_damping__")
    # same parameters, same name; int vs float spelling of the same value is the same run
    assert find_run("viscoelastic_damping", {"Ev_values": [0.0, 25.0]}).name == a.name
    assert find_run("viscoelastic_damping", {"Ee": 600, "Ev": 30}).parameters["Ee"] == 600.0
    with pytest.raises(ValueError, match="allowed"):
        find_run("no_such_run")


def test_colliding_overrides_both_kept_with_their_parameters(tmp_path, writer):
    (tmp_path / "notebooks").mkdir()
    template(tmp_path / "notebooks" / "w.ipynb", WRITER, "x = [1.0]\nfail = False")
    m = manifest(tmp_path / "runs.yml", [])
    a = find_run("w", {"x": [0, 25]}, manifest=m)
    b = find_run("w", {"x": [0, 2, 5]}, manifest=m)
    log, err = _execute([a, b], tmp_path / "out")
    assert err is None, log
    for run, value in ((a, [0.0, 25.0]), (b, [0.0, 2.0, 5.0])):
        assert json.loads((tmp_path / "out" / run.name / "parameters.json").read_text()) == {"x": value}
        assert (tmp_path / "out" / run.name / "data.csv").read_text() == f"x,{value!r}\n"
        meta = nbformat.read(str(tmp_path / "out" / f"{run.name}.ipynb"), as_version=4).metadata
        assert meta.beltvib.parameters == {"x": value} and meta.papermill.parameters == {"x": value}
        assert f"-p x '{json.dumps(value).replace(' ', '')}'" in meta.beltvib.command


# --------------------------------------------------------------------------------------------------
# atomic runs


def test_failing_run_over_a_good_one_keeps_the_good_one(tmp_path, writer):
    out = tmp_path / "out"
    log, err = _execute([Run("w", writer, {"x": 41.0}, 60)], out)
    assert err is None, log
    good = _tree(out)
    assert (out / "w" / "data.csv").read_text() == "x,41.0\n"
    log, err = _execute([Run("w", writer, {"x": 7.0, "fail": True}, 60)], out)
    assert isinstance(err, RunFailed) and "w" in str(err) and "RuntimeError: planned failure" in str(err)
    assert {k: v for k, v in _tree(out).items() if not k.startswith("_failed/")} == good   # nothing mixed in
    failed_nb = out / "_failed" / "w.ipynb"
    nb = nbformat.read(str(failed_nb), as_version=4)
    line = [ln for ln in log.splitlines() if "FAILED" in ln]
    assert len(line) == 1 and "RuntimeError: planned failure" in line[0] and str(failed_nb) in line[0]
    cell = int(line[0].split(" at cell ")[1].split()[0])
    assert "planned failure" in nb.cells[cell].source and nb.cells[cell].outputs[-1].output_type == "error"
    assert "previous output kept" in line[0]
    assert (out / "_failed" / "w" / "data.csv").read_text() == "x,7.0\n"   # the failed run's files, for a look
    assert nb.metadata.beltvib.status == "failed"


def test_every_run_is_attempted_and_the_good_ones_land(tmp_path, writer):
    bad = template(tmp_path / "bad.ipynb", "raise ValueError('boom')")
    log, err = _execute([Run("good", writer, {"x": 41}, 60), Run("bad", bad, {}, 60)], tmp_path / "out")
    assert err is not None and "bad" in str(err) and "good" not in str(err).split(":", 1)[1]
    out = nbformat.read(str(tmp_path / "out" / "good.ipynb"), as_version=4)
    assert out.cells[1].metadata.get("tags") == ["beltvib-provenance"]
    assert "x = 41.0" in out.cells[1].source
    assert any("x is 41.0" in "".join(o.get("text", "") for o in c.get("outputs", []))
               for c in out.cells if c.cell_type == "code")
    assert not (tmp_path / "out" / "bad.ipynb").exists() and (tmp_path / "out" / "_failed" / "bad.ipynb").exists()


def test_papermill_exception_in_metadata_fails_the_run(tmp_path, writer, monkeypatch):
    """A notebook whose metadata.papermill.exception is set fails even if papermill returned."""
    import papermill

    def fake_execute(src, dst, **kw):
        nb = nbformat.read(src, as_version=4)
        nb.metadata.setdefault("papermill", {})["exception"] = True
        Path(kw["cwd"], "data.csv").write_text("half")
        nbformat.write(nb, dst)

    monkeypatch.setattr(papermill, "execute_notebook", fake_execute)
    log, err = _execute([Run("w", writer, {}, 60)], tmp_path / "out")
    assert err is not None and "metadata.papermill.exception" in str(err)
    assert not (tmp_path / "out" / "w.ipynb").exists() and not (tmp_path / "out" / "w").exists()


def test_interrupt_mid_run_keeps_previous_output(tmp_path, writer, monkeypatch):
    """Ctrl-C during a run (simulated in papermill): the run is not moved in; KeyboardInterrupt propagates."""
    import papermill

    out = tmp_path / "out"
    assert _execute([Run("w", writer, {"x": 1.0}, 60)], out)[1] is None
    good = _tree(out)

    def interrupted(src, dst, **kw):
        Path(kw["cwd"], "data.csv").write_text("trunc")     # half a file ...
        raise KeyboardInterrupt                              # ... then Ctrl-C

    monkeypatch.setattr(papermill, "execute_notebook", interrupted)
    with pytest.raises(KeyboardInterrupt):
        execute([Run("w", writer, {"x": 2.0}, 60)], output=out, log=io.StringIO())
    after = _tree(out)
    assert {k: v for k, v in after.items() if not k.startswith("_failed/")} == good
    assert (out / "_failed" / "w" / "data.csv").read_text() == "trunc"
    assert not list((out / ".staging").glob("*"))


def test_package_edited_during_a_run_fails_it(tmp_path, writer, fake_papermill, monkeypatch):
    """The cache would record the source of the start; a kernel may have imported the edited one."""
    calls = []
    real = cache_module._package_digests

    def digests(*a, **k):
        calls.append(1)
        d = real(*a, **k)
        return {**d, "runs.py": "edited"} if len(calls) > 3 else d   # plan, build, run start: old; run end: new

    monkeypatch.setattr(cache_module, "_package_digests", digests)
    log, err = _execute([Run("w", writer, {}, 60)], tmp_path / "out")
    assert err is not None and "changed while the run executed" in str(err)
    assert not (tmp_path / "out" / "w.ipynb").exists()


def _as_in_a_terminal():
    """The child's Ctrl-C as in a terminal's foreground job: SIGINT at its default.  A child inherits an ignored
    SIGINT (SIG_IGN survives exec, and Python then keeps it ignored): the runner under test would never see the
    Ctrl-C, and the run ran to its end (the test's failure when an earlier test left SIGINT ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _cli(args, **kw):
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "bookrun", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, start_new_session=True, preexec_fn=_as_in_a_terminal, **kw)


def _wait_for(path: Path, proc, seconds=60):
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < seconds, "the run never started"
        time.sleep(0.1)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_signal_mid_run_keeps_previous_output(tmp_path, sig):
    """``bookrun`` interrupted (Ctrl-C to the process group, like a terminal) or killed in a cell."""
    template(tmp_path / "sleeper.ipynb", SLEEPER, SLEEPER_PARAMS)
    marker = tmp_path / "marker"
    m = manifest(tmp_path / "runs.yml", [{"name": "s", "template": "sleeper.ipynb",
                                          "parameters": {"marker": str(marker), "sleep_s": 0.0}}])
    out = tmp_path / "out"
    assert _execute(load_manifest(m), out)[1] is None
    good = _tree(out)
    marker.unlink()
    m = manifest(tmp_path / "runs.yml", [{"name": "s", "template": "sleeper.ipynb",
                                          "parameters": {"marker": str(marker), "sleep_s": 20.0}}])
    proc = _cli(["--manifest", str(m), "s", "--output", str(out), "--serial"])
    _wait_for(marker, proc)
    os.killpg(proc.pid, sig)
    _, stderr = proc.communicate(timeout=60)
    if sig == signal.SIGINT:
        assert proc.returncode == 130, stderr
        assert stderr.strip().splitlines()[-1].startswith("bookrun: interrupted")
        assert "Traceback" not in stderr
    else:
        assert proc.returncode == -signal.SIGKILL
        assert list((out / ".staging").glob("run-s-*")), "the killed run executed elsewhere than beside the output"
    after = _tree(out)
    assert {k: v for k, v in after.items() if not k.startswith(("_failed/", ".staging/"))} == good
    # the next run cleans what a killed runner left and completes
    marker.unlink()
    m = manifest(tmp_path / "runs.yml", [{"name": "s", "template": "sleeper.ipynb",
                                          "parameters": {"marker": str(marker), "sleep_s": 0.5}}])
    log, err = _execute(load_manifest(m), out)
    assert err is None and "parameters changed" in log, log
    assert not list((out / ".staging").glob("*"))
    assert json.loads((out / "s" / "parameters.json").read_text())["sleep_s"] == 0.5


PID_SLEEPER = """
import os, pathlib, time
pathlib.Path(marker + ".tmp").write_text(str(os.getpid()))
os.replace(marker + ".tmp", marker)
time.sleep(sleep_s)
"""


def test_ctrl_c_is_sent_on_to_the_kernel(tmp_path):
    """The runner hands a Ctrl-C to the kernel, as Jupyter's interrupt does: the cell raises KeyboardInterrupt in
    the kernel, papermill ends normally and shuts the kernel down, and nothing is left pending that could print
    after the runner's last line (the race that made the SIGINT test above flaky under load)."""
    template(tmp_path / "pid.ipynb", PID_SLEEPER, SLEEPER_PARAMS)
    marker = tmp_path / "marker"
    m = manifest(tmp_path / "runs.yml", [{"name": "s", "template": "pid.ipynb",
                                          "parameters": {"marker": str(marker), "sleep_s": 30.0}}])
    out = tmp_path / "out"
    proc = _cli(["--manifest", str(m), "s", "--output", str(out), "--serial"])
    _wait_for(marker, proc)
    kernel = int(marker.read_text())
    os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines()[-1].startswith("bookrun: interrupted") and "Traceback" not in stderr, stderr
    nb = nbformat.read(out / "_failed" / "s.ipynb", as_version=4)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert [e.ename for e in errors] == ["KeyboardInterrupt"], errors    # raised in the kernel, in the sleeping cell
    # papermill ran to its end (a KeyboardInterrupt raised in its event loop left both unset: the old race)
    assert nb.metadata.papermill.get("exception") is True
    assert [c.metadata.papermill.get("status") for c in nb.cells if c.cell_type == "code"][-1] == "failed"
    assert "INTERRUPTED at cell" in stderr
    deadline = time.monotonic() + 10
    while _alive(kernel):
        assert time.monotonic() < deadline, "the kernel outlived the runner"
        time.sleep(0.1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


MYST_TEMPLATE = """---
jupytext:
  text_representation:
    extension: .md
    format_name: myst
kernelspec:
  display_name: Python 3
  language: python
  name: python3
---

# A MyST template

Prose between the cells.

```{code-cell} ipython3
:tags: [parameters]

x = 1.0   # a comment with y = 2
```

```{code-cell} ipython3
open("x.txt", "w").write(repr(x))
```
"""


def test_myst_markdown_template_runs_and_plain_papermill_runs_its_output(tmp_path):
    import papermill

    (tmp_path / "notebooks").mkdir()
    (tmp_path / "notebooks" / "md.md").write_text(MYST_TEMPLATE)
    m = manifest(tmp_path / "runs.yml", [])
    assert template_parameters(tmp_path / "notebooks" / "md.md") == {"x": 1.0}
    run = find_run("md", {"x": 3}, manifest=m)
    log, err = _execute([run], tmp_path / "out")
    assert err is None, log
    assert (tmp_path / "out" / run.name / "x.txt").read_text() == "3.0"
    executed = tmp_path / "out" / f"{run.name}.ipynb"
    papermill.execute_notebook(str(executed), str(tmp_path / "again.ipynb"), parameters={"x": 5.0},
                               cwd=str(tmp_path), kernel_name="python3", progress_bar=False)
    assert (tmp_path / "x.txt").read_text() == "5.0"
    # prose edits of the .md re-execute, like any template change
    (tmp_path / "notebooks" / "md.md").write_text(MYST_TEMPLATE.replace("Prose between", "Other prose between"))
    (d,) = plan([find_run("md", {"x": 3}, manifest=m)], tmp_path / "out")
    assert d.execute and d.reason == "template changed"


def _executed_cells(path: Path):
    """(type, source, tags, outputs) of an executed notebook's cells; the provenance cell with its template path
    made suffix-free (it names the template it ran)."""
    nb = nbformat.read(str(path), as_version=4)
    cells = []
    for c in nb.cells:
        source = c.source.replace(str(path.parent.parent), "<root>")
        source = source.replace("t.ipynb", "t.<suffix>").replace("t.md", "t.<suffix>")
        outputs = [{k: v for k, v in o.items() if k != "execution_count"} for o in c.get("outputs", [])]
        cells.append((c.cell_type, source, c.metadata.get("tags", []), outputs))
    return cells


def test_a_myst_template_executes_as_its_ipynb_twin(tmp_path):
    import jupytext

    code = "print('x is', repr(x), 'label', label)\nopen('data.csv', 'w').write(f'x,{x!r}\\n')"
    extra = nbformat.v4.new_markdown_cell("More prose, *tagged*.")
    extra.metadata["tags"] = ["remove-cell"]
    twin = template(tmp_path / "ipynb" / "notebooks" / "t.ipynb", code, WRITER_PARAMS, extra_cells=[extra])
    md = tmp_path / "md" / "notebooks" / "t.md"
    md.parent.mkdir(parents=True)
    md.write_text(jupytext.writes(nbformat.read(str(twin), as_version=4), fmt="md:myst"))
    assert "```{code-cell}" in md.read_text() and '"cells"' not in md.read_text()
    assert template_parameters(md) == template_parameters(twin) == {"x": 1.0, "fail": False, "label": "a"}
    for folder in ("ipynb", "md"):
        m = manifest(tmp_path / folder / "runs.yml", [])
        log, err = _execute([find_run("t", {"x": 2, "label": "b"}, manifest=m)], tmp_path / folder / "out")
        assert err is None, log
    (nb_a,), (nb_b,) = (list((tmp_path / f / "out").glob("*.ipynb")) for f in ("ipynb", "md"))
    assert nb_a.name.startswith("t__label-b_x-2.0-") and nb_b.name.startswith("t__label-b_x-2.0-")
    cells_a, cells_b = _executed_cells(nb_a), _executed_cells(nb_b)
    assert cells_a == cells_b
    assert any(out and "x is 2.0 label b" in out[0].get("text", "") for _, _, _, out in cells_b), cells_b
    assert [tags for _, _, tags, _ in cells_b if tags] == [["beltvib-provenance"], ["parameters", "hide-input"],
                                                          ["injected-parameters", "hide-input"], ["hide-input"],
                                                          ["remove-cell"]]
    csv_a, csv_b = (next((tmp_path / f / "out").glob("*/data.csv")).read_bytes() for f in ("ipynb", "md"))
    assert csv_a == csv_b == b"x,2.0\n"
    # the executed .ipynb of the .md template is a plain notebook: no jupytext metadata, the python3 kernel
    meta = nbformat.read(str(nb_b), as_version=4).metadata
    assert "jupytext" not in meta and meta.kernelspec.name == "python3"


@pytest.mark.parametrize("text, expected", [
    (MYST_TEMPLATE.replace(":tags: [parameters]\n", ""), "cells tagged parameters: none"),
    (MYST_TEMPLATE.replace("open(", "```\n\n```{code-cell} ipython3\n:tags: [parameters]\n\ny = 2\n```\n\n"
                           "```{code-cell} ipython3\nopen("), "cells tagged parameters: 2"),
])
def test_a_malformed_myst_template_is_a_one_line_error(tmp_path, text, expected):
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "notebooks" / "bad.md").write_text(text)
    (tmp_path / "runs.yml").write_text("runs:\n  - name: bad\n    template: notebooks/bad.md\n")
    for args in (["bad"], ["bad", "-p", "x", "2"], ["--all"]):
        proc = _cli(["--manifest", str(tmp_path / "runs.yml"), *args, "--output", str(tmp_path / "out"),
                     "--serial"])
        stdout, stderr = proc.communicate(timeout=120)
        assert proc.returncode == 2, (args, stdout, stderr)
        assert len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr, (args, stderr)
        assert "bad.md is not allowed" in stderr and expected in stderr, (args, stderr)
        assert "exactly one code cell tagged parameters" in stderr
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").glob("*.ipynb"))


def _templates():
    from bookrun.templates import TEMPLATE_SUFFIXES

    return sorted(p for s in TEMPLATE_SUFFIXES for p in (REPO_ROOT / "notebooks").glob(f"*{s}"))


@pytest.mark.parametrize("path", _templates(), ids=lambda p: p.name)
def test_every_template_has_one_parameters_cell_and_no_outputs(path):
    from bookrun.templates import read_template

    nb = read_template(path)
    tagged = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    assert [c.cell_type for c in tagged] == ["code"], f"{path.name}: cells tagged parameters: {len(tagged)}"
    dirty = [i for i, c in enumerate(nb.cells)
             if c.cell_type == "code" and (c.get("outputs") or c.get("execution_count") is not None)]
    assert dirty == [], f"{path.name}: cells {dirty} hold outputs (templates are stored without)"
    assert nb.metadata.kernelspec.name == "python3"


def test_the_check_of_the_templates_fails_on_outputs_and_on_a_missing_parameters_cell(tmp_path):
    t = template(tmp_path / "t.ipynb", "print(1)", "x = 1")
    nb = nbformat.read(str(t), as_version=4)
    nb.cells[3].outputs = [nbformat.v4.new_output("stream", text="1\n")]
    nbformat.write(nb, str(t))
    with pytest.raises(AssertionError, match="hold outputs"):
        test_every_template_has_one_parameters_cell_and_no_outputs(t)
    nb.cells[3].outputs, nb.cells[2].metadata["tags"] = [], []
    nbformat.write(nb, str(t))
    with pytest.raises(AssertionError, match="cells tagged parameters: 0"):
        test_every_template_has_one_parameters_cell_and_no_outputs(t)


# --------------------------------------------------------------------------------------------------
# reader-facing bits of the executed notebooks


def test_provenance_is_a_plain_link_and_code_cells_get_hide_input(tmp_path):
    keep = nbformat.v4.new_code_cell("print('shown')")
    keep.metadata["tags"] = ["remove-input"]
    t = template(tmp_path / "t.ipynb", "y = x", extra_cells=[keep])
    nb = nbformat.read(str(t), as_version=4)
    spec = {"name": "t", "command": "python -m bookrun t", "template_path": "notebooks/t.ipynb",
            "parameters": {"x": 2}, "inputs": {"hash": "h"}, "binder": "https://mybinder.org/v2/gh/o/r/main?labpath=t"}
    nb = executor_module._finish_notebook(nb, spec, "ok")
    prov = nb.cells[1]
    assert prov.metadata.tags == ["beltvib-provenance"]
    assert "![" not in prov.source and "badge" not in prov.source and "](https://mybinder.org/v2/gh/o/r/" in prov.source
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert [c.metadata.tags for c in code] == [["parameters", "hide-input"], ["hide-input"], ["remove-input"]]


# --------------------------------------------------------------------------------------------------
# the content cache


@pytest.fixture
def project(tmp_path):
    """Two runs on tiny templates, a stand-in package folder and requirements file."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "model.py").write_text("A = 1\n")
    (pkg / "__init__.py").write_text("")
    req = tmp_path / "requirements.txt"
    req.write_text("numpy==2.4.6\n")
    a = template(tmp_path / "a.ipynb", WRITER, WRITER_PARAMS, prose="Prose of a.")
    b = template(tmp_path / "b.ipynb", WRITER, WRITER_PARAMS, prose="Prose of b.")
    return {"root": tmp_path, "pkg": pkg, "req": req, "a": a, "b": b, "out": tmp_path / "out"}


def _build(project, params_b=None, **kw):
    runs = [Run("a", project["a"], {}, 60), Run("b", project["b"], params_b or {}, 60)]
    log, err = _execute(runs, project["out"], source_dir=project["pkg"], requirements=project["req"], **kw)
    assert err is None, log
    stamps = {n: (project["out"] / n / "stamp.txt").read_text() for n in ("a", "b")}
    return log, stamps


def _reasons(log):
    out = {}
    for line in log.splitlines():
        for n in ("a", "b"):
            if f"] {n}: execute (" in line or f"] {n}: reused (" in line:
                out[n] = line.split(f"] {n}: ", 1)[1]
    return out


def test_cache_reuses_and_invalidates_by_content(project, fake_papermill):
    log, s0 = _build(project)
    assert _reasons(log) == {"a": "execute (no previous output)", "b": "execute (no previous output)"}

    log, s1 = _build(project)                                      # no change: both reused, nothing rewritten
    assert _reasons(log) == {"a": "reused (inputs unchanged)", "b": "reused (inputs unchanged)"} and s1 == s0

    template(project["a"], WRITER, WRITER_PARAMS, prose="Prose of a, edited.")   # prose of one template
    log, s2 = _build(project)
    assert _reasons(log) == {"a": "execute (template changed)", "b": "reused (inputs unchanged)"}
    assert s2["a"] != s1["a"] and s2["b"] == s1["b"]

    (project["pkg"] / "model.py").write_text("A = 2\n")           # the package: every run
    log, s3 = _build(project)
    assert _reasons(log) == {"a": "execute (package changed: beltvib/model.py)",
                             "b": "execute (package changed: beltvib/model.py)"}
    assert s3["a"] != s2["a"] and s3["b"] != s2["b"]

    log, s4 = _build(project, params_b={"x": 2.0})               # a parameter of one run
    assert _reasons(log) == {"a": "reused (inputs unchanged)", "b": "execute (parameters changed)"}
    assert s4["a"] == s3["a"] and s4["b"] != s3["b"]

    project["req"].write_text("numpy==2.4.7\n")                   # the pinned requirements: every run
    log, s5 = _build(project, params_b={"x": 2.0})
    assert _reasons(log) == {"a": "execute (requirements.txt changed)", "b": "execute (requirements.txt changed)"}

    log, s6 = _build(project, params_b={"x": 2.0}, force=True)    # --force
    assert _reasons(log) == {"a": "execute (forced)", "b": "execute (forced)"} and s6["a"] != s5["a"]

    (project["out"] / "b" / "inputs.json").unlink()               # a folder without its hash: not trusted
    log, _ = _build(project, params_b={"x": 2.0})
    assert _reasons(log)["b"] == "execute (no previous output)" and _reasons(log)["a"].startswith("reused")


def test_cache_distrusts_a_notebook_and_folder_from_different_runs(project, fake_papermill):
    _build(project)
    nb = project["out"] / "a.ipynb"
    data = json.loads(nb.read_text())
    data["metadata"]["beltvib"]["inputs_hash"] = "0" * 64        # as after a crash between the two renames
    nb.write_text(json.dumps(data))
    log, _ = _build(project)
    assert _reasons(log)["a"] == "execute (previous output incomplete)"


def test_cache_key_covers_the_runs_yml_entry_and_the_real_package(tmp_path, writer):
    run = Run("w", writer, {}, 60, entry={"name": "w", "template": "writer.ipynb", "timeout": 60})
    longer = Run("w", writer, {}, 120, entry={"name": "w", "template": "writer.ipynb", "timeout": 120})
    k1, k2 = runs_module.run_inputs(run), runs_module.run_inputs(longer)
    assert k1["hash"] != k2["hash"] and cache_module._why(k1, k2) == "runs.yml entry changed"
    assert "runs.py" not in k1["inputs"]["package"] and "theory/response.py" in k1["inputs"]["package"]
    assert k1["inputs"]["requirements"] == hashlib.sha256((REPO_ROOT / "requirements.txt").read_bytes()).hexdigest()
    (d,) = plan([run], tmp_path / "none")
    assert d.execute and d.reason == "no previous output"


def test_cache_re_executes_an_output_deleted_or_edited_by_hand(project, fake_papermill):
    """Issue #20: a deleted or edited output file was reported "reused (inputs unchanged)"."""
    _, s0 = _build(project)
    assert json.loads((project["out"] / "a" / "outputs.json").read_text())["a/data.csv"] == \
        hashlib.sha256(b"fake").hexdigest()
    (project["out"] / "a" / "data.csv").unlink()
    (project["out"] / "b" / "data.csv").write_text("edited")
    log, s1 = _build(project)
    assert _reasons(log) == {"a": "execute (output missing: a/data.csv)", "b": "execute (output changed: b/data.csv)"}
    assert (project["out"] / "a" / "data.csv").read_text() == "fake" and s1["a"] != s0["a"]
    nb = project["out"] / "b.ipynb"
    nb.write_text(nb.read_text().replace("Prose of b.", "Prose of b, edited by hand."))
    log, _ = _build(project)
    assert _reasons(log) == {"a": "reused (inputs unchanged)", "b": "execute (output changed: b.ipynb)"}
    (project["out"] / "a" / "outputs.json").unlink()                # an output from before the record
    log, _ = _build(project)
    assert _reasons(log)["a"] == "execute (no record of its output files (a/outputs.json))"
    assert _reasons(_build(project)[0]) == {"a": "reused (inputs unchanged)", "b": "reused (inputs unchanged)"}


def test_cache_key_holds_the_kernels_beltvib_and_matplotlib_configuration(tmp_path, writer, monkeypatch):
    """Issue #20: a kernel importing another beltvib (PYTHONPATH) or another matplotlibrc (MATPLOTLIBRC) reused
    stale outputs.  The key holds what the kernel imports: that beltvib's path and source, and the matplotlib
    configuration (matplotlib_fname()'s content and the MATPLOTLIBRC/MPL* variables)."""
    for var in ("PYTHONPATH", "MATPLOTLIBRC", "MPLCONFIGDIR", "MPLBACKEND"):
        monkeypatch.delenv(var, raising=False)
    run = Run("w", writer, {}, 60)
    k0 = runs_module.run_inputs(run)
    assert k0["inputs"]["kernel"]["beltvib"]["path"] == "beltvib"          # this repository's package
    other = tmp_path / "elsewhere"
    (other / "beltvib").mkdir(parents=True)
    (other / "beltvib" / "__init__.py").write_text("A = 1\n")
    monkeypatch.setenv("PYTHONPATH", str(other))
    k1 = runs_module.run_inputs(run)
    assert k1["hash"] != k0["hash"] and k1["inputs"]["package"] == k0["inputs"]["package"]
    assert cache_module._why(k0, k1) == f"the kernel's beltvib changed: beltvib -> {other / 'beltvib'}"
    (other / "beltvib" / "__init__.py").write_text("A = 2\n")              # the same path, other content
    k2 = runs_module.run_inputs(run)
    assert k2["hash"] != k1["hash"] and cache_module._why(k1, k2).startswith("the kernel's beltvib changed: its source")
    monkeypatch.delenv("PYTHONPATH")
    rc = tmp_path / "matplotlibrc"
    rc.write_text("lines.linewidth: 3\n")
    monkeypatch.setenv("MATPLOTLIBRC", str(rc))
    k3 = runs_module.run_inputs(run)
    assert k3["hash"] != k0["hash"]
    assert cache_module._why(k0, k3) == "matplotlib configuration changed (matplotlibrc, MATPLOTLIBRC/MPL* variables)"
    rc.write_text("lines.linewidth: 4\n")
    k4 = runs_module.run_inputs(run)
    assert cache_module._why(k3, k4) == "matplotlib configuration changed (matplotlibrc)"
    monkeypatch.delenv("MATPLOTLIBRC")
    assert runs_module.run_inputs(run)["hash"] == k0["hash"]


def test_cache_key_holds_the_kernels_python_version(tmp_path, writer, monkeypatch):
    """A .venv of another Python (make test PYTHON=python3.13) must re-execute, not reuse the outputs of 3.11."""
    import platform

    from bookrun import kernel

    run = Run("w", writer, {}, 60)
    k0 = runs_module.run_inputs(run)
    assert k0["inputs"]["kernel"]["python"] == platform.python_version()   # the kernel is this venv's Python
    probed = {key: dict(value, python="3.99.0") for key, value in kernel._PROBED.items()}
    monkeypatch.setattr(kernel, "_PROBED", probed)
    k1 = runs_module.run_inputs(run)
    assert k1["hash"] != k0["hash"]
    assert cache_module._why(k0, k1) == f"the kernel's Python changed: {platform.python_version()} -> 3.99.0"


def test_the_kernel_imports_the_beltvib_the_cache_hashes(tmp_path, monkeypatch):
    """The probe of the cache key asks the kernel's Python in the kernel's environment: a real kernel agrees."""
    from bookrun.executor import kernel_imports

    other = tmp_path / "elsewhere"
    (other / "beltvib").mkdir(parents=True)
    (other / "beltvib" / "__init__.py").write_text("")
    monkeypatch.setenv("PYTHONPATH", str(other))
    t = template(tmp_path / "where.ipynb", "import beltvib, matplotlib\n"
                 "open('where.txt', 'w').write(beltvib.__file__ + '\\n' + matplotlib.matplotlib_fname())")
    log, err = _execute([Run("where", t, {}, 60)], tmp_path / "out")
    assert err is None, log
    seen = kernel_imports()
    where = (tmp_path / "out" / "where" / "where.txt").read_text().splitlines()
    assert where == [seen["beltvib"], seen["matplotlibrc"]]
    assert seen["beltvib"] == str(other / "beltvib" / "__init__.py")


# --------------------------------------------------------------------------------------------------
# Dask


def test_dask_gives_the_same_bytes_as_serial(tmp_path):
    code = """
import numpy as np
np.savetxt("data.csv", np.linspace(0, x, 5), fmt="%.17g")
print("x is", repr(x), label)
"""
    t = template(tmp_path / "t.ipynb", code, WRITER_PARAMS)
    bad = template(tmp_path / "bad.ipynb", "raise ValueError('boom')")
    runs = [Run("one", t, {"x": 1.5}, 60), Run("two", t, {"x": 2.5, "label": "b"}, 60), Run("bad", bad, {}, 60)]
    log, err = _execute(runs, tmp_path / "dask", workers=2)
    assert err is not None and "bad (cell" in str(err) and "one" not in str(err), log
    assert "local Dask cluster of 2" in log and log.count(": running on tcp://") == 3
    assert [ln for ln in log.splitlines() if "FAILED" in ln][0].startswith("[3/3] bad: FAILED at cell 3")
    log_serial, err = _execute(runs, tmp_path / "serial", workers=1)
    assert err is not None and "Dask" not in log_serial
    dask_files, serial_files = _tree(tmp_path / "dask"), _tree(tmp_path / "serial")
    for name in ("one.ipynb", "two.ipynb", "one/data.csv", "two/parameters.json", "one/inputs.json",
                 "_failed/bad.ipynb"):
        assert name in dask_files
    log_of_kernel = "_failed/bad/kernel-stderr.txt"   # the kernel process's own messages: not a result
    dask_files.pop(log_of_kernel, None), serial_files.pop(log_of_kernel, None)
    assert dask_files == serial_files


MAP_IN_A_KERNEL = """
import warnings
from beltvib.studies import maps
from bookrun.kernel import kernel_worker, resolve_scheduler
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    vm = maps.validity_map(maps.MapSettings([400.0], [25.0], [1.0], gamma_span=(0.18, 0.34), hb_modes=2,
                                            hb_harmonics=1, mm_order=0, n_gamma=11, hb_refine=(0, 2)),
                           scheduler=resolve_scheduler(), own_worker=kernel_worker())
open("said.txt", "w").write("\\n".join(str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)))
"""


def test_a_one_worker_cluster_named_for_worker_and_client_does_not_deadlock(tmp_path, monkeypatch):
    """Issue #20: with BELTVIB_SCHEDULER set for the worker and the client, `bookrun validity_maps` on a
    one-worker cluster hung: the kernel held the worker's only thread and sent the map's tasks to it.  The kernel
    now learns its worker (BELTVIB_DASK_WORKER) and computes the map serially, saying so."""
    import socket

    from distributed import LocalCluster

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    monkeypatch.setenv("BELTVIB_SCHEDULER", address)          # inherited by the worker (and its kernels) and the CLI
    t = template(tmp_path / "map.ipynb", MAP_IN_A_KERNEL, "x = 0")
    m = manifest(tmp_path / "runs.yml", [{"name": "map", "template": t.name}])
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, scheduler_port=port,
                      dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False},
                      worker_dashboard_address=None) as cluster:
        assert cluster.scheduler_address == address
        try:
            r = subprocess.run([sys.executable, "-m", "bookrun", "--manifest", str(m), "--all", "--output",
                                str(tmp_path / "out")], capture_output=True, text=True, timeout=240)
        except subprocess.TimeoutExpired:
            pytest.fail("deadlock: the run waited for the worker thread it occupies")
    assert r.returncode == 0 and f"1 run(s) on scheduler {address}" in r.stderr, r.stderr
    said = (tmp_path / "out" / "map" / "said.txt").read_text()
    assert "runs serially" in said and "no free worker thread" in said, said


def test_cost_hint_is_checked_and_not_part_of_the_cache_key(tmp_path, writer):
    m = manifest(tmp_path / "runs.yml", [{"name": "w", "template": "writer.ipynb", "cost": 12}])
    (run,) = load_manifest(m)
    assert run.cost == 12.0 and find_run("w", {"x": 2.0}, manifest=m).cost == 12.0
    m2 = manifest(tmp_path / "runs2.yml", [{"name": "w", "template": "writer.ipynb", "cost": 99.5}])
    (run2,) = load_manifest(m2)
    assert runs_module.run_inputs(run)["hash"] == runs_module.run_inputs(run2)["hash"]   # a hint: no re-execution
    for bad in (-1, 0, "long", True):
        m3 = manifest(tmp_path / "runs3.yml", [{"name": "w", "template": "writer.ipynb", "cost": bad}])
        with pytest.raises(ValueError, match=f"run 'w': cost = {bad!r} is not allowed"):
            load_manifest(m3)


def test_dask_starts_the_longest_runs_first(tmp_path):
    """Clean build (no recorded durations): the cost hints order the runs; 2 workers start the 2 longest."""
    t = template(tmp_path / "t.ipynb", WRITER, WRITER_PARAMS)
    runs = [Run("short", t, {"x": 1.0}, 60, cost=1.0), Run("long", t, {"x": 2.0}, 60, cost=100.0),
            Run("mid", t, {"x": 3.0}, 60, cost=50.0)]
    log, err = _execute(runs, tmp_path / "out", workers=2)
    assert err is None, log
    started = [ln.split("] ", 1)[1].split(":")[0] for ln in log.splitlines() if ": running on tcp://" in ln]
    assert sorted(started[:2]) == ["long", "mid"] and started[2] == "short", log
    progress = [ln for ln in log.splitlines() if ln.startswith("[")]   # then the build's timings
    assert progress[-1].endswith("(build: 0 running, 3 done, 0 failed, 0 waiting)"), log
    # the durations now recorded take the place of the hints
    assert set(json.loads((tmp_path / "out" / ".durations.json").read_text())["runs"]) == {"short", "long", "mid"}


def test_dask_list_scheduling_gives_a_free_worker_the_next_run(tmp_path):
    """One run per worker at a time, the next to whichever worker frees first: while the longest run holds one
    worker, the other takes every other run (Dask alone had fixed each worker's queue when the runs were submitted)."""
    t = template(tmp_path / "t.ipynb", "import time\ntime.sleep(s)", "s = 0.0")
    runs = [Run("long", t, {"s": 20.0}, 120, cost=100.0)] + \
        [Run(n, t, {"s": 0.0}, 120, cost=c) for n, c in (("b", 90.0), ("c", 10.0), ("d", 5.0))]
    log, err = _execute(runs, tmp_path / "out", workers=2)
    assert err is None, log
    where = {ln.split("] ", 1)[1].split(":")[0]: ln.split("running on ", 1)[1].split()[0]
             for ln in log.splitlines() if ": running on tcp://" in ln}
    assert where["b"] == where["c"] == where["d"] != where["long"], log
    assert all(" 3 running" not in ln for ln in log.splitlines()), log


def test_workers_validated(tmp_path, writer):
    with pytest.raises(ValueError, match="workers = 0"):
        execute([Run("w", writer)], output=tmp_path, workers=0)


@pytest.mark.slow
def test_same_inputs_same_csv_bytes(tmp_path):
    """Determinism: a figure template executed twice writes byte-identical CSV files."""
    run = find_run("fig3_full_vs_quasistatic")
    outs = []
    for i in range(2):
        execute([run], output=tmp_path / f"run{i}", log=io.StringIO())
        csvs = sorted((tmp_path / f"run{i}" / run.name).glob("*.csv"))
        assert csvs, "the template wrote no CSV"
        outs.append({p.name: p.read_bytes() for p in csvs})
    assert outs[0] == outs[1]


@pytest.mark.parametrize("message, attempts, ok", [
    ("Kernel died before replying to kernel_info", 1, True),     # started again: the run succeeds
    ("Kernel died before replying to kernel_info", 3, False),    # every attempt dies: the run fails
    ("Kernel didn't respond in 60 seconds", 1, True),            # a kernel that never answered: the same
    ("Kernel is dead", 1, False)])                               # any other error: no second start
def test_a_kernel_that_dies_before_it_runs_anything_is_started_again(tmp_path, monkeypatch, writer, message,
                                                                     attempts, ok):
    import papermill

    calls = []

    def flaky(src, dst, **kw):
        calls.append(1)
        if len(calls) <= attempts:
            raise RuntimeError(message)
        Path(kw["cwd"], "stamp.txt").write_text("x")
        Path(kw["cwd"], "data.csv").write_text("fake")
        nbformat.write(nbformat.read(src, as_version=4), dst)

    monkeypatch.setattr(papermill, "execute_notebook", flaky)
    run = Run("flaky", writer, {}, 60)
    if ok:
        execute([run], output=tmp_path / "out", log=io.StringIO())
        assert len(calls) == attempts + 1 and (tmp_path / "out" / "flaky" / "data.csv").exists()
    else:
        with pytest.raises(RunFailed, match="flaky"):
            execute([run], output=tmp_path / "out", log=io.StringIO())
        assert len(calls) == min(attempts, executor_module._KERNEL_START_ATTEMPTS)


def test_a_kernel_importing_another_checkouts_package_is_warned_about(tmp_path):
    from bookrun.cli import foreign_package_warning
    from bookrun.manifest import REPO_ROOT

    assert foreign_package_warning(str(REPO_ROOT / "beltvib" / "__init__.py")) is None
    other = tmp_path / "beltvib" / "__init__.py"
    text = foreign_package_warning(str(other))
    assert text is not None and str(tmp_path / "beltvib") in text and f"PYTHONPATH={REPO_ROOT}" in text
    assert foreign_package_warning() is None         # this checkout's kernel imports this checkout's package

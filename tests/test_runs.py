"""The papermill runner: a failing notebook fails the run; a good one gets its provenance cell."""
import nbformat
import pytest

from beltvib.runs import Run, RunFailed, execute, find_run, load_manifest


def _template(path, code):
    nb = nbformat.v4.new_notebook()
    params = nbformat.v4.new_code_cell("x = 1")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [nbformat.v4.new_markdown_cell("# Title"), params, nbformat.v4.new_code_cell(code)]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, str(path))
    return path


def test_failing_notebook_raises_and_good_one_passes(tmp_path):
    good = _template(tmp_path / "good.ipynb", "y = x + 1\nprint(y)")
    bad = _template(tmp_path / "bad.ipynb", "raise RuntimeError('boom')")
    with pytest.raises(RunFailed, match="bad"):
        execute([Run("good", good, {"x": 41}, 60), Run("bad", bad, {}, 60)], output=tmp_path / "out")
    out = nbformat.read(str(tmp_path / "out" / "good.ipynb"), as_version=4)
    assert out.cells[1].metadata.get("tags") == ["beltvib-provenance"]
    assert "x = 41" in out.cells[1].source
    assert any("42" in "".join(o.get("text", "") for o in c.get("outputs", [])) for c in out.cells if c.cell_type == "code")


def test_manifest_is_valid_and_every_run_has_a_toc_entry():
    import yaml

    from beltvib.runs import REPO_ROOT

    runs = load_manifest()
    assert runs, "runs.yml lists no run"
    toc = (REPO_ROOT / "_toc.yml").read_text()
    for r in runs:
        assert f"book/generated/{r.name}" in toc, f"run {r.name} is not in _toc.yml"
        nb = nbformat.read(str(r.template), as_version=4)
        assert any("parameters" in c.metadata.get("tags", []) for c in nb.cells)
        assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), f"{r.template} has outputs"
    assert yaml.safe_load(toc)["root"] == "book/intro"


def test_find_run_overrides_get_a_new_name():
    r = find_run("viscoelastic_damping", {"Ee": 600, "Ev": 30})
    assert r.name == "viscoelastic_damping__Ee-600_Ev-30" and r.parameters["Ee"] == 600
    with pytest.raises(ValueError, match="allowed"):
        find_run("no_such_run")


def test_same_inputs_same_csv_bytes(tmp_path):
    """Determinism: a figure template executed twice writes byte-identical CSV files."""
    run = find_run("fig3_full_vs_quasistatic")
    outs = []
    for i in range(2):
        execute([run], output=tmp_path / f"run{i}")
        csvs = sorted((tmp_path / f"run{i}" / run.name).glob("*.csv"))
        assert csvs, "the template wrote no CSV"
        outs.append({p.name: p.read_bytes() for p in csvs})
    assert outs[0] == outs[1]

"""The README's ten-line example runs as printed."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_readme_example_runs(tmp_path, monkeypatch, capsys):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "README has no python example"
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks[0], "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "(301, 3)" in out and (tmp_path / "response.csv").exists()
    assert "make test" in text and "make book" in text


def test_readme_solver_example_runs(tmp_path, monkeypatch):
    """The second example: one problem, one options object, as printed."""
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    assert len(blocks) >= 2 and "BeltProblem" in blocks[1]
    monkeypatch.chdir(tmp_path)
    names = {}
    exec(compile(blocks[1], "README.md", "exec"), names)
    assert names["curve"].converged and names["curve"].model == "quasi-static"
    assert names["state"].converged and names["state"].model.model == "quasi-static"

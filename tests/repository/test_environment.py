"""The environment files: every dependency pinned exactly, environment.yml mirrors requirements.txt."""
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]


def _requirements():
    lines = [line.strip() for line in (ROOT / "requirements.txt").read_text().splitlines()]
    return [line for line in lines if line and not line.startswith("#")]


def test_requirements_pinned_exactly():
    reqs = _requirements()
    assert reqs and all("==" in r for r in reqs), [r for r in reqs if "==" not in r]
    names = {r.split("==")[0].lower() for r in reqs}
    for needed in ("jupyter-book", "numpy", "scipy", "matplotlib", "papermill", "pytest", "hypothesis", "sympy",
                   "tqdm"):
        assert needed in names
    assert "jupyter-book==1.0.4.post1" in reqs


def test_environment_yml_mirrors_requirements():
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    pip = next(d for d in env["dependencies"] if isinstance(d, dict))["pip"]
    assert sorted(pip) == sorted(_requirements())
    assert "python>=3.11,<3.14" in env["dependencies"]   # the versions the pins are checked on: 3.11, 3.12, 3.13

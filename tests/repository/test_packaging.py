"""A repository people can cite and reuse: one version everywhere, LICENSE, CITATION.cff, CHANGELOG.md, extras
that name everything the package, the notebooks and the tests import, pins complete for the running Python, and
the Makefile's choice of Python (issue #20)."""
from __future__ import annotations

import ast
import datetime
import functools
import importlib.metadata as md
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml
from packaging.markers import default_environment
from packaging.requirements import Requirement

import beltvib
from beltvib import _version
from bookrun.templates import read_template

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = PYPROJECT["project"]


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


# --- the version ------------------------------------------------------------------------------------------------

def test_version_is_written_once():
    assert re.fullmatch(r"\d+\.\d+\.\d+", _version.__version__)
    assert beltvib.__version__ == _version.__version__
    assert "version" not in PROJECT and PROJECT["dynamic"] == ["version"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "beltvib._version.__version__"}
    typed = [p.name for p in sorted((ROOT / "beltvib").glob("*.py")) if p.name != "_version.py"
             and re.search(r"^\s*__version__\s*=", p.read_text(), flags=re.M)]
    assert typed == []
    # the installed metadata (pip install -e . in .venv) says the same
    assert md.version("beltvib") == beltvib.__version__


def test_cli_prints_the_version(capsys):
    from beltvib.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out == f"beltvib {beltvib.__version__}\n"
    done = subprocess.run([sys.executable, "-m", "beltvib", "--version"], capture_output=True, text=True,
                          cwd=ROOT, timeout=60)
    assert (done.returncode, done.stdout, done.stderr) == (0, f"beltvib {beltvib.__version__}\n", "")
    script = Path(sys.executable).with_name("beltvib")   # the console script of [project.scripts]
    if script.exists():
        done = subprocess.run([str(script), "--version"], capture_output=True, text=True, timeout=60)
        assert (done.returncode, done.stdout) == (0, f"beltvib {beltvib.__version__}\n")


# --- licence, citation, changelog ----------------------------------------------------------------------------

def test_license_is_mit_in_spdx_form():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n")
    year = re.search(r"^Copyright \(c\) (\d{4}) beltvib contributors$", text, flags=re.M)
    assert year and 2026 <= int(year.group(1)) <= datetime.date.today().year
    assert "THE SOFTWARE IS PROVIDED \"AS IS\", WITHOUT WARRANTY OF ANY KIND" in text
    assert PROJECT["license"] == "MIT" and PROJECT["license-files"] == ["LICENSE"]
    # the SPDX string needs setuptools >= 77 (PEP 639), both where pyproject builds and in the pinned .venv
    assert PYPROJECT["build-system"]["requires"] == ["setuptools>=77"]
    pinned = next(r for r in _pins() if r.name == "setuptools")
    assert int(str(pinned.specifier).removeprefix("==").split(".")[0]) >= 77
    assert md.metadata("beltvib")["License-Expression"] == "MIT"


def _bib_entry(key: str) -> dict:
    text = (ROOT / "book" / "references.bib").read_text()
    body = re.search(r"@article\{" + key + r",(.*?)\n\}", text, flags=re.S).group(1)
    return {k: re.sub(r"[{}]", "", v) for k, v in re.findall(r"(\w+)\s*=\s*\{(.*)\},?\s*$", body, flags=re.M)}


def test_citation_cff_names_this_version_and_the_paper():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["version"] == beltvib.__version__ and cff["license"] == "MIT"
    assert cff["authors"] == [{"name": "beltvib contributors"}]
    assert cff["date-released"] == _changelog_releases()[0][1]
    # the paper, as in the book's bibliography (book/references.bib): the same authors, journal, volume, pages, year
    paper = next(r for r in cff["references"] if r["type"] == "article")
    bib = _bib_entry("zhang1998part2")
    assert paper["title"].lower() == bib["title"].lower()
    assert paper["journal"] == bib["journal"]
    assert (paper["volume"], paper["issue"], paper["year"]) == (int(bib["volume"]), int(bib["number"]),
                                                                int(bib["year"]))
    assert f"{paper['start']}--{paper['end']}" == bib["pages"]
    authors = [f"{a['family-names']}, {a['given-names']}" for a in paper["authors"]]
    assert " and ".join(authors) == bib["author"]


def _changelog_releases() -> list[tuple[str, str]]:
    text = (ROOT / "CHANGELOG.md").read_text()
    return re.findall(r"^## \[(\d+\.\d+\.\d+)\] - (\d{4}-\d{2}-\d{2})$", text, flags=re.M)


def test_changelog_leads_with_this_version():
    releases = _changelog_releases()
    assert releases and releases[0][0] == beltvib.__version__
    versions = [tuple(map(int, v.split("."))) for v, _ in releases]
    assert versions == sorted(versions, reverse=True) and len(set(versions)) == len(versions)
    for _, day in releases:
        datetime.date.fromisoformat(day)
    text = (ROOT / "CHANGELOG.md").read_text()
    assert "Keep a Changelog" in text and "### Fixed" in text and "### Added" in text


# --- dependencies and extras ---------------------------------------------------------------------------------

def _pins() -> list[Requirement]:
    lines = [line.strip() for line in (ROOT / "requirements.txt").read_text().splitlines()]
    return [Requirement(line) for line in lines if line and not line.startswith("#")]


def _extra(name: str) -> set[str]:
    """The distributions of extra ``name``, with ``beltvib[other]`` entries expanded."""
    out = set()
    for spec in PROJECT["optional-dependencies"][name]:
        req = Requirement(spec)
        if _norm(req.name) == "beltvib":
            for other in req.extras:
                out |= _extra(other)
        else:
            out.add(_norm(req.name))
    return out


def _local_modules() -> set[str]:
    names = {"beltvib", "bookrun", "conftest"}
    for folder in ("tests", "book/_ext", "benchmarks"):
        names |= {p.stem for p in (ROOT / folder).rglob("*.py")}
    return names


def _imports_of_source(source: str) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


def _imports(*folders: str) -> dict[str, set[str]]:
    """Third-party top-level modules imported under ``folders`` (``.py`` files and notebook code cells): by file."""
    found = {}
    for folder in folders:
        for path in sorted((ROOT / folder).rglob("*") if folder == "tests" else (ROOT / folder).glob("*")):
            if path.suffix == ".py":
                mods = _imports_of_source(path.read_text())
            elif path.suffix == ".ipynb" or (path.suffix == ".md" and folder == "notebooks"):  # MyST notebooks
                code = [c.source for c in read_template(path).cells if c.cell_type == "code"]
                mods = set().union(*[_imports_of_source("\n".join(line for line in c.splitlines()
                                                                    if not line.lstrip().startswith(("%", "!"))))
                                     for c in code])
            else:
                continue
            mods -= set(sys.stdlib_module_names) | _local_modules() | {"__future__"}
            if mods:
                found[path.relative_to(ROOT).as_posix()] = mods
    return found


@functools.lru_cache(maxsize=1)
def _distributions_of_modules() -> dict[str, list[str]]:
    return md.packages_distributions()


def _uncovered(found: dict[str, set[str]], allowed: set[str]) -> list[str]:
    dists = _distributions_of_modules()
    missing = []
    for where, mods in found.items():
        for mod in sorted(mods):
            names = {_norm(d) for d in dists.get(mod, [])}
            if not names & allowed:
                missing.append(f"{where}: import {mod} (distribution {sorted(names) or 'not installed'})")
    return missing


def test_scanner_finds_imports_in_files_and_notebooks():
    found = _imports("notebooks", "tests")
    assert {"IPython", "myst_nb"} <= found["notebooks/viscoelastic_damping.md"]   # a MyST template
    assert {"yaml", "pytest"} <= found["tests/repository/test_packaging.py"]
    assert not any("beltvib" in mods or "os" in mods for mods in found.values())
    # the check itself fails on an extra that lacks a distribution the code imports
    assert _uncovered({"x.py": {"yaml", "numpy"}}, {"numpy"}) == ["x.py: import yaml (distribution ['pyyaml'])"]


def test_extras_name_everything_the_package_the_book_and_the_tests_import():
    base = {_norm(Requirement(r).name) for r in PROJECT["dependencies"]}
    book, test = _extra("book"), _extra("test")
    assert book <= test, "the test extra includes the book extra (tests execute the notebooks)"
    assert _uncovered(_imports("beltvib", "notebooks", "book/_ext"), base | book) == []
    assert _uncovered(_imports("tests", "benchmarks"), base | test) == []
    # what the book runs rather than imports: jupyter-book builds it, ipykernel is the notebooks' kernel,
    # django-static-mathjax serves MathJax offline (make mathjax), papermill executes runs.yml
    assert {"jupyter-book", "ipykernel", "django-static-mathjax", "papermill"} <= book


def test_every_dependency_and_extra_is_pinned():
    pinned = {_norm(r.name) for r in _pins()}
    named = {_norm(Requirement(r).name) for r in PROJECT["dependencies"]} | _extra("book") | _extra("test")
    assert sorted(named - pinned) == []


def test_pins_are_complete_for_this_python():
    """Every pin that applies to the running Python is installed at its version, and everything those
    distributions require (here, with their markers) is pinned too: on Python 3.12 papermill asks for aiohttp,
    which the 3.11 pins had left out."""
    env = default_environment()
    pins = {_norm(r.name): r for r in _pins()}
    applicable = {n: r for n, r in pins.items() if r.marker is None or r.marker.evaluate(env)}
    wrong = []
    for name, req in applicable.items():
        try:
            have = md.version(req.name)
        except md.PackageNotFoundError:
            have = None
        if have is None or not req.specifier.contains(have, prereleases=True):
            wrong.append(f"{req} (installed: {have})")
    assert wrong == []
    unpinned, todo, seen = set(), [(n, frozenset()) for n in applicable], set()
    while todo:
        name, extras = todo.pop()
        if (name, extras) in seen:
            continue
        seen.add((name, extras))
        for spec in md.requires(name) or []:
            req = Requirement(spec)
            if req.marker is not None and not any(req.marker.evaluate({**env, "extra": e})
                                                  for e in (extras or {""})):
                continue
            dep = _norm(req.name)
            if dep not in applicable:
                unpinned.add(f"{dep} (required by {name})")
            else:
                todo.append((dep, frozenset(req.extras)))
    assert sorted(unpinned) == []


# --- the Makefile's Python -------------------------------------------------------------------------------------

def _fake_pythons(tmp_path, working: dict[str, str]) -> Path:
    """A folder of python3.11/3.12/3.13: those in ``working`` run the real interpreter as that version would
    answer; the others fail like a pyenv shim of a version that is not activated."""
    folder = tmp_path / "bin"
    folder.mkdir()
    for name in ("python3.11", "python3.12", "python3.13"):
        path = folder / name
        if name in working:
            path.write_text(f"#!/bin/sh\nexec {working[name]} \"$@\"\n")
        else:
            path.write_text(f"#!/bin/sh\necho \"pyenv: {name}: command not found\" >&2\nexit 127\n")
        path.chmod(0o755)
    return folder


def _make(folder: Path, *args: str):
    env = {**os.environ, "PATH": f"{folder}:/usr/bin:/bin"}
    env.pop("PYTHON", None)
    env.pop("VENV", None)
    env.pop("MAKEFLAGS", None)
    return subprocess.run(["make", "-C", str(ROOT), *args], capture_output=True, text=True, env=env, timeout=120)


@pytest.mark.skipif(not Path("/usr/bin/make").exists(), reason="needs make")
def test_makefile_takes_the_newest_python_that_runs(tmp_path):
    real = sys.executable
    folder = _fake_pythons(tmp_path, {"python3.11": real, "python3.12": real})   # python3.13: a dead shim
    done = _make(folder, "-n", "test", "VENV=.venv-fake")
    assert done.returncode == 0, done.stderr
    assert "python3.12 -m venv .venv-fake" in done.stdout and "python3.13 -m venv" not in done.stdout
    # PYTHON= wins over the search
    done = _make(folder, "-n", "test", "PYTHON=python3.11", "VENV=.venv-fake")
    assert "python3.11 -m venv .venv-fake" in done.stdout
    # an existing environment keeps its interpreter (no PYTHON=): `make book` after `make test PYTHON=...`
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    (venv / "bin" / "python").symlink_to(real)
    done = _make(folder, "-n", "test", f"VENV={venv}")
    assert done.returncode == 0 and f"{venv}/bin/python -m pytest" in done.stdout
    assert "python3.12 -m venv" not in done.stdout
    # none runs: one clear line and exit status 2, before anything is created
    (tmp_path / "none").mkdir()
    done = _make(_fake_pythons(tmp_path / "none", {}), "test", "VENV=.venv-fake")
    assert done.returncode == 2 and not (ROOT / ".venv-fake").exists()
    assert "error: no Python 3.11, 3.12 or 3.13 found" in done.stdout + done.stderr

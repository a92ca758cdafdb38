"""Execute the papermill manifest (``runs.yml``): atomic outputs, a content cache, Dask.

Each run names a template under ``notebooks/`` (``.ipynb``, or MyST Markdown ``.md`` that jupytext converts
to ``.ipynb`` at run time), the parameters to inject and an output name.  The
executed notebook goes to ``<output>/<name>.ipynb`` and its working directory (figures, CSV) is
``<output>/<name>/``; the folder also holds ``parameters.json`` (the parameters of the run, sorted JSON)
and ``inputs.json`` (the content hash of its inputs, the cache key).

Never lose a result
    A run executes in a temporary folder; only a run that succeeded is moved into place, by renames
    (:func:`_commit`).  A failed or interrupted run leaves the previous output as it was; its notebook goes
    to ``<output>/_failed/<name>.ipynb`` (with its working folder beside it) and one line names the failing
    cell.  A run fails if papermill raises or if the executed notebook records an exception in
    ``metadata.papermill.exception``; :func:`execute` raises :class:`RunFailed` after trying every run.

Parameters are checked before anything runs
    The template's cell tagged ``parameters`` is parsed with :mod:`ast` (literal assignments only,
    :func:`template_parameters`); a name it does not define is an error with the close matches, and a value
    must have the type of the default (:func:`check_parameters`).  The runner injects the parameters itself
    (papermill's own inspection warns falsely about names whose comment holds an ``=``).

Content cache
    A run is re-executed only if the hash of its inputs changed (:func:`run_inputs`): the template's bytes,
    its parameters, the package source ``beltvib/**/*.py``, ``requirements.txt`` and the runs.yml entry.
    The reason is printed (which input changed).  ``force=True`` (``--force``) re-executes.

Parallel runs
    Runs to execute are independent: with ``workers > 1`` they run on a ``dask.distributed``
    ``LocalCluster`` (one single-threaded worker process per core, ``OPENBLAS_NUM_THREADS=1``), or on an
    existing cluster at ``scheduler`` (``BELTVIB_SCHEDULER``).  A worker executes a run in a temporary folder
    of its own and sends back the files; the client checks them and moves them into place, so serial and
    Dask runs write the same bytes, and a cluster needs no shared file system (only the same environment:
    a worker whose ``beltvib`` source differs from the client's fails the run).
"""
from __future__ import annotations

import ast
import contextlib
import dataclasses
import difflib
import hashlib
import json
import logging
import os
import re
import shutil
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "Run", "RunFailed", "Decision", "load_manifest", "find_run", "execute", "plan",
    "template_parameters", "check_parameters", "run_inputs", "canonical_json",
    "DEFAULT_OUTPUT", "REPO_ROOT", "PACKAGE_DIR", "REQUIREMENTS", "MANIFEST", "FAILED_FOLDER", "TEMPLATE_SUFFIXES",
]

REPO_ROOT = Path(__file__).resolve().parent.parent
PACKAGE_DIR = Path(__file__).resolve().parent
DEFAULT_OUTPUT = REPO_ROOT / "book" / "generated"
MANIFEST = REPO_ROOT / "runs.yml"
REQUIREMENTS = REPO_ROOT / "requirements.txt"
FAILED_FOLDER = "_failed"          # failed notebooks: <output>/_failed/<name>.ipynb
STAGING_FOLDER = ".staging"        # <output>/.staging/<name>-<pid>-<token>/ while a run is moved into place
_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")
_INPUTS_VERSION = 1                # bump when the meaning of inputs.json changes
# tags by which a template cell already decides how its input is shown (no hide-input added then)
_INPUT_VISIBILITY_TAGS = {"hide-input", "remove-input", "hide-cell", "remove-cell", "show-input"}


class RunFailed(RuntimeError):
    """A notebook run raised, or papermill recorded an exception."""


@dataclass(frozen=True)
class Run:
    """One notebook run: output ``name``, papermill ``template``, injected ``parameters``, per-cell ``timeout``.

    ``entry`` is the runs.yml entry it came from (part of the cache key), ``command`` the command line that
    reproduces it (shown in the executed notebook).
    """

    name: str
    template: Path
    parameters: dict = field(default_factory=dict)
    timeout: int = 900
    entry: dict | None = None
    command: str | None = None


@dataclass(frozen=True)
class Decision:
    """What :func:`plan` decided for a run: ``execute`` it or reuse its output, and why."""

    run: Run
    execute: bool
    reason: str
    inputs: dict


# --------------------------------------------------------------------------------------------------
# the parameters cell


def canonical_json(obj) -> str:
    """Sorted, compact JSON (tuples as lists): the canonical text of parameters, hashed for names and cache."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True, default=repr)


def _relative(path: Path) -> str:
    path = Path(path).resolve()
    return path.relative_to(REPO_ROOT).as_posix() if path.is_relative_to(REPO_ROOT) else str(path)


def _parameters_cell(nb):
    for cell in nb.cells:
        if cell.cell_type == "code" and "parameters" in cell.metadata.get("tags", []):
            return cell
    return None


def _parse_parameters_source(source: str, where: str) -> dict:
    try:
        tree = ast.parse(source)
    except SyntaxError as exc:
        raise ValueError(f"parameters cell of {where}: line {exc.lineno} is not valid Python; "
                         "allowed: literal assignments NAME = VALUE") from None
    params = {}
    for stmt in tree.body:
        if isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 and isinstance(stmt.targets[0], ast.Name):
            target, value = stmt.targets[0].id, stmt.value
        elif isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name) and stmt.value is not None:
            target, value = stmt.target.id, stmt.value
        else:
            raise ValueError(f"parameters cell of {where}: line {stmt.lineno} is not allowed; "
                             "allowed: literal assignments NAME = VALUE only")
        try:
            params[target] = ast.literal_eval(value)
        except ValueError:
            raise ValueError(f"parameters cell of {where}: {target} (line {stmt.lineno}) is not allowed; "
                             "allowed: a literal value (number, string, bool, None, list, tuple, dict)") from None
    return params


def template_parameters(template) -> dict:
    """The names and default values of the template's cell tagged ``parameters``, in cell order.

    Parsed with :mod:`ast`: only literal assignments ``NAME = VALUE`` are allowed (comments may hold any
    text, ``=`` too).  A template without such a cell has no parameters.
    """
    import nbformat

    template = Path(template)
    nb = nbformat.reads(_template_text(template), as_version=4)
    cell = _parameters_cell(nb)
    return {} if cell is None else _parse_parameters_source(cell.source, template.name)


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _kind(default) -> str:
    if isinstance(default, bool):
        return "True or False"
    if isinstance(default, int):
        return "an integer"
    if isinstance(default, float):
        return "a number"
    if isinstance(default, str):
        return "a string"
    if isinstance(default, (list, tuple)):
        return "a list"
    if isinstance(default, dict):
        return "a mapping"
    return "a literal"


def _check_value(name: str, value, default, where: str):
    """``value`` as the template's parameter ``name`` takes it (ints where the default is a float become floats)."""
    def bad(allowed):
        return ValueError(f"parameter {name} = {value!r} is not allowed; allowed: {allowed} "
                          f"(the default in {where} is {default!r})")

    if default is None:
        return value
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise bad("True or False")
        return value
    if isinstance(default, int):
        if not isinstance(value, int) or isinstance(value, bool):
            raise bad("an integer")
        return value
    if isinstance(default, float):
        if not _is_number(value):
            raise bad("a number")
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise bad("a string")
        return value
    if isinstance(default, (list, tuple)):
        if not isinstance(value, (list, tuple)):
            raise bad("a list")
        items = list(value)
        if default and all(_is_number(d) for d in default):
            if not all(_is_number(v) for v in items):
                raise bad("a list of numbers")
            if all(isinstance(d, float) for d in default):
                items = [float(v) for v in items]
            elif all(isinstance(d, int) for d in default) and not all(isinstance(v, int) for v in items):
                raise bad("a list of integers")
        elif default and all(isinstance(d, str) for d in default) and not all(isinstance(v, str) for v in items):
            raise bad("a list of strings")
        elif default and all(isinstance(d, bool) for d in default) and not all(isinstance(v, bool) for v in items):
            raise bad("a list of True/False")
        return items
    if isinstance(default, dict):
        if not isinstance(value, dict):
            raise bad("a mapping")
        return value
    return value


def check_parameters(template, parameters: dict) -> dict:
    """``parameters`` checked against the template's ``parameters`` cell: known names, the defaults' types.

    Raises ``ValueError`` (one line) for a name the cell does not define, with the close matches, and for a
    value of another type than the default (a string where the template has a number, ...).  Returns the
    parameters as injected: integers given for a float default become floats, tuples become lists.
    """
    template = Path(template)
    if not isinstance(parameters, dict):
        raise ValueError(f"parameters = {parameters!r} is not allowed; allowed: a mapping of names to values")
    if not parameters:
        return {}
    defaults = template_parameters(template)
    out = {}
    for name, value in parameters.items():
        if name not in defaults:
            close = difflib.get_close_matches(str(name), list(defaults), n=3, cutoff=0.5)
            if not close:  # case slips (ee for Ee) are the common typo
                close = [d for d in defaults if d.lower() == str(name).lower()]
            hint = f"did you mean {', '.join(close)}?" if close else f"defined: {', '.join(defaults) or '(none)'}"
            raise ValueError(f"parameter {name!r} is not allowed; allowed: a name defined in the parameters cell "
                             f"of {template.name} ({hint})")
        out[name] = _check_value(name, value, defaults[name], template.name)
    return out


# --------------------------------------------------------------------------------------------------
# the manifest


TEMPLATE_SUFFIXES = (".ipynb", ".md")   # .md: MyST Markdown notebooks (jupytext), converted at run time


def _template_text(template: Path) -> str:
    """The template as .ipynb JSON text (a MyST Markdown template converted with jupytext)."""
    import nbformat

    template = Path(template)
    text = template.read_text(encoding="utf-8")
    if template.suffix != ".md":
        return text
    import jupytext

    nb = jupytext.reads(text, fmt="md:myst")
    nb.metadata.setdefault("kernelspec", {"name": "python3", "display_name": "Python 3", "language": "python"})
    nb.metadata.pop("jupytext", None)  # the executed .ipynb stands alone (plain papermill runs it)
    for i, cell in enumerate(nb.cells):  # jupytext draws random ids: fixed ones keep equal runs equal bytes
        cell["id"] = f"cell-{i}"
    return nbformat.writes(nb)


def load_manifest(path=MANIFEST) -> list[Run]:
    """Read ``runs.yml`` into :class:`Run` entries (validated: unique names, existing templates, parameters)."""
    import yaml

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except OSError as exc:
        raise ValueError(f"manifest = {str(path)!r} is not allowed; allowed: a readable runs.yml ({exc.strerror})") from None
    runs, seen = [], set()
    for i, entry in enumerate(data.get("runs") or []):
        name = entry.get("name")
        if not isinstance(name, str) or not _NAME.match(name) or name in seen or name in (FAILED_FOLDER, STAGING_FOLDER):
            raise ValueError(f"runs.yml entry {i}: name = {name!r} is not allowed; allowed: a unique name of "
                             "letters, digits, '_', '-', '.'")
        seen.add(name)
        template = (path.parent / entry.get("template", "")).resolve()
        if template.suffix not in TEMPLATE_SUFFIXES or not template.is_file():
            raise ValueError(f"runs.yml run {name!r}: template = {entry.get('template')!r} is not allowed; allowed: "
                             "an existing .ipynb or MyST Markdown .md notebook")
        params = entry.get("parameters") or {}
        if not isinstance(params, dict):
            raise ValueError(f"runs.yml run {name!r}: parameters = {params!r} is not allowed; allowed: a mapping")
        try:
            params = check_parameters(template, params)
        except ValueError as exc:
            raise ValueError(f"runs.yml run {name!r}: {exc}") from None
        timeout = entry.get("timeout", 900)
        if not isinstance(timeout, int) or isinstance(timeout, bool) or timeout <= 0:
            raise ValueError(f"runs.yml run {name!r}: timeout = {timeout!r} is not allowed; allowed: seconds > 0")
        runs.append(Run(name=name, template=template, parameters=params, timeout=timeout, entry=dict(entry),
                        command=f"python -m beltvib run {name}"))
    return runs


def _override_suffix(template: Path, parameters: dict, overrides: dict) -> str:
    """``__<readable overrides>-<hash>``: the hash of the canonical parameters makes the name injective."""
    def word(v):
        return re.sub(r"[^A-Za-z0-9.-]+", "_", v if isinstance(v, str) else canonical_json(v)).strip("_")

    readable = "_".join(f"{k}-{word(v)}" for k, v in sorted(overrides.items()))
    readable = re.sub(r"[^A-Za-z0-9_.-]+", "", readable)[:60].rstrip("_.-")
    digest = hashlib.sha256(canonical_json({"template": template.name, "parameters": parameters}).encode()).hexdigest()
    return f"__{readable}-{digest[:10]}" if readable else f"__{digest[:10]}"


def _shell_word(text: str) -> str:
    return text if re.fullmatch(r"[A-Za-z0-9_.,:=+/-]+", text) else "'" + text.replace("'", "'\\''") + "'"


def find_run(target: str, overrides: dict | None = None, manifest=MANIFEST) -> Run:
    """A run by its manifest name, or by template stem (``notebooks/<target>.ipynb``) with defaults.

    With ``overrides`` (checked against the template's parameters cell) the parameters are updated and the
    output name gets a suffix: a readable list of the overrides plus a short hash of all parameters, so
    distinct overrides give distinct outputs and a custom run never overwrites a book page.
    """
    manifest = Path(manifest)
    runs = load_manifest(manifest)
    by_name = {r.name: r for r in runs}
    notebooks = manifest.parent / "notebooks"
    if target in by_name:
        run = by_name[target]
    else:
        found = [notebooks / f"{target}{suffix}" for suffix in TEMPLATE_SUFFIXES]
        found = [p for p in found if p.is_file()]
        template = found[0] if found else notebooks / f"{target}.ipynb"   # the .ipynb if both exist
        if not _NAME.match(target) or not template.is_file():
            choices = sorted(set(by_name) | {p.stem for s in TEMPLATE_SUFFIXES for p in notebooks.glob(f"*{s}")})
            raise ValueError(f"run = {target!r} is not allowed; allowed: one of {', '.join(choices) or '(none)'}")
        run = Run(name=target, template=template.resolve(), command=f"python -m beltvib run {target}")
    if overrides:
        checked = check_parameters(run.template, overrides)
        params = {**run.parameters, **checked}
        words = [f"-p {k} {_shell_word(canonical_json(v) if not isinstance(v, str) else v)}"
                 for k, v in sorted(checked.items())]
        run = Run(name=run.name + _override_suffix(run.template, params, checked), template=run.template,
                  parameters=params, timeout=run.timeout, entry=run.entry,
                  command=f"python -m beltvib run {target} " + " ".join(words))
    return run


# --------------------------------------------------------------------------------------------------
# the content cache


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _package_digests(source_dir=PACKAGE_DIR) -> dict:
    """sha256 of every ``*.py`` under the package folder, by relative path."""
    source_dir = Path(source_dir)
    return {p.relative_to(source_dir).as_posix(): _sha(p.read_bytes())
            for p in sorted(source_dir.rglob("*.py")) if "__pycache__" not in p.parts}


def run_inputs(run: Run, source_dir=PACKAGE_DIR, requirements=REQUIREMENTS, package=None) -> dict:
    """The inputs a run's results depend on, each as a sha256, and their combined ``hash``.

    ``template`` (the template's bytes), ``parameters`` (canonical JSON), ``package`` (every
    ``beltvib/**/*.py``, by file), ``requirements`` (``requirements.txt``), ``entry`` (the runs.yml entry
    without its parameters: name, template, timeout).  ``package`` may be given precomputed.
    """
    entry = {k: v for k, v in (run.entry or {}).items() if k != "parameters"}
    req = Path(requirements)
    inputs = {
        "version": _INPUTS_VERSION,
        "template": _sha(Path(run.template).read_bytes()),
        "parameters": _sha(canonical_json(run.parameters).encode()),
        "package": package if package is not None else _package_digests(source_dir),
        "requirements": _sha(req.read_bytes()) if req.is_file() else None,
        "entry": _sha(canonical_json({"name": run.name, "timeout": run.timeout, **entry}).encode()),
    }
    return {"hash": _sha(canonical_json(inputs).encode()), "inputs": inputs}


def _stored_inputs(output: Path, name: str):
    """The inputs.json of a complete previous output (notebook and folder from the same run), else None."""
    try:
        stored = json.loads((output / name / "inputs.json").read_text())
        with open(output / f"{name}.ipynb", encoding="utf-8") as fh:
            nb_meta = json.load(fh).get("metadata", {}).get("beltvib", {})
    except (OSError, ValueError):
        return None
    return stored if nb_meta.get("inputs_hash") == stored.get("hash") else "incomplete"


def _why(old: dict, new: dict) -> str:
    """Which inputs changed between two ``run_inputs`` results, in words."""
    o, n = old.get("inputs", {}), new["inputs"]
    if o.get("version") != n["version"]:
        return "runner version changed"
    reasons = []
    if o.get("template") != n["template"]:
        reasons.append("template changed")
    if o.get("parameters") != n["parameters"]:
        reasons.append("parameters changed")
    op, np_ = o.get("package") or {}, n["package"]
    changed = sorted(f for f in set(op) | set(np_) if op.get(f) != np_.get(f))
    if changed:
        shown = ", ".join(f"beltvib/{f}" for f in changed[:3]) + (f" and {len(changed) - 3} more" if len(changed) > 3 else "")
        reasons.append(f"package changed: {shown}")
    if o.get("requirements") != n["requirements"]:
        reasons.append("requirements.txt changed")
    if o.get("entry") != n["entry"]:
        reasons.append("runs.yml entry changed")
    return ", ".join(reasons) or "inputs changed"


def plan(runs, output=DEFAULT_OUTPUT, force=False, source_dir=PACKAGE_DIR, requirements=REQUIREMENTS) -> list[Decision]:
    """For each run: execute or reuse the output in ``output``, and why (see :func:`run_inputs`)."""
    output = Path(output)
    package = _package_digests(source_dir)
    decisions = []
    for run in runs:
        new = run_inputs(run, source_dir, requirements, package=package)
        old = _stored_inputs(output, run.name)
        if force:
            decisions.append(Decision(run, True, "forced", new))
        elif old is None:
            decisions.append(Decision(run, True, "no previous output", new))
        elif old == "incomplete":
            decisions.append(Decision(run, True, "previous output incomplete", new))
        elif old.get("hash") == new["hash"]:
            decisions.append(Decision(run, False, "inputs unchanged", new))
        else:
            decisions.append(Decision(run, True, _why(old, new), new))
    return decisions


# --------------------------------------------------------------------------------------------------
# one run, in a temporary folder (serially or on a Dask worker)


def _binder_url(template: Path) -> str | None:
    """mybinder.org link that opens ``template`` (from the repository given in _config.yml), or None."""
    import yaml

    try:
        config = yaml.safe_load((REPO_ROOT / "_config.yml").read_text()) or {}
    except OSError:
        return None
    url = (config.get("repository") or {}).get("url", "")
    branch = (config.get("repository") or {}).get("branch", "main")
    if not url.startswith("https://github.com/"):
        return None
    slug = url.removeprefix("https://github.com/").strip("/")
    if not template.resolve().is_relative_to(REPO_ROOT):
        return None
    rel = template.resolve().relative_to(REPO_ROOT).as_posix()
    return f"https://mybinder.org/v2/gh/{slug}/{branch}?labpath={rel}"


def _provenance_cell(spec: dict):
    """The first cell of an executed notebook: how this page was made and how to re-run it."""
    import nbformat

    if spec["parameters"]:
        params = ", ".join(f"`{k} = {v!r}`" for k, v in sorted(spec["parameters"].items()))
        where = "the injected-parameters cell below shows them as papermill passed them"
    else:
        params, where = "the template's default parameters", "the cell tagged `parameters` below holds them"
    lines = [f"*This page was computed by `{spec['command']}` from the template `{spec['template_path']}` with "
             f"{params}; {where}.*"]
    if spec.get("binder"):  # a plain link: a badge image would need the network to show
        lines.append(f"[Open the template on Binder]({spec['binder']}) (runs it in the browser).")
    cell = nbformat.v4.new_markdown_cell("\n".join(lines))
    cell.metadata["tags"] = ["beltvib-provenance"]
    cell["id"] = "beltvib-provenance"  # fixed ids (nbformat draws random ones): equal runs, equal bytes
    return cell


def _finish_notebook(nb, spec: dict, status: str):
    """Reader-facing and reproducible form of an executed notebook (in place).

    Provenance cell after the title; ``hide-input`` on every code cell whose template does not already say
    how its input is shown; the run's parameters and input hash in ``metadata.beltvib``; papermill's paths
    relative and its timings (which differ from run to run) removed, so equal runs give equal bytes.
    """
    if status == "ok":
        first = nb.cells[0] if nb.cells else None
        at = 1 if first is not None and first.cell_type == "markdown" and first.source.lstrip().startswith("# ") else 0
        nb.cells.insert(at, _provenance_cell(spec))
    for cell in nb.cells:
        if cell.cell_type == "code":
            tags = list(cell.metadata.get("tags", []))
            if not _INPUT_VISIBILITY_TAGS & set(tags):
                cell.metadata["tags"] = tags + ["hide-input"]
        cell.metadata.pop("execution", None)
        for key in ("start_time", "end_time", "duration"):
            cell.metadata.get("papermill", {}).pop(key, None)
    pm_meta = nb.metadata.setdefault("papermill", {})
    for key in ("start_time", "end_time", "duration"):
        pm_meta.pop(key, None)
    pm_meta["input_path"] = spec["template_path"]
    pm_meta["output_path"] = f"{spec['name']}.ipynb"
    pm_meta["parameters"] = spec["parameters"]
    nb.metadata["beltvib"] = {"run": spec["name"], "template": spec["template_path"], "command": spec["command"],
                              "parameters": spec["parameters"], "inputs_hash": spec["inputs"]["hash"],
                              "status": status}
    return nb


def _error_cell(nb):
    """(index, execution count, 'Ename: evalue') of the first cell with an error output, else None."""
    for i, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []) if cell.cell_type == "code" else []:
            if out.get("output_type") == "error":
                return i, cell.get("execution_count"), f"{out.get('ename')}: {str(out.get('evalue', '')).strip()}"
    return None


def _collect(tmp: Path, name: str) -> dict:
    files = {}
    nb_path = tmp / f"{name}.ipynb"
    if nb_path.is_file():
        files[f"{name}.ipynb"] = nb_path.read_bytes()
    workdir = tmp / name
    for p in sorted(workdir.rglob("*")) if workdir.is_dir() else []:
        if p.is_file():
            files[p.relative_to(tmp).as_posix()] = p.read_bytes()
    return files


@contextlib.contextmanager
def _run_folder(staging, name):
    """A fresh folder to execute in: under ``staging`` (the output's .staging/, so a killed run's leftovers are
    found and removed by the next run) if this machine sees it, else in the system's temporary folder."""
    root = Path(staging) if staging and os.path.isdir(staging) and os.access(staging, os.W_OK | os.X_OK) \
        else Path(tempfile.gettempdir())
    path = root / f"run-{name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    path.mkdir()
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)


def _kernel_manager_class(stderr):
    """A kernel manager whose kernel writes its own stderr (warnings, shutdown noise) to ``stderr``.

    Cell output is unaffected (it reaches the notebook through the kernel's messages).
    """
    from jupyter_client import AsyncKernelManager

    class KernelManager(AsyncKernelManager):
        async def _async_launch_kernel(self, kernel_cmd, **kw):
            kw.setdefault("stderr", stderr)
            return await super()._async_launch_kernel(kernel_cmd, **kw)

    return KernelManager


def _execute_payload(spec: dict) -> dict:
    """Execute one run in a temporary folder; return its files (relative path -> bytes) and its status.

    Self-contained (the template travels as text), so it runs the same in this process or on a Dask worker.
    Status ``ok``, ``failed`` (``error``: cell index, execution count, exception line) or ``interrupted``.
    """
    import nbformat
    import papermill as pm
    from papermill.iorw import load_notebook_node
    from papermill.parameterize import parameterize_notebook

    name = spec["name"]
    t0 = time.perf_counter()
    result = {"name": name, "status": "ok", "error": None, "package": _sha(canonical_json(_package_digests()).encode())}
    with _run_folder(spec.get("staging"), name) as tmp:
        src = tmp / "template.ipynb"
        src.write_text(spec["template_text"], encoding="utf-8")
        nb = load_notebook_node(str(src))
        if spec["parameters"]:  # injected here: papermill's own inspection warns falsely (comments with '=')
            nb = parameterize_notebook(nb, dict(spec["parameters"]), kernel_name="python3", language="python")
            for cell in nb.cells:
                if "injected-parameters" in cell.metadata.get("tags", []):
                    cell["id"] = "injected-parameters"
        nbformat.write(nb, str(src))
        out_nb = tmp / f"{name}.ipynb"
        (tmp / name).mkdir()
        kernel_log = open(tmp / "kernel-stderr.txt", "wb")
        try:
            pm.execute_notebook(str(src), str(out_nb), parameters=None, kernel_name="python3", cwd=str(tmp / name),
                                execution_timeout=spec["timeout"], progress_bar=False, log_output=False,
                                report_mode=False, kernel_manager_class=_kernel_manager_class(kernel_log))
        except KeyboardInterrupt:
            result.update(status="interrupted", error=(None, None, "KeyboardInterrupt: interrupted"))
        except Exception as exc:  # PapermillExecutionError for a failing cell; a dead kernel, a timeout, ...
            cell = getattr(exc, "cell_index", None)
            line = f"{getattr(exc, 'ename', type(exc).__name__)}: {str(getattr(exc, 'evalue', exc)).strip()}"
            result.update(status="failed", error=(cell, getattr(exc, "exec_count", None), line.splitlines()[0] if line else ""))
        finally:
            kernel_log.close()
        nb = nbformat.read(str(out_nb), as_version=4) if out_nb.is_file() else nbformat.read(str(src), as_version=4)
        if result["status"] == "ok" and nb.metadata.get("papermill", {}).get("exception"):
            result.update(status="failed", error=(None, None, "metadata.papermill.exception is set"))
        if result["status"] != "ok":
            nb.cells = [c for c in nb.cells if "papermill-error-cell-tag" not in c.metadata.get("tags", [])]
            found = _error_cell(nb)
            if found:
                result["error"] = found if result["status"] == "failed" else (found[0], found[1], result["error"][2])
        nbformat.write(_finish_notebook(nb, spec, result["status"]), str(out_nb))
        params_json = json.dumps(spec["parameters"], sort_keys=True, indent=1, default=repr) + "\n"
        (tmp / name / "parameters.json").write_text(params_json, encoding="utf-8")
        (tmp / name / "inputs.json").write_text(json.dumps(spec["inputs"], sort_keys=True, indent=1) + "\n",
                                                encoding="utf-8")
        if result["status"] != "ok" and (tmp / "kernel-stderr.txt").stat().st_size:
            shutil.copy(tmp / "kernel-stderr.txt", tmp / name / "kernel-stderr.txt")  # beside the failed notebook
        result["files"] = _collect(tmp, name)
    if _sha(canonical_json(_package_digests()).encode()) != result["package"]:  # edited while the run ran
        result["package"] = "changed during the run"
    result["seconds"] = time.perf_counter() - t0
    return result


def _execute_on_worker(spec: dict) -> dict:
    """:func:`_execute_payload` on a Dask worker, telling the client when it starts."""
    try:
        from distributed import get_worker

        worker = get_worker()
        worker.log_event("beltvib-runs", {"run": spec["name"], "event": "running", "worker": worker.address})
    except Exception:  # not on a worker, or events unsupported: progress then shows only the end of the run
        pass
    return _execute_payload(spec)


# --------------------------------------------------------------------------------------------------
# moving a run into place


def _write_tree(root: Path, files: dict) -> None:
    for rel, data in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _clean_stale_staging(output: Path) -> None:
    """Remove staging folders left by a killed runner (their process is gone)."""
    staging = output / STAGING_FOLDER
    for p in staging.glob("*") if staging.is_dir() else []:
        m = re.match(r".*-(\d+)-[0-9a-f]{8}(\.old)?$", p.name)
        if m and not _pid_alive(int(m.group(1))):
            shutil.rmtree(p, ignore_errors=True)


def _commit(output: Path, name: str, files: dict) -> Path:
    """Move a run's files into ``output`` as ``<name>.ipynb`` and ``<name>/``, replacing the previous run.

    The files are written to ``<output>/.staging/`` (same file system) and moved by renames: the folder
    first, the notebook last (``os.replace``).  The cache only trusts a notebook and folder whose input
    hashes agree, so a crash between the two renames is seen as an incomplete output and executed again.
    """
    staging = output / STAGING_FOLDER
    staging.mkdir(parents=True, exist_ok=True)
    stage = staging / f"{name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    _write_tree(stage, files)
    final_dir, final_nb = output / name, output / f"{name}.ipynb"
    old = stage.with_name(stage.name + ".old")
    if final_dir.exists():
        os.rename(final_dir, old)
    if (stage / name).exists():
        os.rename(stage / name, final_dir)
    os.replace(stage / f"{name}.ipynb", final_nb)
    shutil.rmtree(old, ignore_errors=True)
    shutil.rmtree(stage, ignore_errors=True)
    return final_nb


def _save_failed(output: Path, name: str, files: dict) -> Path:
    failed = output / FAILED_FOLDER
    failed.mkdir(parents=True, exist_ok=True)
    return _commit(failed, name, files)


def _spec(decision: Decision, output: Path) -> dict:
    run = decision.run
    return {"name": run.name, "template_text": _template_text(run.template), "template_path": _relative(run.template),
            "parameters": dict(run.parameters), "timeout": run.timeout, "inputs": decision.inputs,
            "command": run.command or f"python -m beltvib run {run.name}", "binder": _binder_url(run.template),
            "staging": str(Path(output).resolve() / STAGING_FOLDER)}


_DURATIONS = ".durations.json"   # <output>/.durations.json: seconds of each run's last execution (not a result)


def _durations(output: Path) -> dict:
    try:
        data = json.loads((output / _DURATIONS).read_text())
        return {k: float(v) for k, v in data.items()} if isinstance(data, dict) else {}
    except (OSError, ValueError, TypeError):
        return {}


def _record_duration(output: Path, name: str, seconds) -> None:
    if seconds is None:
        return
    data = _durations(output)
    data[name] = round(float(seconds), 1)
    tmp = output / f"{_DURATIONS}.{os.getpid()}.tmp"
    try:
        tmp.write_text(json.dumps(data, sort_keys=True, indent=1) + "\n")
        os.replace(tmp, output / _DURATIONS)
    except OSError:
        pass


def _show(path: Path) -> str:
    """``path`` relative to the current folder if it lies below it, else absolute."""
    path = Path(os.path.abspath(path))
    cwd = Path.cwd()
    return path.relative_to(cwd).as_posix() if path.is_relative_to(cwd) else str(path)


class _Build:
    """Collects results, moves them into place and prints one line per event."""

    def __init__(self, output: Path, decisions, log, package_hash: str):
        self.output, self.log, self.package_hash = output, log, package_hash
        self.total = len(decisions)
        self.index = {d.run.name: i for i, d in enumerate(decisions, 1)}
        self.done, self.failed = [], []

    def say(self, name, text):
        print(f"[{self.index[name]}/{self.total}] {name}: {text}", file=self.log, flush=True)

    def finish(self, result: dict) -> None:
        name, files = result["name"], result["files"]
        if result["status"] == "ok" and result["package"] != self.package_hash:
            why = ("the beltvib source changed while the run executed" if result["package"] == "changed during the run"
                   else "the worker's beltvib source differs from this one (same environment needed)")
            result = {**result, "status": "failed", "error": (None, None, why)}
        _record_duration(self.output, name, result.get("seconds"))
        if result["status"] == "ok":
            path = _commit(self.output, name, files)
            self.done.append(path)
            self.say(name, f"done in {result['seconds']:.1f} s -> {_show(path)}")
            return
        path = _save_failed(self.output, name, files) if f"{name}.ipynb" in files else None
        cell, count, line = result["error"] or (None, None, "")
        where = (f"cell {cell}" + (f" (In [{count}])" if count is not None else "")) if cell is not None else "no cell"
        kept = "previous output kept" if (self.output / f"{name}.ipynb").exists() else "no previous output"
        word = "INTERRUPTED" if result["status"] == "interrupted" else "FAILED"
        self.say(name, f"{word} at {where}: {line}; failed notebook: {_show(path) if path else '(none)'}; {kept}")
        self.failed.append(f"{name} ({where}: {line})")


def _serial(specs, build: _Build) -> None:
    for spec in specs:
        build.say(spec["name"], "running")
        result = _execute_payload(spec)
        build.finish(result)
        if result["status"] == "interrupted":
            raise KeyboardInterrupt


def _on_dask(specs, build: _Build, workers: int, scheduler: str | None) -> None:
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="30s")
        where = f"scheduler {scheduler}"
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.CRITICAL,  # failures are reported per run
                               env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
        client = Client(cluster)
        where = f"local Dask cluster of {workers} single-threaded worker process(es)"
    print(f"beltvib run: {len(specs)} run(s) on {where}", file=build.log, flush=True)
    try:
        def on_event(event):
            _, msg = event
            if isinstance(msg, dict) and msg.get("event") == "running" and msg.get("run") in build.index:
                build.say(msg["run"], f"running on {msg.get('worker')}")

        try:
            client.subscribe_topic("beltvib-runs", on_event)
        except Exception:
            pass
        seconds = _durations(build.output)  # longest first (as last time): the build ends sooner
        futures = {client.submit(_execute_on_worker, spec, key=f"beltvib-run-{spec['name']}-{uuid.uuid4().hex[:6]}",
                                 pure=False, priority=int(seconds.get(spec["name"], 0))): spec["name"]
                   for spec in specs}
        for future in as_completed(futures):
            try:
                result = future.result()
            except Exception as exc:  # the worker died, the task could not be unpickled, ...
                name = futures[future]
                result = {"name": name, "status": "failed", "files": {}, "package": build.package_hash,
                          "error": (None, None, f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}")}
            build.finish(result)
    finally:
        try:
            client.close()
        finally:
            if cluster is not None:
                cluster.close()


def execute(runs, output=DEFAULT_OUTPUT, *, force=False, workers=1, scheduler=None, log=sys.stderr,
            source_dir=PACKAGE_DIR, requirements=REQUIREMENTS) -> list[Path]:
    """Execute ``runs`` whose inputs changed (all with ``force``); raise :class:`RunFailed` if any failed.

    Every run is attempted.  Runs whose inputs are unchanged (:func:`plan`) are reused.  The others run
    serially (``workers=1``, the default), on a local Dask cluster of ``workers`` single-threaded worker
    processes, or on the cluster at ``scheduler`` (an address such as ``tcp://host:8786``).  Prints one line
    per run and event to ``log``.  Returns the notebooks of all runs that succeeded or were reused.
    A Ctrl-C (``KeyboardInterrupt``) keeps every previous output and propagates.
    """
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers = {workers!r} is not allowed; allowed: an integer >= 1")
    output = Path(output)
    try:
        output.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"output = {str(output)!r} is not allowed; allowed: a folder that can be created "
                         f"({exc.strerror})") from None
    if not os.access(output, os.W_OK | os.X_OK):
        raise ValueError(f"output = {str(output)!r} is not allowed; allowed: a writable folder")
    runs = list(runs)
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise ValueError(f"runs = {names!r} is not allowed; allowed: distinct names")
    runs = [dataclasses.replace(r, parameters=check_parameters(r.template, r.parameters)) for r in runs]
    _clean_stale_staging(output)
    decisions = plan(runs, output, force=force, source_dir=source_dir, requirements=requirements)
    todo = [d for d in decisions if d.execute]
    print(f"beltvib run: {len(decisions)} run(s), {len(todo)} to execute, {len(decisions) - len(todo)} reused "
          f"(output {_show(output)})", file=log, flush=True)
    # a worker must run this very package (source_dir may differ: it is what the cache key hashes)
    build = _Build(output, decisions, log, _sha(canonical_json(_package_digests()).encode()))
    for d in decisions:
        build.say(d.run.name, f"{'execute' if d.execute else 'reused'} ({d.reason})")
        if not d.execute:
            build.done.append(output / f"{d.run.name}.ipynb")
    (output / STAGING_FOLDER).mkdir(exist_ok=True)
    specs = [_spec(d, output) for d in todo]
    if specs:
        if scheduler or (workers > 1 and len(specs) > 1):
            _on_dask(specs, build, min(workers, len(specs)), scheduler)
        else:
            _serial(specs, build)
    if build.failed:
        raise RunFailed(f"{len(build.failed)} of {len(decisions)} notebook run(s) failed: " + "; ".join(build.failed))
    return build.done

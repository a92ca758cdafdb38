"""Execute the papermill manifest (``runs.yml``); fail loudly on any notebook error.

Each run names a template under ``notebooks/``, the parameters to inject and an output name.  The
executed notebook goes to ``<output>/<name>.ipynb`` and its working directory (figures, CSV) is
``<output>/<name>/``.  A run fails if papermill raises or if the executed notebook records an
exception in ``metadata.papermill.exception``; :func:`execute` raises :class:`RunFailed` then.
"""
from __future__ import annotations

import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Run", "RunFailed", "load_manifest", "find_run", "execute", "DEFAULT_OUTPUT", "REPO_ROOT"]

REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUTPUT = REPO_ROOT / "book" / "generated"
MANIFEST = REPO_ROOT / "runs.yml"
_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


class RunFailed(RuntimeError):
    """A notebook run raised, or papermill recorded an exception."""


@dataclass(frozen=True)
class Run:
    name: str
    template: Path
    parameters: dict = field(default_factory=dict)
    timeout: int = 900


def load_manifest(path=MANIFEST) -> list[Run]:
    """Read ``runs.yml`` into :class:`Run` entries (validated: unique names, existing templates)."""
    import yaml

    path = Path(path)
    data = yaml.safe_load(path.read_text()) or {}
    runs, seen = [], set()
    for i, entry in enumerate(data.get("runs") or []):
        name = entry.get("name")
        if not isinstance(name, str) or not _NAME.match(name) or name in seen:
            raise ValueError(f"runs.yml entry {i}: name = {name!r} is not allowed; allowed: a unique name of "
                             "letters, digits, '_', '-', '.'")
        seen.add(name)
        template = (path.parent / entry.get("template", "")).resolve()
        if template.suffix != ".ipynb" or not template.is_file():
            raise ValueError(f"runs.yml run {name!r}: template = {entry.get('template')!r} is not an existing .ipynb")
        params = entry.get("parameters") or {}
        if not isinstance(params, dict):
            raise ValueError(f"runs.yml run {name!r}: parameters = {params!r} is not allowed; allowed: a mapping")
        timeout = entry.get("timeout", 900)
        if not isinstance(timeout, int) or timeout <= 0:
            raise ValueError(f"runs.yml run {name!r}: timeout = {timeout!r} is not allowed; allowed: seconds > 0")
        runs.append(Run(name=name, template=template, parameters=params, timeout=timeout))
    return runs


def find_run(target: str, overrides: dict | None = None, manifest=MANIFEST) -> Run:
    """A run by its manifest name, or by template stem (``notebooks/<target>.ipynb``) with defaults.

    With ``overrides`` the parameters are updated and the output name gets a suffix that lists them,
    so a custom run never overwrites a book page.
    """
    runs = load_manifest(manifest)
    by_name = {r.name: r for r in runs}
    if target in by_name:
        run = by_name[target]
    else:
        template = REPO_ROOT / "notebooks" / f"{target}.ipynb"
        if not template.is_file():
            choices = sorted(set(by_name) | {p.stem for p in (REPO_ROOT / "notebooks").glob("*.ipynb")})
            raise ValueError(f"run = {target!r} is not allowed; allowed: one of {', '.join(choices) or '(none)'}")
        run = Run(name=target, template=template)
    if overrides:
        suffix = "__" + "_".join(f"{k}-{v}" for k, v in sorted(overrides.items()))
        suffix = re.sub(r"[^A-Za-z0-9_.-]", "", suffix)
        run = Run(name=run.name + suffix, template=run.template, parameters={**run.parameters, **overrides},
                  timeout=run.timeout)
    return run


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


def _add_provenance(nb_path: Path, run: Run) -> None:
    """Put a first cell in the executed notebook: how this page was made and how to re-run it."""
    import nbformat

    nb = nbformat.read(str(nb_path), as_version=4)
    t = run.template.resolve()
    rel = t.relative_to(REPO_ROOT).as_posix() if t.is_relative_to(REPO_ROOT) else str(t)
    if run.parameters:
        params = ", ".join(f"`{k} = {v!r}`" for k, v in sorted(run.parameters.items()))
        where = "the injected-parameters cell below shows them as papermill passed them"
    else:
        params, where = "the template's default parameters", "the cell tagged `parameters` below holds them"
    lines = [f"*This page was computed by `python -m beltvib run {run.name}` from the template `{rel}` with "
             f"{params}; {where}.*"]
    binder = _binder_url(run.template)
    if binder:
        lines.append(f"[![Launch on Binder](https://mybinder.org/badge_logo.svg)]({binder}) opens the template.")
    cell = nbformat.v4.new_markdown_cell("\n".join(lines))
    cell.metadata["tags"] = ["beltvib-provenance"]
    # after the title cell, if the notebook starts with one
    first = nb.cells[0] if nb.cells else None
    at = 1 if first is not None and first.cell_type == "markdown" and first.source.lstrip().startswith("# ") else 0
    nb.cells.insert(at, cell)
    nbformat.write(nb, str(nb_path))


def _papermill_exception(nb_path: Path) -> bool:
    import nbformat

    nb = nbformat.read(str(nb_path), as_version=4)
    return bool(nb.metadata.get("papermill", {}).get("exception"))


def execute(runs, output=DEFAULT_OUTPUT, log=sys.stderr) -> list[Path]:
    """Execute ``runs`` with papermill (kernel ``python3``); raise :class:`RunFailed` on the first failure.

    Every run is attempted; the error lists all that failed.
    """
    import papermill as pm

    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    done, failed = [], []
    for i, run in enumerate(runs, 1):
        out_nb = output / f"{run.name}.ipynb"
        workdir = output / run.name
        workdir.mkdir(parents=True, exist_ok=True)
        print(f"[{i}/{len(runs)}] {run.name}: {run.template.name} {run.parameters or ''}", file=log, flush=True)
        t0 = time.perf_counter()
        try:
            pm.execute_notebook(str(run.template), str(out_nb), parameters=dict(run.parameters),
                                kernel_name="python3", cwd=str(workdir), execution_timeout=run.timeout,
                                progress_bar=False, log_output=False, report_mode=False)
            if _papermill_exception(out_nb):
                raise RunFailed("metadata.papermill.exception is set")
            _add_provenance(out_nb, run)
        except Exception as exc:  # papermill raises PapermillExecutionError for a failing cell
            failed.append(f"{run.name}: {type(exc).__name__}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else ''}")
            print(f"    FAILED after {time.perf_counter() - t0:.1f} s ({out_nb})", file=log, flush=True)
            continue
        print(f"    ok in {time.perf_counter() - t0:.1f} s -> {out_nb}", file=log, flush=True)
        done.append(out_nb)
    if failed:
        raise RunFailed("notebook runs failed:\n  " + "\n  ".join(failed))
    return done

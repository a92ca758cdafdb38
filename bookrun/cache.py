"""The content cache of the notebook runs: a run is re-executed only when the hash of its inputs changed, or its
outputs are no longer the files it wrote.

The inputs (:func:`run_inputs`): the template's bytes, its parameters, the package source ``beltvib/**/*.py``,
``requirements.txt``, the runs.yml entry, and what the kernel itself imports (issue #20: the ``beltvib`` a kernel
imports, which ``PYTHONPATH`` may move away from the one hashed, by path and content; the matplotlib
configuration, ``matplotlib_fname()``'s content and the ``MATPLOTLIBRC``/``MPL*`` variables, which change the
figures); stored as ``<output>/<name>/inputs.json`` beside the executed notebook (whose
``metadata.beltvib.inputs_hash`` must agree).  The outputs: ``<output>/<name>/outputs.json`` holds the sha256 of
every file of the run as committed (:func:`output_digests`); a file missing or changed (deleted or edited by hand)
means the run executes again.  :func:`plan` decides per run, and says why.

Also the timings of the last executions (``<output>/.durations.json``: per run its wall time and its kernel's
CPU, and the summary of the last build, :mod:`bookrun.timings`; bookkeeping for scheduling and for reading
where a build's time went, not a result; not part of any hash).
"""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

from .manifest import DEFAULT_OUTPUT, PACKAGE_DIR, REQUIREMENTS, Run, repo_relative, canonical_json

__all__ = ["Decision", "run_inputs", "plan", "package_hash", "expected_seconds", "record_run", "record_build",
           "last_build", "kernel_inputs", "output_digests", "OUTPUTS_FILE"]

_INPUTS_VERSION = 2                # bump when the meaning of inputs.json changes (2: the kernel's imports, issue #20)
OUTPUTS_FILE = "outputs.json"      # <output>/<name>/outputs.json: sha256 of every file of the run as committed


@dataclass(frozen=True)
class Decision:
    """What :func:`plan` decided for a run: ``execute`` it or reuse its output, and why."""

    run: Run
    execute: bool
    reason: str
    inputs: dict


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _package_digests(source_dir=PACKAGE_DIR) -> dict:
    """sha256 of every ``*.py`` under the package folder, by relative path."""
    source_dir = Path(source_dir)
    return {p.relative_to(source_dir).as_posix(): _sha(p.read_bytes())
            for p in sorted(source_dir.rglob("*.py")) if "__pycache__" not in p.parts}


def package_hash() -> str:
    """One sha256 of the package source (:func:`_package_digests`): what a worker must share with the client."""
    return _sha(canonical_json(_package_digests()).encode())


def _file_sha(path):
    try:
        return _sha(Path(path).read_bytes())
    except (OSError, TypeError):
        return None


def kernel_inputs(source_dir=PACKAGE_DIR, package=None) -> dict:
    """What the kernel imports (:func:`bookrun.executor.kernel_imports`), as cache inputs: ``beltvib`` (the path of
    the package the kernel imports, relative to the repository where inside it, and the sha256 of its source) and
    ``python`` (the kernel's Python version: a .venv of another Python re-executes) and ``matplotlib`` (the sha256 of
    the kernel's ``matplotlib_fname()`` and the ``MATPLOTLIBRC``/``MPL*`` variables)."""
    from .kernel import kernel_imports

    seen = kernel_imports()
    if seen.get("beltvib"):
        folder = Path(seen["beltvib"]).parent
        same = package is not None and folder.resolve() == Path(source_dir).resolve()
        digests = package if same else _package_digests(folder)
        beltvib = {"path": repo_relative(folder), "source": _sha(canonical_json(digests).encode())}
    else:
        beltvib = {"path": None, "error": seen.get("error") or "the kernel imports no beltvib"}
    return {"beltvib": beltvib, "python": seen.get("python"),
            "matplotlib": {"matplotlibrc": _file_sha(seen.get("matplotlibrc")), "env": seen.get("mpl_env", {})}}


def run_inputs(run: Run, source_dir=PACKAGE_DIR, requirements=REQUIREMENTS, package=None, kernel=None) -> dict:
    """The inputs a run's results depend on, each as a sha256, and their combined ``hash``.

    ``template`` (the template's bytes), ``parameters`` (canonical JSON), ``package`` (every
    ``beltvib/**/*.py``, by file), ``requirements`` (``requirements.txt``), ``entry`` (the runs.yml entry
    without its parameters and its scheduling hint ``cost``: name, template, timeout), ``kernel`` (what the kernel
    imports: :func:`kernel_inputs`).  ``package`` and ``kernel`` may be given precomputed.
    """
    entry = {k: v for k, v in (run.entry or {}).items() if k not in ("parameters", "cost")}   # cost: a hint
    req = Path(requirements)
    inputs = {
        "version": _INPUTS_VERSION,
        "template": _sha(Path(run.template).read_bytes()),
        "parameters": _sha(canonical_json(run.parameters).encode()),
        "package": package if package is not None else _package_digests(source_dir),
        "requirements": _sha(req.read_bytes()) if req.is_file() else None,
        "entry": _sha(canonical_json({"name": run.name, "timeout": run.timeout, **entry}).encode()),
        "kernel": kernel if kernel is not None else kernel_inputs(source_dir, package),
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
        shown = ", ".join(f"beltvib/{f}" for f in changed[:3])
        shown += f" and {len(changed) - 3} more" if len(changed) > 3 else ""
        reasons.append(f"package changed: {shown}")
    if o.get("requirements") != n["requirements"]:
        reasons.append("requirements.txt changed")
    if o.get("entry") != n["entry"]:
        reasons.append("runs.yml entry changed")
    ok, nk = (o.get("kernel") or {}).get("beltvib") or {}, n["kernel"]["beltvib"]
    if ok.get("path") != nk.get("path"):
        reasons.append(f"the kernel's beltvib changed: {ok.get('path')} -> {nk.get('path') or nk.get('error')}")
    elif ok != nk:
        reasons.append(f"the kernel's beltvib changed: its source in {nk.get('path')}")
    if (o.get("kernel") or {}).get("python") != n["kernel"].get("python"):
        reasons.append(f"the kernel's Python changed: {(o.get('kernel') or {}).get('python')} -> "
                       f"{n['kernel'].get('python')}")
    om, nm = (o.get("kernel") or {}).get("matplotlib") or {}, n["kernel"]["matplotlib"]
    if om != nm:
        what = [w for w, key in (("matplotlibrc", "matplotlibrc"), ("MATPLOTLIBRC/MPL* variables", "env"))
                if om.get(key) != nm.get(key)]
        reasons.append(f"matplotlib configuration changed ({', '.join(what)})")
    return ", ".join(reasons) or "inputs changed"


def plan(runs, output=DEFAULT_OUTPUT, force=False, source_dir=PACKAGE_DIR, requirements=REQUIREMENTS) -> list[Decision]:
    """For each run: execute or reuse the output in ``output``, and why (see :func:`run_inputs`)."""
    output = Path(output)
    package = _package_digests(source_dir)
    kernel = kernel_inputs(source_dir, package) if runs else None
    decisions = []
    for run in runs:
        new = run_inputs(run, source_dir, requirements, package=package, kernel=kernel)
        old = _stored_inputs(output, run.name)
        if force:
            decisions.append(Decision(run, True, "forced", new))
        elif old is None:
            decisions.append(Decision(run, True, "no previous output", new))
        elif old == "incomplete":
            decisions.append(Decision(run, True, "previous output incomplete", new))
        elif old.get("hash") == new["hash"]:
            changed = _outputs_changed(output, run.name)
            decisions.append(Decision(run, bool(changed), changed or "inputs unchanged", new))
        else:
            decisions.append(Decision(run, True, _why(old, new), new))
    return decisions


def output_digests(files: dict) -> bytes:
    """The ``outputs.json`` of a run's files (relative path -> bytes, as :func:`bookrun.executor._execute_payload`
    returns them): sorted JSON of their sha256, by path relative to the output folder."""
    digests = {rel: _sha(data) for rel, data in sorted(files.items()) if Path(rel).name != OUTPUTS_FILE}
    return (json.dumps(digests, sort_keys=True, indent=1) + "\n").encode()


def _outputs_changed(output: Path, name: str):
    """Why the committed files of a run are no longer what it wrote (a file missing or changed), else None."""
    try:
        digests = json.loads((output / name / OUTPUTS_FILE).read_text())
    except (OSError, ValueError):
        return f"no record of its output files ({name}/{OUTPUTS_FILE})"
    if not isinstance(digests, dict):
        return f"no record of its output files ({name}/{OUTPUTS_FILE})"
    missing, changed = [], []
    for rel, digest in sorted(digests.items()):
        sha = _file_sha(output / rel)
        (missing if sha is None else changed if sha != digest else []).append(rel)
    if not missing and not changed:
        return None
    words = [f"output {kind}: {', '.join(files[:3])}" + (f" and {len(files) - 3} more" if len(files) > 3 else "")
             for kind, files in (("missing", missing), ("changed", changed)) if files]
    return "; ".join(words)


_DURATIONS = ".durations.json"   # <output>/.durations.json: timings of each run's last execution (not a result)
_DURATIONS_VERSION = 2           # {"version": 2, "runs": {name: RunTiming.to_json()}, "last_build": {...}}


def _timings_file(output: Path) -> dict:
    """The durations file as {"version", "runs", "last_build"}; the version-1 file (name -> seconds) read too."""
    try:
        data = json.loads((Path(output) / _DURATIONS).read_text())
    except (OSError, ValueError):
        return {"version": _DURATIONS_VERSION, "runs": {}, "last_build": None}
    if not isinstance(data, dict):
        return {"version": _DURATIONS_VERSION, "runs": {}, "last_build": None}
    if data.get("version") != _DURATIONS_VERSION:   # version 1: a flat mapping of seconds
        runs = {k: {"seconds": v} for k, v in data.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        return {"version": _DURATIONS_VERSION, "runs": runs, "last_build": None}
    runs = data.get("runs") if isinstance(data.get("runs"), dict) else {}
    return {"version": _DURATIONS_VERSION, "runs": runs, "last_build": data.get("last_build")}


def _durations(output: Path) -> dict:
    """Seconds of wall time of each run's last execution into ``output``, by name."""
    out = {}
    for name, entry in _timings_file(output)["runs"].items():
        try:
            out[name] = float(entry["seconds"])
        except (TypeError, KeyError, ValueError):
            pass
    return out


def expected_seconds(output: Path, runs) -> dict:
    """How long each run is expected to take, by name: the duration of its last execution into ``output``, else its
    runs.yml ``cost`` hint, else 0 (for scheduling the longest first; a clean build has only the hints)."""
    last = _durations(Path(output))
    return {r.name: float(last.get(r.name) or r.cost or 0.0) for r in runs}


def _write_timings(output: Path, data: dict) -> None:
    tmp = Path(output) / f"{_DURATIONS}.{os.getpid()}.tmp"
    try:
        tmp.write_text(json.dumps(data, sort_keys=True, indent=1) + "\n")
        os.replace(tmp, Path(output) / _DURATIONS)
    except OSError:
        pass


def record_run(output: Path, timing) -> None:
    """Record a :class:`~bookrun.timings.RunTiming` as the last execution of its run."""
    data = _timings_file(output)
    data["runs"][timing.name] = timing.to_json()
    _write_timings(output, data)


def record_build(output: Path, summary) -> None:
    """Record a :class:`~bookrun.timings.BuildSummary` as the last build (its runs' timings, recorded one by one
    by :func:`record_run`, are rewritten with their place in the build)."""
    data = _timings_file(output)
    for r in summary.runs:
        data["runs"][r.name] = r.to_json()
    data["last_build"] = summary.to_json()
    _write_timings(output, data)


def last_build(output: Path):
    """The :class:`~bookrun.timings.BuildSummary` of the last build that executed runs into ``output``, else None."""
    from .timings import BuildSummary, RunTiming

    data = _timings_file(output)
    b = data["last_build"]
    try:
        runs = tuple(RunTiming.from_json(n, data["runs"][n]) for n in b["runs"])
        return BuildSummary(runs=runs, slots=int(b["slots"]), makespan=float(b["makespan"]),
                            startup=None if b.get("startup") is None else float(b["startup"]))
    except (TypeError, KeyError, ValueError):
        return None
